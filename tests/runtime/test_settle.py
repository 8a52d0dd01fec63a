"""The touch settle: the sideways target held still for a moment after the first touch,
then handed back; alone and in the control loop against the fake world."""

from __future__ import annotations

import numpy as np
import pytest

from trantac.runtime import ControlLoop, LoopConfig, SafetyConfig
from trantac.runtime.backends import sim_backend
from trantac.runtime.settle import SettleConfig, TouchSettle

from .fakes import DOWN, ConstantPolicy, FakeWorld

YAWED = np.array([0.0, np.cos(0.3), np.sin(0.3), 0.0])  # pointing down, turned about world z
DT = 0.004
START = np.array([0.1, 0.2, 0.3])


def _run(settle: TouchSettle, quat, forces, step=np.array([1e-5, -2e-5, -1e-5])):
    """Feed a policy target moving by `step` per tick from a hand that stays at START;
    return the settled targets."""
    out = []
    for i, f in enumerate(forces):
        p = START + i * step
        out.append(settle.apply(p, p, quat, f, START, DT))
    return np.array(out)


def test_passes_the_target_until_the_first_touch():
    s = TouchSettle(SettleConfig(enabled=True))
    steps = np.arange(50)[:, None] * np.array([1e-5, -2e-5, -1e-5])
    out = _run(s, DOWN, [0.5] * 50)
    np.testing.assert_allclose(out, START + steps, atol=1e-15)
    assert s.ticks == 0


@pytest.mark.parametrize("quat", [DOWN, YAWED])
def test_holds_sideways_for_hold_s_and_lets_the_approach_pass(quat):
    cfg = SettleConfig(enabled=True, hold_s=0.1)
    s = TouchSettle(cfg)
    forces = [0.0] * 10 + [2.0] * 90
    out = _run(s, quat, forces)
    n = int(round(cfg.hold_s / DT))
    assert s.ticks == n
    held = out[10:10 + n]
    np.testing.assert_allclose(held[:, :2], np.repeat(out[10:11, :2], n, axis=0), atol=1e-12)
    assert np.all(np.diff(held[:, 2]) < 0)  # still pressing on along the approach axis
    assert not s.holding


def test_hands_the_offset_back_at_the_release_speed():
    cfg = SettleConfig(enabled=True, hold_s=0.04, release_speed_m_s=2e-3)
    s = TouchSettle(cfg)
    forces = [2.0] * 400
    step = np.array([2e-5, 0.0, 0.0])
    out = _run(s, DOWN, forces, step)
    free = START + np.arange(400)[:, None] * step
    lag = free[:, 0] - out[:, 0]
    n = int(round(cfg.hold_s / DT))
    assert lag[n - 1] == pytest.approx((n - 1) * 2e-5)  # the policy's motion held back
    shrink = -np.diff(lag[n:n + 20])
    np.testing.assert_allclose(shrink, cfg.release_speed_m_s * DT, rtol=1e-6)
    assert lag[-1] == 0.0  # all of it given back, none overshot


def test_never_pulls_the_target_back_past_the_hand():
    """Once the policy stops asking to slide (its target back at the hand, as when the
    object has dropped into the opening), what is left to hand back is dropped, not
    applied as a pull away from where the policy asks."""
    s = TouchSettle(SettleConfig(enabled=True, hold_s=0.04, release_speed_m_s=1e-3))
    step = np.array([5e-5, 0.0, 0.0])
    for i in range(12):  # held: the policy's target runs 0.55 mm ahead of the hand
        s.apply(START + i * step, START + i * step, DOWN, 2.0, START, DT)
    assert np.linalg.norm(s.offset) > 4e-4
    hand = START + np.array([1e-3, 0.0, -1e-3])
    out = s.apply(hand, hand, DOWN, 0.0, hand, DT)  # the policy asks to stay where the hand is
    np.testing.assert_allclose(out, hand, atol=1e-15)


def test_acts_once_per_episode_and_reset_rearms():
    s = TouchSettle(SettleConfig(enabled=True, hold_s=0.02))
    _run(s, DOWN, [2.0] * 10 + [0.0] * 10 + [2.0] * 20)
    assert s.ticks == 5  # the second touch does not hold again
    s.reset()
    _run(s, DOWN, [2.0] * 10)
    assert s.ticks == 5


def test_on_by_default_and_off_passes_everything():
    assert SettleConfig().enabled and LoopConfig().settle.enabled and LoopConfig().settle.hold_s == 1.0
    assert SettleConfig.from_hold(None) == SettleConfig() and not SettleConfig.from_hold(0).enabled
    assert SettleConfig.from_hold(0.5) == SettleConfig(hold_s=0.5)
    s = TouchSettle(SettleConfig(enabled=False))
    out = _run(s, DOWN, [3.0] * 30)
    free = START + np.arange(30)[:, None] * np.array([1e-5, -2e-5, -1e-5])
    np.testing.assert_allclose(out, free, atol=1e-15)
    assert s.ticks == 0


@pytest.mark.parametrize("kw", [dict(hold_s=-0.1), dict(contact_force_n=0.0), dict(release_speed_m_s=0.0)])
def test_config_rejects_bad_values(kw):
    with pytest.raises(ValueError):
        SettleConfig(**kw)


def _touch_and_slide(settle: SettleConfig):
    """A policy asking to press into the fake board and slide 4 cm at once (at most 1 cm/s,
    so the slide outlasts the descent); per tick the sent target's x, the policy-side x
    (after safety) and whether the settle held."""
    world = FakeWorld(start=(0.0, 0.0, FakeWorld.L + 0.0002))
    be = sim_backend(world, camera=False)
    be.robot.wait_until(200 * world.physics_dt)
    loop = ControlLoop(be.robot, ConstantPolicy([0.04, 0.0, FakeWorld.L - 0.01]), be.tactile, None,
                       LoopConfig(settle=settle, safety=SafetyConfig(max_speed_m_s=0.01)))
    log = []
    stats = loop.run(6.0, gripper_width=0.04, on_tick=lambda t, lp: log.append(
        (world.target[0], lp.last_command.pos[0], lp.settle.holding)))
    return world, stats, np.array(log)


def test_in_the_loop_the_hand_waits_on_the_board_then_slides():
    world, stats, log = _touch_and_slide(SettleConfig(enabled=True, hold_s=0.25))
    n = int(round(0.25 / LoopConfig().control_dt))
    assert stats.settle_ticks == n
    sent, asked, holding = log[:, 0], log[:, 1], log[:, 2].astype(bool)
    assert np.ptp(sent[holding]) < 1e-5  # the sent target's x stood still while it held
    assert np.ptp(asked[holding]) > 1.5e-3  # while the policy asked to slide on
    assert world.pos[0] == pytest.approx(0.04, abs=5e-4)  # and it still got there
    _, stats_off, log_off = _touch_and_slide(SettleConfig(enabled=False))
    assert stats_off.settle_ticks == 0
    # off: nothing held (the speed limit on the sum scales x by a hair while the
    # admittance's offset moves along z)
    np.testing.assert_allclose(log_off[:, 0], log_off[:, 1], atol=1e-6)


def test_a_gripper_that_just_closed_does_not_spend_the_settle():
    """Experiment 1: closing on the part pushes the wrist; with grip_steady_s the settle
    waits for the gripper command to be steady before a force counts as the first touch."""
    s = TouchSettle(SettleConfig(enabled=True, hold_s=0.1, grip_steady_s=0.2))
    p = START.copy()
    for _ in range(10):  # open, no force
        s.apply(p, p, DOWN, 0.2, START, DT, gripper=0.032)
    for i in range(1, 25):  # closing: a push at the wrist while the width changes
        s.apply(p, p, DOWN, 3.0, START, DT, gripper=0.032 - 0.0013 * i)
    assert s.ticks == 0 and not s.holding
    for _ in range(int(0.2 / DT) + 1):  # closed and steady, no touch yet
        s.apply(p, p, DOWN, 0.2, START, DT, gripper=0.0)
    s.apply(p, p, DOWN, 3.0, START, DT, gripper=0.0)  # the part touches the board
    assert s.holding and s.ticks == 1


def test_a_gripper_steady_from_the_start_arms_the_settle_at_once():
    s = TouchSettle(SettleConfig(enabled=True, hold_s=0.1, grip_steady_s=1.5))
    s.apply(START, START, DOWN, 3.0, START, DT, gripper=0.02)
    assert s.holding
    with pytest.raises(ValueError, match="grip_steady_s"):
        SettleConfig(grip_steady_s=-1.0)
