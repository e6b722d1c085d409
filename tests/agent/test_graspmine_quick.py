"""`pga bench graspmine --quick` runs end to end: every row and split in its table."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmarks.graspmine import ROWS, SPLITS


@pytest.mark.slow
def test_graspmine_quick_has_every_row_and_split(tmp_path: Path) -> None:
    from benchmarks.graspmine import main

    assert main(["--quick", "--out", str(tmp_path)]) == 0
    result = json.loads((tmp_path / "graspmine_quick.json").read_text())
    metrics = result["metrics"]
    for row in ROWS:
        for split in (*SPLITS, "paraphrased", "generic"):
            assert f"{row}_{split}_iou50" in metrics, f"{row} × {split} is missing"
        assert f"{row}_absent_rejection" in metrics
    table = (tmp_path / "graspmine_quick.md").read_text()
    for name in ("Generic only", "Direct", "PassivePGA", "PGA", "Supervised"):
        assert f"| {name} |" in table
    assert any(k.startswith("online_") for k in metrics), "the online part did not run"
    assert list(tmp_path.glob("*.png")), "no Reminiscence-size curve plot"
