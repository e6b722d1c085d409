"""Screenshots of the running chat: the SVG textual writes, and a PNG drawn cell by cell with PIL
(for READMEs and viewers that show no SVG). Half blocks (the camera image in half-cell mode)
are drawn as exact rectangles, so the picture comes out as sharp as in the terminal."""

from __future__ import annotations

import io
from pathlib import Path

from PIL import Image, ImageDraw, ImageFont
from rich.cells import cell_len
from rich.color import Color
from rich.console import Console
from rich.segment import Segment
from rich.style import Style
from rich.terminal_theme import SVG_EXPORT_THEME
from textual.app import App

CELL = (9, 18)  # [px] one terminal cell in the PNG
FONT_SIZE = 15  # [px]
FONT_DIRS = ("/usr/share/fonts/truetype/dejavu", "/usr/share/fonts/dejavu", "/Library/Fonts")
Rgb = tuple[int, int, int]


def _font(bold: bool, italic: bool) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    name = "DejaVuSansMono" + ("-" if bold or italic else "")
    name += ("Bold" if bold else "") + ("Oblique" if italic else "") + ".ttf"
    for folder in FONT_DIRS:
        path = Path(folder) / name
        if path.exists():
            return ImageFont.truetype(str(path), FONT_SIZE)
    return ImageFont.load_default(size=FONT_SIZE)


def _rgb(color: Color | None, foreground: bool) -> Rgb:
    if color is None:
        c = SVG_EXPORT_THEME.foreground_color if foreground else SVG_EXPORT_THEME.background_color
        return (c.red, c.green, c.blue)
    t = color.get_truecolor(SVG_EXPORT_THEME, foreground=foreground)
    return (t.red, t.green, t.blue)


def _colours(style: Style) -> tuple[Rgb, Rgb]:
    fg, bg = _rgb(style.color, True), _rgb(style.bgcolor, False)
    if style.reverse:
        fg, bg = bg, fg
    if style.dim:
        fg = tuple((a + b) // 2 for a, b in zip(fg, bg, strict=True))  # type: ignore[assignment]
    return fg, bg


# Block elements drawn as rectangles: (x0, y0, x1, y1) as fractions of the cell.
_BLOCKS = {
    "▀": (0.0, 0.0, 1.0, 0.5),
    "▄": (0.0, 0.5, 1.0, 1.0),
    "█": (0.0, 0.0, 1.0, 1.0),
    "▌": (0.0, 0.0, 0.5, 1.0),
    "▐": (0.5, 0.0, 1.0, 1.0),
}


def render_lines(lines: list[list[Segment]], width: int) -> Image.Image:
    """Segments, line by line (rich's recording of a screen), as a PNG-ready image. Cells are
    painted first and glyphs after, so descenders (``_``) are not painted over by the next row.
    """
    cw, ch = CELL
    image = Image.new("RGB", (width * cw, len(lines) * ch), _rgb(None, False))
    draw = ImageDraw.Draw(image)
    fonts = {(b, i): _font(b, i) for b in (False, True) for i in (False, True)}
    glyphs: list[tuple[int, int, str, Rgb, tuple[bool, bool]]] = []
    for row, line in enumerate(lines):
        col = 0
        for seg in line:
            style = seg.style or Style()
            fg, bg = _colours(style)
            for char in seg.text:
                w = max(1, cell_len(char))
                x, y = col * cw, row * ch
                draw.rectangle((x, y, x + w * cw - 1, y + ch - 1), fill=bg)
                block = _BLOCKS.get(char)
                if block is not None:
                    x0, y0, x1, y1 = block
                    draw.rectangle(
                        (x + x0 * cw, y + y0 * ch, x + x1 * cw - 1, y + y1 * ch - 1), fill=fg
                    )
                elif not char.isspace():
                    glyphs.append((x, y, char, fg, (bool(style.bold), bool(style.italic))))
                col += w
    for x, y, char, fg, face in glyphs:
        draw.text((x, y + 1), char, fill=fg, font=fonts[face])
    return image


def screen_lines(app: App) -> list[list[Segment]]:
    """The app's current screen as lines of styled segments (as textual's SVG export sees it)."""
    width, height = app.size
    console = Console(
        width=width,
        height=height,
        file=io.StringIO(),
        force_terminal=True,
        color_system="truecolor",
        record=True,
        legacy_windows=False,
        safe_box=False,
    )
    console.print(
        app.screen._compositor.render_update(full=True, screen_stack=app._background_screens)
    )
    segments = list(Segment.filter_control(console._record_buffer))  # what export_svg reads
    return list(Segment.split_and_crop_lines(segments, width, pad=True))[:height]


def save_png(app: App, path: str | Path) -> Path:
    """Write the current screen as a PNG; returns the path."""
    path = Path(path)
    render_lines(screen_lines(app), app.size[0]).save(path)
    return path


def save_both(app: App, folder: str | Path, stem: str) -> tuple[Path, Path]:
    """`<folder>/<stem>.svg` (textual's) and `<folder>/<stem>.png` (ours)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    svg = Path(app.save_screenshot(filename=f"{stem}.svg", path=str(folder)))
    return svg, save_png(app, folder / f"{stem}.png")
