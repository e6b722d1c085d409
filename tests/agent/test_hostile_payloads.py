"""What a peer on the network could send, found by fuzzing the decoders one by one (the
eighteenth session): each is refused with the module's own clear error, at once, instead of
a traceback, a hang of the sim thread or gigabytes of memory. `pga bench reliability` and
`tests/agent/test_fuzz.py` send random payloads through Zenoh; these are the crafted ones."""

from __future__ import annotations

import io
import struct
import time
import zlib
from types import SimpleNamespace

import numpy as np
import pytest

from skills import protocol as P

DEEP = b"[" * 100_000
DIGITS = b"9" * 5000  # past int()'s 4300 digits
INTRINSICS = {"width": 64, "height": 48, "fx": 50.0, "fy": 50.0, "cx": 32.0, "cy": 24.0}


def _png_header(width: int, height: int, bit_depth: int = 1, colour: int = 0) -> bytes:
    """A PNG whose IHDR declares `width` x `height` and whose data is one deflated row of
    zeros: a few bytes that decoders would blow up to the declared size."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        crc = struct.pack(">I", zlib.crc32(kind + data))
        return struct.pack(">I", len(data)) + kind + data + crc

    ihdr = struct.pack(">IIBBBBB", width, height, bit_depth, colour, 0, 0, 0)
    idat = zlib.compress(b"\x00" * (width // 8 + 2))
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", idat) + chunk(b"IEND", b"")


def _png(width: int, height: int, mode: str = "RGB") -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.new(mode, (width, height)).save(buf, format="PNG")
    return buf.getvalue()


def _meta(**changes) -> dict:
    meta = {"intrinsics": dict(INTRINSICS), "T_world_camera": np.eye(4).tolist(), "stamp": 1.0}
    meta.update(changes)
    return meta


# -- the sim node ------------------------------------------------------------------------------
def test_an_unknown_name_of_digits_does_not_hold_the_sim_thread() -> None:
    from world.exceptions import UnknownInstanceError, close_matches

    start = time.perf_counter()
    assert close_matches("1" * 16_000 + "x", ["mug_01"]) == []  # was 2.4 s, quadratic
    assert close_matches("1" * 5000, ["mug_01"]) == []  # was int()'s ValueError
    assert time.perf_counter() - start < 0.5
    assert close_matches("Pill bottle 3", ["pill_bottle_03", "mug_01"])[0] == "pill_bottle_03"
    message = str(UnknownInstanceError("x" * 10_000, ["mug_01"]))
    assert len(message) < 300, "a name of 10,000 characters is not sent back whole"


def test_the_node_refuses_what_it_cannot_carry_out_as_a_bad_request() -> None:
    from world.node import BadRequest, SimNode, _parse_body

    def query(body: bytes) -> SimpleNamespace:
        return SimpleNamespace(payload=SimpleNamespace(to_bytes=lambda: body))

    for body in (b'{"q": ' + DIGITS + b"}", DEEP):
        with pytest.raises(BadRequest):
            _parse_body(query(body))
    node = SimpleNamespace(_motion=None)
    for seed in (-1, 1e400, "x", 2**70):  # numpy's ValueError, an OverflowError
        with pytest.raises(BadRequest, match="seed must be a whole number"):
            SimNode._reset(node, {"seed": seed})  # type: ignore[arg-type]


def test_a_household_name_too_long_for_the_disk_is_unknown() -> None:
    from world.exceptions import UnknownHouseholdError
    from world.household import load_household

    for name in ("x" * 300, "a\x00b"):  # OSError: file name too long; ValueError: NUL
        with pytest.raises(UnknownHouseholdError):
            load_household(name)


def test_a_trajectory_of_absurd_numbers_is_refused() -> None:
    q = np.zeros((2, 6))
    with pytest.raises(ValueError, match="must be numbers"):
        P.JointTrajectory([0, 10**400], q, q)
    with pytest.raises(ValueError, match="at most 600 s"):
        P.JointTrajectory([0.0, 1e308], q, q)  # the arm "executing" for ever
    assert P.JointTrajectory([0.0, 2.0], q, q).duration == 2.0


# -- camera frames and pictures --------------------------------------------------------------
# PIL warns about the declared sizes as it reads the headers; refusing them is the point
BOMB_WARNING = pytest.mark.filterwarnings("ignore::PIL.Image.DecompressionBombWarning")


@BOMB_WARNING
def test_a_camera_frame_is_checked_from_its_headers_before_it_is_decoded() -> None:
    good_rgb, good_depth = _png(64, 48), _png(64, 48, "I;16")
    assert P.decode_frame(good_rgb, good_depth, _meta()).rgb.shape == (48, 64, 3)
    bomb = _png_header(100_000, 100_000)  # PIL's DecompressionBombError escaped
    large = _png_header(13_000, 13_000)  # 20 KB decoded to 1.6 GB before the size check
    start = time.perf_counter()
    for rgb, depth in ((bomb, good_depth), (large, good_depth), (good_rgb, large)):
        with pytest.raises(ValueError, match="malformed camera frame"):
            P.decode_frame(rgb, depth, _meta())
    assert time.perf_counter() - start < 1.0, "refused from the headers, not decoded"
    absurd = [
        _meta(intrinsics={**INTRINSICS, "width": 1e400}),  # OverflowError
        _meta(stamp=10**400),  # OverflowError
        _meta(intrinsics={**INTRINSICS, "width": 100_000, "height": 100_000}),
        _meta(depth_scale=0),
        "not a dict",
    ]
    for meta in absurd:
        with pytest.raises(ValueError, match="malformed camera frame"):
            P.decode_frame(good_rgb, good_depth, meta)  # type: ignore[arg-type]


@BOMB_WARNING
def test_the_tui_refuses_a_picture_too_large_to_show() -> None:
    from tui.images import decode_png

    for png in (_png_header(100_000, 100_000), _png_header(13_000, 13_000)):
        with pytest.raises(ValueError):
            decode_png(png)
    assert decode_png(_png(8, 8)).size == (8, 8)


# -- the robot client and the remote client ----------------------------------------------------
def test_the_robot_client_takes_a_malformed_reply_as_a_robot_error() -> None:
    import threading

    from skills.robot import RobotClient, RobotError, _built, _error_text

    client = RobotClient.__new__(RobotClient)  # no Zenoh: only what the callback touches
    client._latest_lock, client._latest = threading.Lock(), None
    for payload in (DEEP, b'{"q": [' + DIGITS + b"]}", b'{"q": [1e400]}', b'{"time": "x"}'):
        client._on_state(SimpleNamespace(payload=SimpleNamespace(to_bytes=lambda p=payload: p)))
    assert client._latest is None, "each was dropped, none escaped the subscriber"
    assert _error_text(DEEP).startswith("[[[")
    for build in (lambda: {}["q"], lambda: float(10**400), lambda: int("x"), lambda: list(5)):
        with pytest.raises(RobotError, match="malformed reply on robot/x"):
            _built("robot/x", build)


def test_the_remote_client_drops_malformed_events_and_answers() -> None:
    import base64

    from agent.events import ImageShown, event_from_dict
    from agent.remote.client import _answer
    from agent.remote.errors import RequestRefused

    png = {"b64": base64.b64encode(_png(4, 4)).decode()}
    good = event_from_dict({"kind": "image", "png": png, "boxes": [[[0, 0, 2, 2], "mug"]]})
    assert isinstance(good, ImageShown) and good.boxes == (((0, 0, 2, 2), "mug"),)
    for bad in (
        {"kind": "image", "png": png, "boxes": 5},
        {"kind": "image", "png": png, "boxes": [[[0, 0, 1e400, 2], "mug"]]},
        {"kind": "image", "png": png, "boxes": [[[0, 0, 10**9, 2], "mug"]]},
        {"kind": "image", "png": {"b64": 5}},
        {"kind": "image", "png": {"b64": "%%%"}},
        {"kind": "progress", "task": "training", "fraction": "x"},
        {"kind": "reply", "text": 5},
        {"kind": ["reply"]},  # unhashable: a TypeError before
    ):
        with pytest.raises(ValueError, match=r"malformed|not an event"):
            event_from_dict(bad)
    for answer in ({"turn": [1]}, {"turn": 1e400}, {"replies": 5}, {"speaker": ["x"]},
                   {"heard": 5}):  # fmt: skip
        with pytest.raises(RequestRefused, match="malformed answer"):
            _answer(answer)
    assert _answer({"speaker": "Sam", "replies": [{"kind": "reply", "text": "hi"}]}).replies
