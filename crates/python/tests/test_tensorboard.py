"""The event files a run writes, read back with TensorBoard's own reader: every
metrics.csv scalar at the same steps and values, and the final evaluation."""

import csv
import math
import os
import subprocess

import pytest

pytest.importorskip("tensorboard")
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator  # noqa: E402

BIN = os.environ.get("REPPO_BIN", os.path.join(os.path.dirname(__file__), "..", "..", "..", "target", "release", "reppo"))


def test_event_file_holds_every_metric_at_every_step(tmp_path):
    if not os.path.exists(BIN):
        pytest.skip(f"no reppo binary at {BIN} (set REPPO_BIN)")
    cfg = tmp_path / "c.toml"
    cfg.write_text("total_steps = 1536\neval_episodes = 4\n[ppo]\nnum_steps = 32\nupdate_epochs = 1\n")
    run = tmp_path / "run"
    subprocess.run([BIN, "train", "--quiet", "--config", str(cfg), "--out", str(run)], check=True, capture_output=True)
    ea = EventAccumulator(str(run / "tb"), size_guidance={"scalars": 0})
    ea.Reload()
    tags = set(ea.Tags()["scalars"])
    with open(run / "metrics.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 3
    for col in rows[0]:
        if col == "global_step":
            continue
        finite = [r for r in rows if math.isfinite(float(r[col]))]
        if not finite:
            assert col not in tags
            continue
        assert col in tags, col
        events = ea.Scalars(col)
        assert [e.step for e in events] == [int(r["global_step"]) for r in finite], col
        for e, r in zip(events, finite):
            want = float(r[col])
            assert abs(e.value - want) <= 1e-6 * max(1.0, abs(want)) + (0.05 if col == "charts/SPS" else 0), (col, e.value, want)
    for k in ("eval/success_rate", "eval/spl", "eval/collision_rate"):
        assert k in tags
        assert ea.Scalars(k)[-1].step == int(rows[-1]["global_step"])
