"""`trantac eval seeds`: the mean and spread over training seeds, only of runs that can be
averaged (one experiment, one grid, one run per policy)."""

import json

import pytest

from trantac.evaluation.seeds import combine_seeds, format_seeds, load_run


def _exp1(tmp_path, name, k, n=20, seed_base=7_000_000, hz=12.0, policy=None):
    run = {"summary": {"success_rate": 100.0 * k / n, "successes": k, "n_rollouts": n, "max_contact_force_n": 2.0 + k / 10},
           "meta": {"policy": {"path": policy or f"p/{name}"},
                    "config": {"task": "usb", "rollouts": n, "seed_base": seed_base, "max_duration_s": 40.0,
                               "clearance": 2.5e-4, "aids": True, "imu_zeroed": False, "ft_noise_scale": 1.0,
                               "loop": {"policy_hz": hz}}}, "rollouts": []}
    (tmp_path / name).mkdir()
    path = tmp_path / name / "vision_usb.json"
    path.write_text(json.dumps(run))
    (tmp_path / name / "exp1_all.json").write_text("{}")  # the combined file beside it is not a run
    return tmp_path / name


def _exp2(tmp_path, name, key, usb):
    table = {"prism40": {"average": 100.0}, "key": {"average": key}, "usb": {"average": usb}}
    run = {"summary": {"unseen_average": (key + usb) / 2, "trained_average": 100.0, "table": table,
                       "max_contact_force_n": 2.5},
           "meta": {"policy": {"path": f"p/{name}"},
                    "config": {"objects": ["prism40", "key", "usb"], "deltas_mm": [1.0], "directions": ["+x"],
                               "rollouts_per_cell": 2, "seed_base": 8_000_000, "max_duration_s": 8.0,
                               "loop": {"policy_hz": 12.0}}}, "rollouts": []}
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(run))
    return path


def test_exp1_mean_spread_and_pooled_interval(tmp_path):
    runs = [load_run(_exp1(tmp_path, f"s{i}", k)) for i, k in enumerate((1, 4, 3))]
    res = combine_seeds(runs)
    sp = res["spread"]["success"]
    assert sp["mean"] == pytest.approx(100 * 8 / 60) and (sp["min"], sp["max"]) == (5.0, 20.0)
    assert sp["sd"] == pytest.approx(7.637626, rel=1e-5)  # the sample standard deviation of 5, 20, 15
    assert res["pooled"]["successes"] == 8 and res["pooled"]["n"] == 60
    lo, hi = res["pooled"]["wilson95"]
    assert 5.0 < lo < 13.3 < hi < 25.0
    assert res["spread"]["max_contact_force_n"]["max"] == pytest.approx(2.4)
    text = format_seeds(res)
    assert "pooled: 8/60" in text and "3 training seeds" in text


def test_exp2_headline_and_every_object(tmp_path):
    res = combine_seeds([load_run(_exp2(tmp_path, "a", 30.0, 50.0)), load_run(_exp2(tmp_path, "b", 20.0, 40.0))])
    assert res["experiment"] == "exp2" and "pooled" not in res
    assert res["spread"]["unseen"]["mean"] == pytest.approx(35.0)
    assert res["spread"]["key"]["min"] == 20.0 and res["spread"]["usb"]["max"] == 50.0


def test_runs_that_cannot_be_averaged_are_refused(tmp_path):
    a = load_run(_exp1(tmp_path, "a", 1))
    with pytest.raises(ValueError, match="at least two"):
        combine_seeds([a])
    with pytest.raises(ValueError, match="seed_base"):
        combine_seeds([a, load_run(_exp1(tmp_path, "held", 2, seed_base=8_000_000))])
    with pytest.raises(ValueError, match="policy_hz"):
        combine_seeds([a, load_run(_exp1(tmp_path, "fast", 2, hz=24.0))])
    with pytest.raises(ValueError, match="same policy twice"):
        combine_seeds([a, load_run(_exp1(tmp_path, "again", 2, policy="p/a"))])
    with pytest.raises(ValueError, match="mix"):
        combine_seeds([a, load_run(_exp2(tmp_path, "e2", 1.0, 2.0))])
    (tmp_path / "junk.json").write_text("[1, 2]")
    with pytest.raises(ValueError, match="not a run"):
        load_run(tmp_path / "junk.json")
    with pytest.raises(ValueError, match="no such"):
        load_run(tmp_path / "missing.json")


def test_cli_prints_writes_and_fails_in_one_line(tmp_path, capsys):
    from trantac.cli.main import main

    dirs = [str(_exp1(tmp_path, f"s{i}", k)) for i, k in enumerate((2, 6))]
    assert main(["eval", "seeds", *dirs, "--out", str(tmp_path / "out")]) == 0
    assert "pooled: 8/40" in capsys.readouterr().out
    assert json.loads((tmp_path / "out" / "seeds.json").read_text())["pooled"]["n"] == 40
    assert (tmp_path / "out" / "seeds.png").stat().st_size > 1000
    assert main(["eval", "seeds", dirs[0]]) == 2
    assert "at least two" in capsys.readouterr().err
