"""The tilt guard: its estimate from the chips' gravity readings, checked against the
simulated hand, and what it does to the target."""

from __future__ import annotations

import numpy as np
import pytest

from trantac import geometry as geo
from trantac.runtime.tilt import G, TiltGuard, TiltGuardConfig, tilt_from_imu
from trantac.sensing.mounting import CHIP_AXES

DOWN_Q = np.array([0.0, 1.0, 0.0, 0.0])  # gripper pointing down (180 degrees about world x)


def _chip_reading(side: str, r_tip: np.ndarray) -> np.ndarray:
    """Specific force (3,) a chip reads at rest when its tip is turned by r_tip (gripper
    frame); gravity is +z of a gripper that points down."""
    x, y = (np.asarray(a, float) for a in CHIP_AXES[side])
    chip = np.stack([x, y, np.cross(x, y)], axis=1)  # chip axes in the gripper frame
    f = np.array([0.0, 0.0, -G])  # the accelerometer reads minus gravity
    return (r_tip @ chip).T @ f


@pytest.mark.parametrize("axis,index", [((1, 0, 0), 0), ((0, 1, 0), 1)])
@pytest.mark.parametrize("angle", [-0.03, 0.01, 0.05])
def test_estimate_matches_the_chip_mounting(axis, index, angle):
    r = geo.quat_to_mat(geo.axis_angle_to_quat(np.array(axis, float), angle))
    rest = {s: _chip_reading(s, np.eye(3)) for s in ("left", "right")}
    turned = {s: _chip_reading(s, r) for s in ("left", "right")}
    est = tilt_from_imu(turned["left"] - rest["left"], turned["right"] - rest["right"])
    assert est[index] == pytest.approx(angle, rel=0.02)
    assert abs(est[1 - index]) < 1e-3 * abs(angle) + 1e-9


def test_estimate_in_the_simulated_world():
    """Turn the simulated hand 20 mrad about its own y, then x: the guard, fed the tips'
    IMU windows, reads the turn with its sign (the tips turn with the hand in free air)."""
    from trantac.sensing.imu_model import IMUSpec
    from trantac.sim.config import WorldConfig
    from trantac.sim.world import SlotWorld

    w = SlotWorld(WorldConfig(render=False, imu=IMUSpec(noise=False)))
    for axis, index in (((0, 1, 0), 1), ((1, 0, 0), 0)):
        w.reset(3, object="prism40", delta_mm=2.0, direction="+x")
        scale = w.imu_scale
        guard = TiltGuard()
        rest = w.advance(146)
        guard.observe(rest.left * scale, rest.right * scale)
        p, q = w.ee_target()
        turned = geo.quat_mul(q, geo.axis_angle_to_quat(np.array(axis, float), 0.02))  # about the gripper's axis
        w.set_ee_target(p, turned, duration=0.2)
        for _ in range(12):  # one window per frame, as the control loop feeds it (0.5 s)
            b = w.advance(146)
            guard.observe(b.left * scale, b.right * scale)
        assert guard.tilt[index] == pytest.approx(0.02, abs=0.003), (axis, guard.tilt)
        assert abs(guard.tilt[1 - index]) < 0.003


def test_gyro_keeps_the_hand_acceleration_out_of_the_estimate():
    """A sideways acceleration of the hand reads on the accelerometers exactly as a turn
    does; with the gyros fused in (the default) the guard sees no turn, the accelerometers
    alone see one, and a real turn is read at once by both."""
    rest = np.zeros((146, 6))
    rest[:, 1] = -G
    push = rest.copy()
    push[:, 0] += 0.4  # 0.4 m/s^2 along gripper +x: left chip ax +, right chip ax - (as 41 mrad about y)
    fused, accel_only = TiltGuard(), TiltGuard(TiltGuardConfig(gyro_time_constant_s=0.0))
    for g in (fused, accel_only):
        g.observe(rest, rest)
        for _ in range(6):  # a quarter of a second of stick-slip
            right = rest.copy()
            right[:, 0] -= 0.4
            g.observe(push, right)
    assert accel_only.tilt[1] == pytest.approx(0.4 / G, rel=1e-6)
    assert abs(fused.tilt[1]) < 0.3 * 0.4 / G  # well inside the dead band
    turn = TiltGuard()
    _fed(turn, (0.0, 0.04))
    assert turn.tilt[1] == pytest.approx(0.04, rel=0.01) and abs(turn.tilt[0]) < 1e-6


def _fed(guard: TiltGuard, tilt_xy: tuple[float, float]) -> None:
    """Feed a rest window, then one in which the tips turned by tilt_xy (rad about gripper
    x, y) from the guard's current estimate, with the gyro rates of that turn, and which
    ends reading the given tilt."""
    rest = np.zeros((146, 6))
    rest[:, 1] = -G
    guard.observe(rest, rest)
    rate = (np.asarray(tilt_xy) - guard.tilt) * 3500.0 / 146  # the turn, spread over the window
    left, right = rest.copy(), rest.copy()
    left[:, 2], right[:, 2] = G * tilt_xy[0], -G * tilt_xy[0]
    left[:, 0], right[:, 0] = G * tilt_xy[1], -G * tilt_xy[1]
    left[:, 3], right[:, 3] = rate[0], -rate[0]  # about x: left gx +, right gx -
    left[:, 5], right[:, 5] = -rate[1], rate[1]  # about y: left gz -, right gz +
    guard.observe(left, right)


def test_holds_back_the_hand_running_ahead_and_eases_the_press():
    cfg = TiltGuardConfig()
    guard = TiltGuard(cfg)
    _fed(guard, (0.0, -0.05))  # turned about -y: the bottom trails at -x
    dt, v = 0.004, 5e-3
    pos = np.zeros(3)
    out = guard.apply(pos, DOWN_Q, dt)
    r = geo.quat_to_mat(DOWN_Q)
    for _ in range(100):  # the policy keeps sliding +x, away from the bottom
        pos = pos + r[:, 0] * v * dt
        out = guard.apply(pos, DOWN_Q, dt)
    assert guard.active and guard.active_ticks == 101
    rel = r.T @ out
    assert abs(rel[0]) < 1e-9  # not one micrometre further ahead
    assert rel[2] == pytest.approx(0.0)  # it pushes nothing: the press is the admittance's
    assert guard.press_scale == cfg.eased_press_fraction
    for _ in range(100):  # sliding back towards the bottom is let through
        pos = pos - r[:, 0] * v * dt
        out = guard.apply(pos, DOWN_Q, dt)
    assert (r.T @ out)[0] == pytest.approx(-v * 100 * dt)


def test_releases_once_straight_and_leaves_small_tilts_alone():
    guard = TiltGuard()
    _fed(guard, (0.04, 0.0))
    pos = np.zeros(3)
    r = geo.quat_to_mat(DOWN_Q)
    for i in range(50):  # about +x: the bottom is at -y, the hand runs to +y
        guard.apply(pos + r[:, 1] * 1e-4 * i, DOWN_Q, 0.004)
    assert np.linalg.norm(guard.lateral) > 4e-3 and guard.press_scale < 1
    _fed(guard, (0.005, 0.0))  # straight again: the policy gets its target back
    target = pos + r[:, 1] * 5e-3
    for _ in range(2000):
        out = guard.apply(target, DOWN_Q, 0.004)
    assert not guard.active and guard.press_scale == 1.0
    np.testing.assert_allclose(out, target, atol=1e-12)
    quiet = TiltGuard()
    _fed(quiet, (0.02, -0.02))  # inside the dead band: nothing happens
    np.testing.assert_allclose(quiet.apply(target, DOWN_Q, 0.004), target)
    assert quiet.active_ticks == 0


def test_a_band_of_its_own_about_x():
    """dead_band_x_rad narrows the band about gripper x only: 10 mrad about x is held back
    with a 5 mrad x band and left alone with the default; 30 mrad about y stays inside."""
    r = geo.quat_to_mat(DOWN_Q)
    for band_x, acts in ((None, False), (0.005, True)):
        guard = TiltGuard(TiltGuardConfig(dead_band_x_rad=band_x))
        _fed(guard, (0.01, 0.0))
        for i in range(20):  # about +x: the bottom is at -y, the hand runs to +y
            guard.apply(r[:, 1] * 1e-4 * i, DOWN_Q, 0.004)
        assert (guard.active_ticks > 0) == acts
    guard = TiltGuard(TiltGuardConfig(dead_band_x_rad=0.005))
    _fed(guard, (0.0, 0.03))
    guard.apply(np.zeros(3), DOWN_Q, 0.004)
    assert guard.active_ticks == 0
    with pytest.raises(ValueError):
        TiltGuardConfig(dead_band_x_rad=0.0)


def test_disabled_and_broken_windows():
    guard = TiltGuard(TiltGuardConfig(enabled=False))
    _fed(guard, (0.1, 0.1))
    np.testing.assert_allclose(guard.apply(np.ones(3), DOWN_Q, 0.004), np.ones(3))
    g = TiltGuard()
    _fed(g, (0.0, 0.05))
    before = g.tilt.copy()
    g.observe(np.full((146, 6), np.nan), np.zeros((146, 6)))  # a broken window changes nothing
    np.testing.assert_array_equal(g.tilt, before)
    with pytest.raises(ValueError):
        TiltGuardConfig(dead_band_rad=0.0)


def test_admittance_presses_lighter_when_asked():
    """press_scale lowers the setpoint: a steady 1 N push is left alone at the full 1.5 N
    setpoint and backed away from at 0.4 of it (0.6 N)."""
    from trantac.runtime.admittance import AdmittanceConfig, AdmittanceController

    up = np.array([0.0, 0.0, 1.0])  # the board pushes the tool up
    target = np.zeros(3)
    for scale, moves in ((1.0, False), (0.4, True)):
        adm = AdmittanceController(AdmittanceConfig())
        for _ in range(50):
            out = adm.update(target, 1.0 * up, 0.004, approach=-up, press_scale=scale)
        assert (out[2] > 1e-4) == moves, (scale, out)


def _tilted(tilt_y: float) -> tuple[np.ndarray, np.ndarray]:
    """Windows of tips at rest turned by tilt_y about gripper y (accelerometers only)."""
    left, right = np.zeros((146, 6)), np.zeros((146, 6))
    left[:, 1] = right[:, 1] = -G
    left[:, 0], right[:, 0] = G * tilt_y, -G * tilt_y
    return left, right


def test_an_armed_later_guard_ignores_the_grasp_and_the_carry_and_tares_over_the_board():
    """Experiment 1's arming: nothing is read before the grip has been steady and the hand
    slow; then the part's hanging turn is the new zero and a further turn reads as usual."""
    cfg = TiltGuardConfig(arm_speed_m_s=0.03, arm_hold_s=0.5, arm_grip_steady_s=1.5)
    guard = TiltGuard(cfg)
    frame = 1 / 24
    hand = np.zeros(3)
    for _ in range(24):  # 1 s still with the gripper open: no grasp yet, so not armed
        guard.observe(*_tilted(0.0), hand_pos=hand, gripper=0.04)
    assert not guard.armed
    for k in range(96):  # closed, then carried at 70 mm/s for 4 s, the part swinging 60 mrad
        hand = hand + np.array([0.07 * frame, 0.0, 0.0])
        guard.observe(*_tilted(0.06 * (-1) ** k), hand_pos=hand, gripper=0.0)
    assert not guard.armed and not np.any(guard.tilt) and guard.max_tilt == 0.0
    assert np.array_equal(guard.apply(np.ones(3), DOWN_Q, 0.004), np.ones(3))  # holds nothing back
    for _ in range(12):  # slowed to 10 mm/s over the board, the part hanging at 50 mrad
        hand = hand + np.array([0.01 * frame, 0.0, 0.0])
        guard.observe(*_tilted(0.05), hand_pos=hand, gripper=0.0)
    assert guard.armed and np.abs(guard.tilt).max() < 1e-9  # re-tared on the hanging part
    for _ in range(48):  # an edge catches: 40 mrad more, held 2 s (the gyro-fused estimate follows)
        guard.observe(*_tilted(0.09), hand_pos=hand, gripper=0.0)
    assert guard.tilt[1] == pytest.approx(0.04, rel=0.2)


def test_arming_needs_the_grasp_to_have_settled():
    guard = TiltGuard(TiltGuardConfig(arm_speed_m_s=0.03, arm_hold_s=0.5, arm_grip_steady_s=1.5))
    for k in range(30):  # the hand still, but the gripper closing step by step
        guard.observe(*_tilted(0.0), hand_pos=np.zeros(3), gripper=0.04 - 0.0013 * k)
    assert not guard.armed
    for _ in range(37):  # steady 1.5 s: armed
        guard.observe(*_tilted(0.0), hand_pos=np.zeros(3), gripper=0.0)
    assert guard.armed
    with pytest.raises(ValueError):
        TiltGuardConfig(arm_speed_m_s=0.0)
