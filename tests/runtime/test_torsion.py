"""The torsion limit (runtime/torsion.py): passive under its setpoint, yields along the
torsion above it, lets go when it is gone; in the loop, a policy that turns the hand
against an object held in a keyed hole cannot twist it past the limit."""

import numpy as np
import pytest

from trantac import geometry as geo
from trantac.runtime import ControlLoop, LoopConfig
from trantac.runtime.backends import sim_backend
from trantac.runtime.torsion import TorsionConfig, TorsionLimiter, turn_about

from .fakes import DOWN, ConstantPolicy, FakeWorld

AXIS = geo.approach_axis(DOWN)  # world -z
DT = 1.0 / 250.0


def _turned(angle: float) -> np.ndarray:
    return geo.quat_mul(geo.axis_angle_to_quat(AXIS, angle), DOWN)


def test_turn_about_reads_the_signed_angle_about_an_axis():
    assert turn_about(AXIS, DOWN, _turned(0.3)) == pytest.approx(0.3)
    assert turn_about(AXIS, _turned(0.3), DOWN) == pytest.approx(-0.3)
    tilt = geo.quat_mul(geo.axis_angle_to_quat([1.0, 0.0, 0.0], 0.2), DOWN)
    assert turn_about(AXIS, DOWN, tilt) == pytest.approx(0.0, abs=1e-12)


def test_passive_under_the_setpoint():
    lim = TorsionLimiter()
    q = _turned(0.2)
    for _ in range(100):
        out = lim.update(q, 0.9 * lim.cfg.setpoint_nm * AXIS, DT)
    np.testing.assert_array_equal(out, q)
    assert lim.offset_rad == 0.0 and lim.active_ticks == 0


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_yields_along_the_torsion_and_lets_go_when_it_is_gone(sign):
    lim = TorsionLimiter()
    for _ in range(50):  # 0.2 s at the limit, on the torsion's side
        out = lim.update(DOWN, sign * lim.cfg.limit_nm * AXIS, DT)
    turned = turn_about(AXIS, DOWN, out)
    assert sign * turned > 0.05  # turned along the torque the environment applies
    for _ in range(int(lim.cfg.max_turn_rad / (lim.cfg.contact_turn_speed_rad_s * DT)) + 1):  # the slowest release
        out = lim.update(DOWN, np.zeros(3), DT)
    assert lim.offset_rad == 0.0
    np.testing.assert_allclose(out, DOWN)


def test_a_broken_reading_holds_the_offset_and_the_layer_can_be_off():
    lim = TorsionLimiter()
    for _ in range(25):
        lim.update(DOWN, lim.cfg.limit_nm * AXIS, DT)
    held = lim.offset_rad
    lim.update(DOWN, np.array([np.nan, 0.0, 0.0]), DT)
    assert 0.0 < lim.offset_rad <= held + 1e-12  # releases at most: a NaN does not push it
    off = TorsionLimiter(TorsionConfig(enabled=False))
    np.testing.assert_array_equal(off.update(DOWN, 10.0 * AXIS, DT), DOWN)


@pytest.mark.parametrize("bad", [dict(limit_nm=0.0), dict(setpoint_fraction=1.5), dict(ki=0.0),
                                 dict(max_turn_rad=-1.0), dict(contact_fraction=1.0)])
def test_config_refuses_nonsense(bad):
    with pytest.raises(ValueError):
        TorsionConfig(**bad)


class _KeyedHoleWorld(FakeWorld):
    """The held object sits in a keyed hole from the start: turning the hand about its
    approach axis twists the tips (2.7 N m/rad, the FMB rectangle's grasp about the approach
    axis, TipParams.lumped_table), which push back on the tool."""

    K_TORSION = 2.7

    def torsion(self) -> float:
        return -self.K_TORSION * turn_about(AXIS, DOWN, self.quat)

    def wrench(self) -> np.ndarray:
        # the moment about the TCP along gripper +z (the approach axis) is the torsion
        return np.concatenate([super().wrench()[:3], [0.0, 0.0, self.torsion()]])


def _turn_against_the_hole(cfg: LoopConfig):
    world = _KeyedHoleWorld()
    be = sim_backend(world, camera=False)
    be.robot.wait_until(200 * world.physics_dt)
    loop = ControlLoop(be.robot, ConstantPolicy([0.0, 0.0, 0.08], quat=_turned(0.8)), be.tactile, be.camera, cfg)
    torsion, quats = [], []

    def on_tick(t, lp):
        torsion.append(abs(world.torsion()))
        quats.append(world.target_quat.copy())

    stats = loop.run(3.0, gripper_width=0.04, on_tick=on_tick)
    return np.array(torsion), np.array(quats), stats, loop


def test_a_policy_turning_the_hand_against_a_keyed_hole_is_torsion_limited():
    cfg = LoopConfig()
    torsion, quats, stats, loop = _turn_against_the_hole(cfg)
    limit = cfg.torsion.limit_nm
    assert torsion[-1] > 0.5 * cfg.torsion.setpoint_nm  # it does twist: not vacuous
    assert torsion.max() <= 1.10 * limit
    assert stats.max_torsion_nm == pytest.approx(torsion.max(), rel=0.05)
    assert stats.torsion_ticks > 0
    # the sum sent to the arm keeps the angular speed limit
    steps = [geo.quat_angle(a, b) for a, b in zip(quats[:-1], quats[1:])]
    assert max(steps) <= cfg.safety.max_angular_speed_rad_s * cfg.control_dt * (1 + 1e-5)


def test_without_the_torsion_limit_the_same_turn_twists_far_past_it():
    import dataclasses

    cfg = dataclasses.replace(LoopConfig(), torsion=TorsionConfig(enabled=False))
    torsion, _, _, _ = _turn_against_the_hole(cfg)
    assert torsion.max() > 5.0 * cfg.torsion.limit_nm


def test_the_wrench_moment_is_taken_about_the_tcp():
    """A flange sensor 12 cm behind the TCP: a force through the TCP has no moment there,
    a pure couple keeps its moment, both turned into the world by the pose."""
    from trantac.runtime.robot.base import Robot

    class _FlangeRobot(Robot):
        wrench_point_in_tcp = (0.0, 0.0, -0.12)

        def __init__(self, w):
            self.w = np.asarray(w, float)

        def time(self):
            return 0.0

        def wait_until(self, t):
            pass

        def ee_pose(self):
            return np.zeros(3), DOWN.copy()

        def wrench(self):
            return self.w

        def set_ee_target(self, pos, quat):
            pass

        def set_gripper(self, width_m):
            pass

    force = np.array([1.0, 0.0, 0.0])
    through_tcp = np.concatenate([force, np.cross(-np.array(_FlangeRobot.wrench_point_in_tcp), force)])
    f, m = _FlangeRobot(through_tcp).contact_wrench_world()
    np.testing.assert_allclose(f, geo.quat_to_mat(DOWN) @ force)
    np.testing.assert_allclose(m, 0.0, atol=1e-12)
    _, m = _FlangeRobot([0.0, 0.0, 0.0, 0.0, 0.0, 0.2]).contact_wrench_world()
    np.testing.assert_allclose(m, 0.2 * AXIS, atol=1e-12)  # gripper +z is the approach axis
