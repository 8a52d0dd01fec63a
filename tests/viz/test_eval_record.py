"""`trantac eval exp2 --record FILE.rrd` on a real policy directory in the simulator."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rerun")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/_tiny_policy.py

import torch  # noqa: E402

from _tiny_policy import tiny_policy  # noqa: E402
from tests.viz.rrd_reader import read_rrd  # noqa: E402
from trantac.cli.main import main  # noqa: E402
from trantac.policy import DiffusionPolicy, save_pretrained  # noqa: E402
from trantac.training.synthetic_windows import SyntheticWindowDataset  # noqa: E402


def test_eval_records_a_rollout_with_image_imu_and_chunks(tmp_path, capsys):
    cfg = tiny_policy("trantac", image_shape=(3, 96, 96))
    torch.manual_seed(0)
    policy = DiffusionPolicy(cfg)
    policy.normalizer.fit(SyntheticWindowDataset(8, image_shape=(3, 96, 96)).stats())
    save_pretrained(policy, tmp_path / "policy")
    rrd = tmp_path / "rollout.rrd"
    rc = main(["eval", "exp2", "--policy", str(tmp_path / "policy"), "--out", str(tmp_path / "exp2"),
               "--objects", "prism40", "--deltas", "1", "--rollouts-per-cell", "1", "--max-duration", "0.3",
               "--inference-steps", "2", "--latency", "0",  # a chunk within the 0.3 s on any machine
               "--quiet", "--record", str(rrd), "--record-rollouts", "1"])
    assert rc == 0
    assert f"wrote {rrd}: 1 rollout(s)" in capsys.readouterr().out
    got = read_rrd(rrd)
    assert len(got["/camera/wrist"]["time"]) >= 6  # 24 Hz over 0.3 s
    imu = np.array(got["/imu/left/accel"]["time"])
    assert len(imu) > 900 and np.all(np.diff(imu) > 0)
    assert len(got["/policy/chunk"]["time"]) >= 1 and len(got["/robot/ee"]["time"]) > 50
    assert (tmp_path / "exp2" / "exp2_all.json").exists()  # the evaluation ran after the recording
