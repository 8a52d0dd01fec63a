import json

import numpy as np
import pytest

from trantac.evaluation.exp2 import run_exp2
from trantac.evaluation.protocol import EVAL_SEED_BASE, Exp2Config
from trantac.evaluation.report import format_table, plot, save_run, summarise

from .fakes import FakeSlotWorldFactory, TouchPolicyFactory


def test_protocol_grid_and_seeds():
    cfg = Exp2Config()
    specs = cfg.specs()
    assert len(specs) == 8 * 24 and cfg.rollouts_per_object == 24
    seeds = [s.seed for s in specs]
    assert len(set(seeds)) == len(seeds) and min(seeds) >= EVAL_SEED_BASE
    sub = Exp2Config(objects=("usb",), deltas_mm=(2.0,)).specs()
    full = {(s.object, s.delta_mm, s.direction, s.rep): s.seed for s in specs}
    assert all(full[(s.object, s.delta_mm, s.direction, s.rep)] == s.seed for s in sub)
    with pytest.raises(ValueError):
        Exp2Config(objects=("banana",))
    with pytest.raises(ValueError):
        Exp2Config(seed_base=5)


def test_cli_seed_base_gives_a_held_out_set_of_rollouts():
    import argparse

    from trantac.cli.eval import build_config, register

    parser = argparse.ArgumentParser()
    register(parser.add_subparsers())
    protocol = build_config(parser.parse_args(["eval", "exp2", "--policy", "p"]))
    held_out = build_config(parser.parse_args(["eval", "exp2", "--policy", "p", "--seed-base", "8000000"]))
    assert protocol.seed_base == EVAL_SEED_BASE and held_out.seed_base == 8_000_000
    assert not {s.seed for s in protocol.specs()} & {s.seed for s in held_out.specs()}
    with pytest.raises(ValueError):
        build_config(parser.parse_args(["eval", "exp2", "--policy", "p", "--seed-base", "12"]))
    # a slow policy pays for its inference time unless told otherwise
    assert protocol.loop.latency == "measured"
    assert build_config(parser.parse_args(["eval", "exp2", "--policy", "p", "--latency", "0"])).loop.latency == 0.0


def test_cli_policy_hz_sets_the_call_period():
    import argparse

    from trantac.cli.eval import build_config, register

    parser = argparse.ArgumentParser()
    register(parser.add_subparsers())
    args = ["eval", "exp2", "--policy", "p"]
    assert build_config(parser.parse_args(args)).loop.policy_every == 2
    assert build_config(parser.parse_args([*args, "--policy-hz", "24"])).loop.policy_every == 1
    with pytest.raises(ValueError, match="whole number"):
        build_config(parser.parse_args([*args, "--policy-hz", "10"]))


SMALL = dict(objects=("prism40", "usb"), deltas_mm=(1.0, 3.0), rollouts_per_cell=1, max_duration_s=3.0)


def test_touch_policy_succeeds_and_zeroed_imu_fails(tmp_path):
    cfg = Exp2Config(**SMALL)
    res, wall = run_exp2(cfg, TouchPolicyFactory(), FakeSlotWorldFactory(), progress=False)
    assert len(res) == 16 and all(r.success for r in res)
    assert max(r.max_contact_force_n for r in res) <= 1.1 * cfg.loop.admittance.force_limit_n
    assert max(r.max_contact_force_n for r in res) > 1.0  # it did press on the board
    blind_cfg = Exp2Config(objects=("prism40",), deltas_mm=(1.0,), rollouts_per_cell=1, max_duration_s=1.5)
    assert not blind_cfg.loop.zero_imu_readings and blind_cfg.with_imu_zeroed().loop.zero_imu_readings
    blind, _ = run_exp2(blind_cfg.with_imu_zeroed(), TouchPolicyFactory(), FakeSlotWorldFactory(), progress=False)
    assert len(blind) == 4 and not any(r.success for r in blind)
    summary = save_run(res, tmp_path, "exp2", {"policy": "fake"})
    assert summary["table"]["prism40"]["average"] == 100.0 and summary["unseen_average"] == 100.0
    data = json.loads((tmp_path / "exp2.json").read_text())
    assert len(data["rollouts"]) == 16 and data["summary"]["n_rollouts"] == 16
    assert (tmp_path / "exp2.csv").read_text().count("\n") == 17
    text = format_table(summary)
    assert "(100.0)" in text and "USB plug" in text and "largest contact force" in text
    plot({"ours": summary, "IMU zeroed": summarise(blind)}, tmp_path / "exp2.png")
    assert (tmp_path / "exp2.png").stat().st_size > 1000


def test_the_touch_settle_keeps_the_force_limit_and_the_successes():
    """With the settle on (runtime/settle.py) the fake touch policy still inserts every
    time under the limit: its held-back offset, left over once the peg has dropped into
    the hole, once pulled the peg back under the fake board's edge (30 N)."""
    from trantac.runtime import LoopConfig
    from trantac.runtime.settle import SettleConfig

    cfg = Exp2Config(**SMALL, loop=LoopConfig(settle=SettleConfig(enabled=True)))
    res, _ = run_exp2(cfg, TouchPolicyFactory(), FakeSlotWorldFactory(), progress=False)
    assert all(r.success for r in res) and all(r.settle_ticks > 0 for r in res)
    assert max(r.max_contact_force_n for r in res) <= 1.1 * cfg.loop.admittance.force_limit_n


def test_parallel_workers_give_the_same_results():
    cfg = Exp2Config(objects=("prism40",), deltas_mm=(2.0,), rollouts_per_cell=1, max_duration_s=2.0)
    one, _ = run_exp2(cfg, TouchPolicyFactory(), FakeSlotWorldFactory(), workers=1, progress=False)
    two, _ = run_exp2(cfg, TouchPolicyFactory(), FakeSlotWorldFactory(), workers=2, progress=False)
    strip = lambda rs: [{k: v for k, v in r.row().items() if k != "inference_mean_s"} for r in rs]  # noqa: E731
    assert strip(one) == strip(two)


def test_rollout_feeds_the_policy_the_imu_window_it_was_trained_on():
    from types import SimpleNamespace

    from trantac.evaluation.protocol import RolloutSpec
    from trantac.evaluation.rollout import run_rollout

    from .fakes import FakeSlotWorld, TouchPolicy

    class LongWindow(TouchPolicy):
        config = SimpleNamespace(imu_window=300, uses_vision=False)
        seen: set = set()

        def observe(self, obs):
            self.seen.add(obs["observation.imu.left"].shape)
            super().observe(obs)

    pol = LongWindow()
    cfg = Exp2Config(objects=("prism40",), deltas_mm=(1.0,), rollouts_per_cell=1, max_duration_s=0.5)
    run_rollout(FakeSlotWorld(), pol, RolloutSpec("prism40", 1.0, "+x", 0, cfg.seed_base), cfg)
    assert pol.seen == {(300, 6)}
