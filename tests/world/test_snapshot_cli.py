"""`pga sim snapshot` writes the camera image (and a depth image) a person can look at."""

from __future__ import annotations

import numpy as np
from PIL import Image

from agent.cli import main


def test_snapshot_writes_colour_and_depth(tmp_path, capsys) -> None:
    out, depth = tmp_path / "table.png", tmp_path / "depth.png"
    code = main(["sim", "snapshot", "--household", "demo", "--kind", "cluttered", "--seed", "3",
                 "--out", str(out), "--depth", str(depth)])  # fmt: skip
    assert code == 0
    rgb = np.asarray(Image.open(out))
    assert rgb.shape == (480, 640, 3)
    assert rgb.std() > 20, "a real picture, not a flat image"
    d = np.asarray(Image.open(depth))
    assert d.shape == (480, 640, 3)
    assert "wrote" in capsys.readouterr().out


def test_unknown_household_is_a_clear_error(tmp_path, capsys) -> None:
    code = main(["sim", "snapshot", "--household", "demmo", "--out", str(tmp_path / "x.png")])
    assert code != 0
    err = capsys.readouterr().err
    assert "demmo" in err and "demo" in err and "Traceback" not in err
