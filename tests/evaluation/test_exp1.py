"""Experiment 1's evaluation: the runtime over the InsertionWorld driven through the
unchanged ControlLoop (a replay of the privileged inserter grasps from the table and
inserts; a policy that pushes into the board stays under the force limit), the protocol's
seeds and aids, the failure classes, the payload compensation and the Wilson interval."""

import dataclasses

import numpy as np
import pytest

from trantac.evaluation.exp1_protocol import EXP1_SEED_BASE, HELD_OUT_SEED_BASE, TASKS, Exp1Config
from trantac.evaluation.exp1_rollout import classify_outcome
from trantac.evaluation.stats import wilson_interval


@pytest.mark.parametrize("k,n,lo,hi", [(0, 20, 0.0, 0.1611), (10, 20, 0.2993, 0.7007), (16, 20, 0.5840, 0.9193),
                                       (20, 20, 0.8389, 1.0), (1, 2, 0.0945, 0.9055)])
def test_wilson_interval_matches_published_values(k, n, lo, hi):
    got = wilson_interval(k, n)
    assert got == pytest.approx((lo, hi), abs=2e-4)
    with pytest.raises(ValueError):
        wilson_interval(3, 2)


@pytest.mark.parametrize("n", [3, 5, 6, 20, 60])
def test_wilson_interval_ends_exactly_at_0_and_n(n):
    # a rounding error past the rate made the report's error bars negative (a crash)
    assert wilson_interval(0, n)[0] == 0.0 and wilson_interval(n, n)[1] == 1.0


def test_protocol_seeds_are_nobody_elses():
    seeds = {t: [s.seed for s in Exp1Config(task=t).specs()] for t in TASKS}
    flat = [s for v in seeds.values() for s in v]
    assert len(flat) == len(set(flat)) == 80 and min(flat) >= EXP1_SEED_BASE
    held = [s.seed for t in TASKS for s in Exp1Config(task=t, rollouts=60, seed_base=HELD_OUT_SEED_BASE).specs()]
    assert not set(held) & set(flat) and max(held) < 9_000_000  # the demonstrator's held-out seeds
    assert seeds["usb"][:5] == [s.seed for s in Exp1Config(task="usb", rollouts=5).specs()]
    with pytest.raises(ValueError):
        Exp1Config(seed_base=1000)
    with pytest.raises(ValueError):
        Exp1Config(task="slot")


@pytest.mark.parametrize("imu,force,zeroed,aids,guard_on,guard,settle", [
    (True, False, False, True, False, False, False),  # vision + TranTac: the guard is off by default
    (True, False, False, True, True, True, False),  # ... turned on: tips -> tilt guard; no wrist, no settle
    (False, True, False, True, False, False, True),  # vision + F/T: the wrist feels the touch -> settle
    (False, True, False, True, True, False, True),  # ... and never the tips' guard
    (True, True, False, True, True, True, True),  # tips and wrist: both
    (False, False, False, True, True, False, False),  # vision only: no touch, no aid
    (True, False, True, True, True, False, False),  # IMU zeroed: no touch left
    (True, False, False, False, True, False, False),  # --no-aids
])
def test_aids_follow_the_rows_senses(imu, force, zeroed, aids, guard_on, guard, settle):
    cfg = Exp1Config(aids=aids)
    cfg = cfg.tilt_guard_on() if guard_on else cfg
    cfg = cfg.with_imu_zeroed() if zeroed else cfg
    loop = cfg.loop_for(uses_imu=imu, uses_force=force)
    assert (loop.tilt_guard.enabled, loop.settle.enabled) == (guard, settle)
    assert cfg.has_aids(imu, force) == (guard or settle)
    assert loop.zero_imu_readings == zeroed
    assert loop.latency == "measured" and loop.admittance.force_limit_n == 5.0
    if guard:  # armed over the board, not from the start
        assert loop.tilt_guard.arm_speed_m_s == pytest.approx(0.03)


def test_cli_tilt_guard_turns_it_on_and_names_the_run():
    import argparse

    from trantac.cli.eval_exp1 import build_exp1_config, register_exp1
    from trantac.evaluation.exp1_run import row_label, run_name

    parser = argparse.ArgumentParser()
    register_exp1(parser.add_subparsers())
    args = ["exp1", "--task", "fmb_rect", "--policy", "p"]
    plain, guarded = (build_exp1_config(parser.parse_args(a)) for a in (args, [*args, "--tilt-guard"]))
    assert not plain.loop_for(True, False).tilt_guard.enabled and guarded.loop_for(True, False).tilt_guard.enabled
    assert run_name("trantac", plain) == "trantac_fmb_rect" and row_label("trantac", plain) == "trantac"
    assert run_name("trantac", guarded) == "trantac_fmb_rect_tilt_guard" and "tilt guard" in row_label("trantac", guarded)
    bare = dataclasses.replace(guarded, aids=False)  # --no-aids wins over --tilt-guard
    assert run_name("trantac", bare) == "trantac_fmb_rect_no_aids" and not bare.loop_for(True, False).tilt_guard.enabled


def test_cli_gripper_latch_is_on_every_row_and_names_the_run():
    import argparse

    from trantac.cli.eval_exp1 import build_exp1_config, register_exp1
    from trantac.evaluation.exp1_run import row_label, run_name

    parser = argparse.ArgumentParser()
    register_exp1(parser.add_subparsers())
    args = ["exp1", "--task", "usb", "--policy", "p"]
    plain, latched = (build_exp1_config(parser.parse_args(a)) for a in (args, [*args, "--gripper-latch"]))
    assert not plain.loop.gripper_latch.enabled and run_name("vision", plain) == "vision_usb"
    bare = dataclasses.replace(latched, aids=False)
    for imu, force in ((False, False), (False, True), (True, False)):  # it reads no sensor
        assert latched.loop_for(imu, force).gripper_latch.enabled and bare.loop_for(imu, force).gripper_latch.enabled
    assert run_name("vision", latched) == "vision_usb_latch" and "gripper latch" in row_label("vision", latched)


def test_cli_policy_hz_reaches_every_row_and_names_the_run():
    import argparse

    from trantac.cli.eval_exp1 import build_exp1_config, register_exp1
    from trantac.evaluation.exp1_run import row_label, run_name

    parser = argparse.ArgumentParser()
    register_exp1(parser.add_subparsers())
    args = ["exp1", "--task", "usb", "--policy", "p"]
    plain, every_frame = (build_exp1_config(parser.parse_args(a)) for a in (args, [*args, "--policy-hz", "24"]))
    assert plain.loop.policy_hz == 12.0 and plain.loop.policy_every == 2
    assert every_frame.loop_for(True, True).policy_hz == 24.0 and every_frame.loop.policy_every == 1
    assert run_name("trantac", every_frame) == "trantac_usb_24hz" and "24 Hz" in row_label("trantac", every_frame)
    with pytest.raises(ValueError, match="whole number"):
        build_exp1_config(parser.parse_args([*args, "--policy-hz", "10"]))


def test_table_ii_sets_the_paper_beside_plain_and_latched_rows_only():
    from trantac.evaluation.exp1_report import format_table_ii

    cell = {"success_rate": 50.0, "wilson95": (30.0, 70.0)}
    table = format_table_ii({("trantac/gripper latch", "usb"): cell, ("trantac/imu_zeroed, gripper latch", "usb"): cell,
                             ("vision", "usb"): cell})
    lines = {line.split("  ")[0]: line for line in table.splitlines()[3:]}
    assert "(65)" in lines["vision + TranTac (gripper latch)"] and "(30)" in lines["vision only"]
    assert "(" not in lines["vision + TranTac (imu_zeroed, gripper latch)"].split("]", 1)[1]


def _priv(**kw):
    p = {"success": False, "grasped": True, "depth": -0.02, "inside_opening": False,
         "prong_bottoms": [np.array([0.0, 0.0, 0.02])], "holes": [{"pos": np.zeros(3)}]}
    p.update(kw)
    return p


def test_failures_are_classified_from_the_end_state():
    assert classify_outcome(_priv(success=True), True) == "success"
    assert classify_outcome(_priv(grasped=False), False) == "never_grasped"
    assert classify_outcome(_priv(grasped=False), True) == "dropped"
    assert classify_outcome(_priv(depth=0.004, inside_opening=True), True) == "wedged"
    # pressed on the rim with the bottom centre over the opening's outline: the contact's
    # penetration is not an entry
    pressed = _priv(depth=0.00005, inside_opening=True, prong_bottoms=[np.array([0.0025, 0.0, -0.00005])])
    assert classify_outcome(pressed, True) == "entrance"
    rim = _priv(depth=-0.001, prong_bottoms=[np.array([0.002, 0.0, 0.001])])
    assert classify_outcome(rim, True) == "entrance"
    two = _priv(depth=-0.001, prong_bottoms=[np.array([0.0, 0.0, 0.0]), np.array([0.03, 0.0, 0.0])],
                holes=[{"pos": np.zeros(3)}, {"pos": np.array([0.0, 0.0, 0.0])}])
    assert classify_outcome(two, True) == "missed"  # one prong far from its hole
    assert classify_outcome(_priv(), True) == "missed"  # held 2 cm above the hole


class _Gripper:
    """What GraspingSimRobot reads of a world, with a wrench set by the test."""

    imu_dt, time = 1 / 3500, 0.0

    def __init__(self):
        self.width, self.command, self.force = 0.03, 0.03, np.zeros(3)

    def gripper_width(self):
        return self.width

    def gripper_command(self):
        return self.command

    def ee_pose(self):
        return np.zeros(3), np.array([0.0, 1.0, 0.0, 0.0])  # pointing down: gripper z = -world z

    def wrench(self):
        return np.concatenate([np.diag([1.0, -1.0, -1.0]) @ self.force, np.zeros(3)])  # world -> gripper


def test_payload_is_compensated_only_while_carried():
    from trantac.runtime.robot.sim import GraspingSimRobot

    w = _Gripper()
    robot = GraspingSimRobot(w, payload_kg=0.08)
    weight = 0.08 * 9.81
    w.force = np.array([0.0, 0.0, -weight])  # an empty gripper: the reading passes
    assert robot.contact_force_world() == pytest.approx(w.force)
    w.command, w.width = 0.0, 0.02  # closed on the object
    for _ in range(5):  # the lift taking the weight up (a jerk): not a touch, not yet carried
        w.time += 0.004
        w.force = np.array([0.0, 0.0, -1.5 * weight])
        assert robot.contact_force_world()[2] == pytest.approx(-0.5 * weight)
    assert not robot.carrying
    w.force = np.array([0.0, 0.0, -weight])
    for _ in range(100):  # carried: the low-passed weight shows, compensation on
        w.time += 0.004
        robot.contact_force_world()
    assert robot.carrying
    w.force = np.array([0.5, 0.0, 2.0 - weight])  # a 2 N touch from below while carried
    assert robot.contact_force_world() == pytest.approx([0.5, 0.0, 2.0])
    w.width = 0.0  # the object slipped out: the grip closed on nothing
    assert robot.contact_force_world()[2] == pytest.approx(2.0 - weight)
    assert not robot.carrying


sim = pytest.importorskip("trantac.sim.insertion.env")


@pytest.fixture(scope="module")
def usb_env():
    env = sim.InsertionEnv(task="usb", render=False)
    yield env
    env.close()


def _run(env, policy_cls, duration, aids=True):
    from trantac.evaluation.exp1_rollout import run_exp1_rollout

    policy = policy_cls(env.unwrapped.world)
    cfg = Exp1Config(task="usb", rollouts=1, max_duration_s=duration, aids=aids)
    peak = {"force": 0.0, "touch": None, "settle": None}
    world = env.unwrapped.world

    def tick(t, lp):
        peak["force"] = max(peak["force"], float(np.max(world.last_contact_force)))  # every sample
        if peak["touch"] is None and world.in_contact():
            peak["touch"] = t
        if peak["settle"] is None and lp.settle.holding:
            peak["settle"] = t

    return policy, run_exp1_rollout(env, policy, cfg.specs()[0], cfg, on_tick=tick), peak


def test_a_replay_of_the_privileged_inserter_grasps_and_inserts_through_the_loop(usb_env):
    from trantac.evaluation.exp1_drivers import PrivilegedReplay

    policy, r, seen = _run(usb_env, PrivilegedReplay, 12.0)
    assert r.success and r.outcome == "success" and r.ever_grasped and r.ever_lifted
    assert 5.0 < r.time_s < 12.0 and r.policy_calls > 50
    assert r.max_contact_force_n <= 5.5
    # the gripper channel passed through: open at the approach, then closed on the plug
    assert max(policy.widths) > 0.02 and min(policy.widths) == 0.0
    # the aids were on (the replay has the tips and the wrist): the settle never took the grasp, the
    # lift-off or the carry for the first touch
    assert seen["settle"] is None or seen["settle"] >= seen["touch"]


def test_a_policy_pushing_into_the_board_stays_under_the_force_limit(usb_env):
    from trantac.evaluation.exp1_drivers import HostilePress

    policy, r, seen = _run(usb_env, HostilePress, 7.5, aids=False)
    assert hasattr(policy, "rim_xy"), "the hostile phase was reached"
    assert r.max_contact_force_n > 1.0, "it pressed on the board"
    assert r.max_contact_force_n <= 5.5 and r.max_wrist_force_n <= 5.5
    assert seen["force"] <= 5.5


def test_cli_no_torsion_limit_turns_it_off_and_names_the_run():
    import argparse

    from trantac.cli.eval import build_config, register
    from trantac.cli.eval_exp1 import build_exp1_config, register_exp1
    from trantac.evaluation.exp1_run import row_label, run_name

    parser = argparse.ArgumentParser()
    register_exp1(parser.add_subparsers())
    args = ["exp1", "--task", "usb", "--policy", "p"]
    plain, off = (build_exp1_config(parser.parse_args(a)) for a in (args, [*args, "--no-torsion-limit"]))
    assert plain.loop_for(True, False).torsion.enabled and not off.loop_for(True, False).torsion.enabled
    assert run_name("trantac", off) == "trantac_usb_no_torsion_limit" and "no torsion limit" in row_label("trantac", off)
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers())
    args = ["eval", "exp2", "--policy", "p"]
    assert build_config(parser.parse_args(args)).loop.torsion.enabled
    assert not build_config(parser.parse_args([*args, "--no-torsion-limit"])).loop.torsion.enabled
