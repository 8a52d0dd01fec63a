"""The runtime on the real simulated world (trantac.sim.SlotWorld): a hostile policy that
pushes straight into the board, and the watchdog when the IMU stream goes silent."""

import numpy as np
import pytest

from trantac.runtime import AdmittanceConfig, ControlLoop, LoopConfig, SafetyConfig, Target
from trantac.runtime.backends import sim_backend
from trantac.runtime.tilt import TiltGuardConfig

sim = pytest.importorskip("trantac.sim.world")


class PushDown:
    """Asks for the current pose 2 cm further along the approach axis, every call."""

    def __init__(self, world, depth=0.02):
        self.world, self.depth = world, depth

    def reset(self):
        pass

    def observe(self, obs):
        assert obs["observation.imu.left"].shape == (146, 6)

    def predict_chunk(self):
        from trantac.geometry import quat_to_mat

        p, q = self.world.ee_pose()
        t = Target(p + self.depth * quat_to_mat(q)[:, 2], q, self.world.gripper_command())
        return np.tile(t.to_action(), (16, 1))


class Sideways:
    """Lifts 5 mm and moves 2 cm along world x, in free space."""

    def __init__(self, world):
        self.world = world
        self.goal = None

    def reset(self):
        p, q = self.world.ee_target()
        self.goal = Target(p + np.array([0.02, 0.0, 0.005]), q, self.world.gripper_command())

    def observe(self, obs):
        pass

    def predict_chunk(self):
        return np.tile(self.goal.to_action(), (16, 1))


@pytest.fixture(scope="module")
def world():
    from trantac.sim.config import WorldConfig

    w = sim.SlotWorld(WorldConfig(render=False))
    yield w
    w.close()


def start(world, obj, direction, delta, policy_cls, cfg=None):
    world.reset(seed=11, object=obj, delta_mm=delta, direction=direction)
    be = sim_backend(world, camera=False)
    be.robot.wait_until(world.time + 146 * world.imu_dt)
    return be, ControlLoop(be.robot, policy_cls(world), be.tactile, None, cfg or LoopConfig())


@pytest.mark.parametrize("guard", [False, True], ids=["admittance", "with-tilt-guard"])
@pytest.mark.parametrize("obj,direction,delta", [("prism40", "+x", 1.0), ("usb", "-y", 3.0), ("key", "+y", 2.0)])
def test_hostile_policy_never_exceeds_the_force_limit(world, obj, direction, delta, guard):
    cfg = LoopConfig(tilt_guard=TiltGuardConfig(enabled=guard))
    be, loop = start(world, obj, direction, delta, PushDown, cfg)
    peak = [0.0]
    loop.run(1.5, gripper_width=world.gripper_command(), workspace_reference=world.privileged()["slot_pos"],
             on_tick=lambda t, lp: peak.__setitem__(0, max(peak[0], world.contact_force())))
    limit = loop.cfg.admittance.force_limit_n
    assert peak[0] <= 1.10 * limit, f"contact force {peak[0]:.2f} N over the {limit} N limit"
    assert loop.stats.max_force_n <= 1.10 * limit
    if guard:  # it pressed into the board (the eased press may then let the object in)
        assert peak[0] > 0.5 * loop.cfg.admittance.setpoint_n
    else:  # the admittance alone: still pressing at the end, so the limit was tested
        assert world.contact_force() > 0.5 * loop.cfg.admittance.setpoint_n


def test_without_admittance_the_same_push_is_far_over_the_limit(world):
    cfg = LoopConfig(admittance=AdmittanceConfig(enabled=False))
    be, loop = start(world, "prism40", "+x", 1.0, PushDown, cfg)
    peak = [0.0]
    loop.run(1.0, gripper_width=world.gripper_command(), workspace_reference=world.privileged()["slot_pos"],
             on_tick=lambda t, lp: peak.__setitem__(0, max(peak[0], world.contact_force())))
    assert peak[0] > 2 * loop.cfg.admittance.force_limit_n


def test_stale_imu_stream_holds_position_then_resumes(world):
    cfg = LoopConfig(safety=SafetyConfig(max_speed_m_s=0.02))
    be, loop = start(world, "prism40", "+x", 1.0, Sideways, cfg)
    log = []

    def on_tick(t, lp):
        be.tactile.paused = 0.3 <= t - lp.t0 < 1.0  # the IMU stream is silent for 0.7 s
        log.append((t - lp.t0, world.ee_target()[0][0]))

    stats = loop.run(2.0, gripper_width=world.gripper_command(), on_tick=on_tick)
    t, x = np.array(log).T
    x0 = x[0]
    stale = loop.cfg.safety.stale_after_s
    assert x[t < 0.3][-1] - x0 > 0.003  # it was moving before the stall
    frozen = x[(t > 0.3 + stale + 0.02) & (t < 1.0)]
    assert len(frozen) > 100 and np.ptp(frozen) < 1e-9  # held exactly still while stale
    assert stats.stale_ticks >= len(frozen)
    assert x[-1] - frozen[-1] > 0.005  # and moving again once samples flow
    assert abs(world.ee_target()[0][0] - (x0 + 0.02)) < 2e-3


@pytest.fixture(scope="module")
def rect_world():
    from trantac.sim.insertion.config import InsertionWorldConfig
    from trantac.sim.insertion.world import InsertionWorld

    w = InsertionWorld(InsertionWorldConfig(task="fmb_rect", render=False))
    yield w
    w.close()


@pytest.mark.parametrize("limited", [True, False], ids=["torsion-limit", "no-torsion-limit"])
def test_a_hostile_twist_of_a_peg_in_its_hole_is_limited_only_with_the_torsion_limit(rect_world, limited):
    """The FMB rectangle held 5 mm into its hole; a policy that turns the hand 0.3 rad past
    its pose at every call: the walls take the twist as a couple the wrist's force misses."""
    import dataclasses

    from trantac.evaluation.hostile import twist_case
    from trantac.runtime.torsion import TorsionConfig

    cfg = LoopConfig() if limited else dataclasses.replace(LoopConfig(), torsion=TorsionConfig(enabled=limited))
    r = twist_case(rect_world, 0.3, cfg, 2.0)
    limit = cfg.admittance.force_limit_n
    if limited:
        assert r["max_contact_force_n"] <= 1.10 * limit
        assert r["max_torsion_nm"] <= cfg.torsion.limit_nm
        assert r["max_torsion_nm"] > cfg.torsion.setpoint_nm  # it did twist: the limit was tested
        assert r["held"]
    else:
        assert r["max_contact_force_n"] > 3 * limit
