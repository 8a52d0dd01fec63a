"""CI smoke test of `trantac demo --experiment 1 --quick` and `trantac eval exp1`: collect
Experiment 1 demonstrations with images, train the three variants, evaluate them with the
controls, Table II; then a rerun that skips every finished stage, and `eval exp1` on one of
the trained policies with the IMU-zeroed control. The quick policies train for 20 steps,
so their success rates mean nothing; what is checked is that every stage ran and wrote
what the full run reports."""

import csv
import json

import pytest

pytest.importorskip("trantac.sim.insertion.env")
pytest.importorskip("trantac.training")


def test_demo_exp1_quick_then_eval_exp1(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    from trantac.cli.main import main

    out = tmp_path / "exp1"
    # two workers: the stages as jobs on two processes; the rerun below is the in-turn path
    assert main(["demo", "--experiment", "1", "--quick", "--quiet", "--workers", "2", "--out", str(out)]) == 0
    res = json.loads((out / "results.json").read_text())
    for v in ("trantac", "vision", "vision_force"):
        assert (out / "usb" / v / "model.safetensors").is_file()
    # the recipe of the documented rows: the gripper latch in every run, the height floor and
    # the world position in every policy
    # (the TranTac row has no aid in Experiment 1, so no run without one)
    runs = {n + "_latch" for n in ("trantac_usb", "trantac_usb_imu_zeroed", "vision_usb",
                                   "vision_force_usb", "vision_force_usb_no_aids")}
    runs |= {"vision_force_usb_latch_ft0", "vision_force_usb_latch_ft2"}  # the F/T noise sweep
    assert set(res["runs"]) == runs
    for name in runs:
        data = json.loads((out / "eval" / f"{name}.json").read_text())
        s, meta = data["summary"], data["meta"]
        assert s["n_rollouts"] == 2 and len(data["rollouts"]) == 2
        assert 0.0 <= s["wilson95"][0] <= s["success_rate"] <= s["wilson95"][1] <= 100.0
        assert sum(s["outcomes"].values()) == 2
        assert all(r["policy_calls"] > 0 for r in data["rollouts"])
        assert meta["packages"]["numpy"] and meta["machine"]["cpu_count"] >= 1
        assert not meta["aids_used"]["tilt_guard"]  # off in Experiment 1
        # the settle reads the wrist F/T: the F/T rows alone have it
        assert meta["aids_used"]["settle"] == (name in ("vision_force_usb_latch", "vision_force_usb_latch_ft0",
                                                        "vision_force_usb_latch_ft2"))
        assert meta["config"]["ft_noise_scale"] == {"ft0": 0.0, "ft2": 2.0}.get(name.rsplit("_", 1)[1], 1.0)
        pcfg = json.loads((out / "usb" / name.split("_usb")[0] / "config.json").read_text())
        assert pcfg["height_floor"] and pcfg["absolute_xy"] and pcfg["waypoint_aux_weight"] > 0
        assert meta["loop"]["imu_window"] == pcfg["imu_window"]  # the loop the rollouts ran with
        with open(out / "eval" / f"{name}.csv") as f:
            assert len(list(csv.DictReader(f))) == 2
    assert res["complete_protocol"] is False and res["max_contact_force_n"] >= 0.0
    assert res["config"]["workers"] == 2 and res["config"]["perturb_mm"] == 3.0  # disturbed demonstrations
    from trantac.data.reader import EpisodeReader

    demos = EpisodeReader(out / "usb" / "demos.zarr")
    assert demos.meta(demos.indices[0])["demonstrator"]["perturb"]["std"] == pytest.approx(3e-3)
    for v, dropout in (("trantac", 0.5), ("vision", 0.0), ("vision_force", 0.0)):  # the tips' windows, for the tips
        log = json.loads((out / "usb" / v / "train_log.json").read_text())
        assert log["train_config"]["imu_dropout"] == dropout and log["train_config"]["image_color"] == 0.3
    times = res["times_s"]
    assert {f"usb_train_{v}_s" for v in ("trantac", "vision", "vision_force")} <= set(times)
    assert times["usb_eval_s"] > 0 and times["total_s"] < sum(v for k, v in times.items() if k != "total_s")
    assert (out / "eval" / "exp1.png").stat().st_size > 1000
    table = capsys.readouterr().out
    assert "vision + TranTac" in table and "(65)" in table  # the paper's USB figure beside ours
    assert "smoke test" in table  # 2 rollouts per run: said so under the table

    # a rerun finds every stage done
    assert main(["demo", "--experiment", "1", "--quick", "--quiet", "--out", str(out)]) == 0
    rerun = capsys.readouterr().out
    assert rerun.count("done before, kept") == len(runs) and "training vision/cpu" not in rerun

    ev = tmp_path / "eval"
    args = ["eval", "exp1", "--task", "usb", "--policy", str(out / "usb" / "trantac"), "--out", str(ev),
            "--rollouts", "1", "--max-duration", "1", "--imu-zeroed", "--seed-base", "8000000", "--quiet"]
    assert main(args) == 0
    data = json.loads((ev / "trantac_usb_imu_zeroed.json").read_text())
    assert data["meta"]["config"]["imu_zeroed"] and data["rollouts"][0]["seed"] == 8_200_000
    assert (ev / "exp1.png").is_file() and (ev / "exp1_all.json").is_file()
    assert main(["eval", "exp1", "--task", "usb", "--policy", str(out / "usb" / "vision"), "--out", str(ev),
                 "--imu-zeroed", "--quiet"]) == 2  # a vision policy has no IMU to zero


def test_demo_refuses_experiment_1_options_for_experiment_2_and_bad_settings(tmp_path, capsys):
    from trantac.cli.main import main
    from trantac.evaluation.pipeline_exp1 import Exp1DemoConfig

    for extra in (["--search-pattern", "random"], ["--perturb", "3"], ["--task", "usb"]):
        assert main(["demo", "--out", str(tmp_path / "x"), *extra]) == 2
        assert "Experiment 1's" in capsys.readouterr().out
    assert main(["demo", "--experiment", "1", "--perturb", "50", "--out", str(tmp_path / "y")]) == 2
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()
    with pytest.raises(ValueError, match="search_pattern"):
        Exp1DemoConfig(search_pattern="spiral")
    assert Exp1DemoConfig(search_pattern="random").search_pattern == "random"
