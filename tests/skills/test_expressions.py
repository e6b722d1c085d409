"""Generated generic expressions name exactly one object (or none, for absent ones)."""

from __future__ import annotations

import numpy as np

from skills.expressions import SceneObject, generate


def _scene():
    return [
        SceneObject("mug", "red", 0.30, 0.20),
        SceneObject("mug", "white", 0.32, -0.15),
        SceneObject("book", "blue", 0.45, 0.05),
        SceneObject("pill bottle", "white", 0.25, 0.02),
    ]


def test_expressions_are_unambiguous() -> None:
    objs = _scene()
    for seed in range(20):
        for e in generate(objs, np.random.default_rng(seed), per_object=5):
            assert 0 <= e.target < len(objs)
            if e.text in ("the mug", "the cup", "the coffee mug"):
                raise AssertionError(f"'{e.text}' fits two mugs")
            if e.kind == "colour" and "mug" in e.text:
                assert objs[e.target].colour in e.text


def test_spatial_words_follow_the_camera_view() -> None:
    texts = {
        (e.text, e.target)
        for s in range(30)
        for e in generate(_scene(), np.random.default_rng(s), per_object=6)
    }
    assert ("the mug on the left", 0) in texts  # y = +0.20 is the image's left
    assert ("the mug on the right", 1) in texts
    assert ("the object at the back", 2) in texts  # the book is farthest from the camera


def test_absent_objects_are_not_here() -> None:
    out = generate(
        _scene(), np.random.default_rng(0), absent=[("green", "mug"), ("black", "phone")]
    )
    absent = {e.text: e.target for e in out if e.kind == "absent"}
    assert absent == {"the green mug": -1, "the phone": -1} or all(v == -1 for v in absent.values())
    assert len(absent) == 2
    present = generate(_scene(), np.random.default_rng(0), absent=[("red", "mug")])
    assert not [e for e in present if e.kind == "absent"], "a red mug is on the table"
