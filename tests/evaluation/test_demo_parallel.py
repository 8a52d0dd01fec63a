"""The full demo's two-process path, shrunk: the proprio control trains beside the tactile
policy and runs its own Experiment 2 in that process, and the results still hold all three
runs, in the same order and files as when everything runs in turn."""

import json

import pytest

pytest.importorskip("trantac.sim.world")
pytest.importorskip("trantac.training")


def test_demo_control_evaluated_beside_training(tmp_path, monkeypatch):
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    from trantac.evaluation.pipeline import QUICK_POLICY, DemoConfig, run_demo
    from trantac.evaluation.protocol import Exp2Config

    exp2 = Exp2Config(objects=("prism40",), deltas_mm=(1.0,), directions=("+x", "-y"), rollouts_per_cell=1,
                      max_duration_s=1.0)
    cfg = DemoConfig(episodes=2, train_steps=20, train_batch_size=16, exp2=exp2, controls="all", workers=2,
                     policy_overrides=QUICK_POLICY)
    lines = []
    res = run_demo(tmp_path, cfg, progress=False, echo=lines.append)
    assert list(res["runs"]) == ["tactile", "imu_zeroed", "proprio"]
    assert all(res["runs"][k]["n_rollouts"] == 2 for k in res["runs"])
    combined = json.loads((tmp_path / "exp2" / "exp2_all.json").read_text())
    assert set(combined["runs"]) == {"tactile", "imu_zeroed", "proprio"}  # written with sorted keys
    assert combined["runs"]["proprio"]["meta"]["workers"] == 1  # evaluated in the training process
    for run in res["runs"]:
        assert (tmp_path / "exp2" / f"{run}.csv").is_file()
    assert {"proprio_train_s", "proprio_exp2_s", "train_s", "exp2_s"} <= set(res["times_s"])
    tables = [ln for ln in lines if ln.startswith("Experiment 2:")]
    assert [t.split()[2] for t in tables] == ["tactile", "imu_zeroed", "proprio"]
