"""`trantac collect --task <Experiment 1 task>` end to end (one episode, with images), and
the demonstrator's evaluation through the same command."""

import json

import numpy as np

from trantac.cli.main import main
from trantac.data.check import check_store
from trantac.data.reader import EpisodeReader


def test_collect_records_a_valid_store_with_images(tmp_path):
    out = tmp_path / "usb.zarr"
    assert main(["collect", "--task", "usb", "--episodes", "1", "--seed", "3", "--quiet", "--out", str(out)]) == 0
    assert [p for p in check_store(out) if p.severity == "error"] == []
    r = EpisodeReader(out)
    ep = r.load(0)
    assert ep.meta["task"] == ep.meta["object"] == "usb" and ep.meta["success"]
    assert 1.0 <= ep.meta["delta_mm"] <= 2.0  # the hole estimate's error
    assert ep.meta["clearance_m"] == 0.25e-3 and ep.meta["max_contact_force_n"] <= 5.0
    assert ep.meta["start_xy_range_m"] == 0.002  # the paper's start: the part below the open fingers
    assert ep.frames["image"].shape[1:] == (96, 96, 3)
    names = [e["name"] for e in ep.events]
    assert names.index("closing") < names.index("touch") < names.index("opening_found")


def test_evaluate_demonstrator_writes_its_figures(tmp_path):
    js = tmp_path / "eval.json"
    rc = main(["collect", "--task", "usb", "--evaluate-demonstrator", "--episodes", "1", "--seed", "3",
               "--both-strategies", "--quiet", "--json", str(js)])
    data = json.loads(js.read_text())
    rows = data["results"]
    assert data["packages"]["mujoco"] and data["machine"]["cpu_count"]
    assert rc == 0  # the row with the contact strategy succeeded
    assert [(r["contact_strategy"], r["successes"]) for r in rows] == [(True, 1), (False, 0)]
    assert rows[1]["failures"] and all(r["max_contact_force_n"] <= 5.0 for r in rows)


def test_collect_through_the_control_loop_records_the_loops_stream(tmp_path):
    """--through-loop: the demonstrator drives the evaluation's control loop; the store is
    valid, frames come at 24 Hz with the stream before them unbroken at the IMU rate, and
    the hand follows the recorded commands."""
    out = tmp_path / "usb_loop.zarr"
    assert main(["collect", "--task", "usb", "--episodes", "1", "--seed", "3", "--through-loop", "--quiet",
                 "--out", str(out)]) == 0
    assert [p for p in check_store(out) if p.severity == "error"] == []
    ep = EpisodeReader(out).load(0)
    assert ep.meta["success"] and ep.meta["recorded_through"] == "control_loop"
    assert ep.meta["loop"]["control_hz"] == 250.0 and ep.meta["max_contact_force_n"] <= 5.0
    t = ep.frames["t"]
    assert np.allclose(np.diff(t), 1 / 24, atol=1e-3)
    ti = ep.imu_t["left"]
    dt = np.diff(ti)
    assert np.allclose(dt, dt[0], rtol=1e-3) and abs(1 / dt[0] - ep.meta["imu_rate_hz"]) < 1.0
    assert ti[0] < t[0] - 0.04  # a full first window before the first frame
    assert ep.frames["image"].shape[1:] == (96, 96, 3)
    # the loop tracks the commands: the hand ends within a few mm of the last command
    assert np.linalg.norm(ep.frames["ee_pos"][-1] - ep.frames["action"][-2, :3]) < 5e-3


def test_disturbed_collection_records_the_demonstrators_command_and_the_way_back(tmp_path, capsys):
    """--perturb MM: the hand wanders off the recorded commands in the air (the store keeps
    the demonstrator's own), the demonstration still succeeds, and the store says how it
    was disturbed; a disturbance that is no longer one is refused."""
    def lag(perturb: str, *extra: str) -> tuple[float, dict]:
        out = tmp_path / f"usb_{perturb}.zarr"
        assert main(["collect", "--task", "usb", "--episodes", "1", "--seed", "3", "--no-images", "--quiet",
                     "--perturb", perturb, *extra, "--out", str(out)]) == 0
        ep = EpisodeReader(out).load(0)
        assert ep.meta["success"] and ep.meta["max_contact_force_n"] <= 5.0
        close_t = next(e["t"] for e in ep.events if e["name"] == "close_command")
        before = ep.frames["t"][1:] < close_t
        gap = np.linalg.norm(ep.frames["ee_pos"][1:] - ep.frames["action"][:-1, :3], axis=1)[before]
        return float(gap.max()), ep.meta

    plain, meta0 = lag("0")
    disturbed, meta = lag("6", "--perturb-settle", "0.5")
    assert meta0["demonstrator"]["perturb"]["std"] == 0.0 and meta["demonstrator"]["perturb"]["std"] == 0.006
    assert meta0["demonstrator"]["perturb"]["settle_tau"] == 0.12 and meta["demonstrator"]["perturb"]["settle_tau"] == 0.5
    assert disturbed > plain + 2e-3, (plain, disturbed)
    assert main(["collect", "--task", "usb", "--episodes", "1", "--perturb", "50", "--quiet",
                 "--out", str(tmp_path / "bad.zarr")]) == 2
    assert "perturb" in capsys.readouterr().err
    assert main(["collect", "--task", "usb", "--episodes", "1", "--perturb", "3", "--perturb-settle", "0", "--quiet",
                 "--out", str(tmp_path / "bad2.zarr")]) == 2
    assert "perturb-settle" in capsys.readouterr().err
