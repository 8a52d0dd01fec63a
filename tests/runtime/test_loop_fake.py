"""The control loop against the fake world (tests/runtime/fakes.py): tracking, the force
limit under a hostile policy, bad actions, stale observations, charged latency."""

import numpy as np
import pytest

from trantac.geometry import quat_to_mat
from trantac.runtime import AdmittanceConfig, ControlLoop, LoopConfig, SafetyConfig
from trantac.runtime.backends import sim_backend

from .fakes import DOWN, ConstantPolicy, FakeWorld, NaNPolicy


def make(policy, cfg=None, camera=False, start=(0.0, 0.0, 0.08)):
    world = FakeWorld(start=start)
    be = sim_backend(world, camera=camera)
    be.robot.wait_until(200 * world.physics_dt)  # fill the IMU window before the loop starts
    return world, be, ControlLoop(be.robot, policy, be.tactile, be.camera, cfg or LoopConfig())


def test_tracks_a_free_space_target_at_the_policy_rate():
    goal = np.array([0.01, -0.005, 0.07])
    policy = ConstantPolicy(goal)
    world, be, loop = make(policy, camera=True)
    stats = loop.run(1.0, gripper_width=0.04)
    assert np.linalg.norm(world.pos - goal) < 5e-4
    assert stats.frames == 24 and stats.policy_calls == 12  # 24 Hz frames, 12 Hz policy
    assert stats.ticks == 250 and stats.hold_ticks < 10
    assert world.renders == 24
    assert stats.max_force_n == 0.0


def test_hostile_policy_pushing_into_the_board_is_force_limited():
    # A target 3 cm below the surface: pure position control would press with ~55 N.
    policy = ConstantPolicy([0.0, 0.0, FakeWorld.L - 0.03])
    world, be, loop = make(policy)
    stats = loop.run(3.0, gripper_width=0.04, workspace_reference=np.zeros(3))
    limit = AdmittanceConfig().force_limit_n
    assert world.contact_force() > 0.5 * AdmittanceConfig().setpoint_n  # it does press: not vacuous
    assert world.max_contact <= 1.10 * limit  # every physics step, not only every tick
    assert stats.max_force_n <= 1.10 * limit


def test_without_admittance_the_same_push_exceeds_the_limit():
    cfg = LoopConfig(admittance=AdmittanceConfig(enabled=False))
    world, be, loop = make(ConstantPolicy([0.0, 0.0, FakeWorld.L - 0.03]), cfg)
    loop.run(3.0, gripper_width=0.04, workspace_reference=np.zeros(3))
    assert world.max_contact > 20.0


def test_nan_actions_are_rejected_and_the_arm_holds():
    world, be, loop = make(NaNPolicy([0.03, 0.0, 0.07]))
    start = world.pos.copy()
    stats = loop.run(0.5, gripper_width=0.04)
    assert stats.rejected_chunks == stats.policy_calls > 0
    assert np.linalg.norm(world.pos - start) < 1e-6
    assert stats.hold_ticks == stats.ticks


def test_stale_observations_hold_position_then_resume():
    goal = np.array([0.04, 0.0, 0.08])
    cfg = LoopConfig(safety=SafetyConfig(max_speed_m_s=0.02))
    world, be, loop = make(ConstantPolicy(goal), cfg)
    positions = []

    def on_tick(t, lp):
        be.tactile.paused = 0.3 <= t < 1.2  # the IMU stream goes silent for 0.9 s
        positions.append((t, world.target[0]))

    stats = loop.run(3.5, gripper_width=0.04, on_tick=on_tick)
    p = dict(positions)
    ts = np.array(sorted(p))
    x = np.array([p[t] for t in ts])
    stale_after = loop.cfg.safety.stale_after_s
    # Moving before the stall, frozen from stale detection until the stream resumes...
    assert x[ts < 0.3][-1] > 0.003
    frozen = x[(ts > 0.3 + stale_after + 0.05) & (ts < 1.2)]
    assert len(frozen) > 100 and np.ptp(frozen) < 1e-9
    assert stats.stale_ticks >= len(frozen)
    # ...and on its way to the goal again afterwards.
    assert np.linalg.norm(world.pos - goal) < 1e-3


def test_latency_is_charged_to_the_simulated_clock():
    goal = np.array([0.02, 0.0, 0.08])
    first_move = {}
    for latency in (0.0, 0.2):
        world, be, loop = make(ConstantPolicy(goal), LoopConfig(latency=latency))

        def on_tick(t, lp, w=world, key=latency):
            if key not in first_move and w.target[0] > 1e-6:
                first_move[key] = t

        stats = loop.run(0.6, gripper_width=0.04, on_tick=on_tick)
    t0 = FakeWorld.physics_dt * 200
    assert first_move[0.0] - t0 < 0.005
    assert first_move[0.2] - t0 == pytest.approx(0.2, abs=0.005)
    assert len(stats.inference_s) > 0


def test_orientation_target_is_slerped_and_rate_limited():
    ang = 0.4
    q = np.array([np.cos(ang / 2), np.sin(ang / 2), 0, 0])
    q_goal = np.array([q[0] * DOWN[0] - q[1] * DOWN[1], q[0] * DOWN[1] + q[1] * DOWN[0], 0, 0])
    world, be, loop = make(ConstantPolicy([0.0, 0.0, 0.08], quat=q_goal))
    quats = []
    loop.run(1.0, gripper_width=0.04, on_tick=lambda t, lp: quats.append(world.target_quat.copy()))
    from trantac.geometry import quat_angle

    steps = [quat_angle(a, b) for a, b in zip(quats, quats[1:])]
    assert max(steps) <= loop.cfg.safety.max_angular_speed_rad_s * loop.cfg.control_dt + 1e-9
    assert quat_angle(quats[-1], q_goal) < 1e-6


class _FlippingWallWorld(FakeWorld):
    """A wrist force that flips sign, as when a tilted long peg levers about the hole's
    edge: the wall pushes the tool -y with 30 N, then +y with 50 N."""

    def wrench(self) -> np.ndarray:
        fy = 0.0 if self.time < 0.3 else (-30.0 if self.time < 0.5 else 50.0)
        return np.concatenate([quat_to_mat(self.quat).T @ np.array([0.0, fy, 0.0]), np.zeros(3)])


def test_the_admittance_offset_cannot_jerk_the_arm_when_the_wall_force_flips():
    world = _FlippingWallWorld()
    be = sim_backend(world, camera=False)
    be.robot.wait_until(200 * world.physics_dt)
    loop = ControlLoop(be.robot, ConstantPolicy([0.0, 0.025, 0.08]), be.tactile, be.camera, LoopConfig())
    sent = []
    loop.run(1.0, gripper_width=0.04, on_tick=lambda t, lp: sent.append(world.target.copy()))
    steps = np.linalg.norm(np.diff(np.array(sent), axis=0), axis=1)
    assert np.max(np.abs(loop.admittance.offset)) > 0.01  # the offset does swing: not vacuous
    assert steps.max() <= loop.cfg.safety.max_speed_m_s * loop.cfg.control_dt + 1e-9


class _RecordingPolicy(ConstantPolicy):
    def observe(self, obs) -> None:
        super().observe(obs)
        self.seen = getattr(self, "seen", []) + [obs["observation.imu.left"], obs["observation.imu.right"]]


@pytest.mark.parametrize("zeroed", [False, True])
def test_imu_zeroed_control_gives_the_policy_and_the_tilt_guard_no_touch(zeroed):
    """LoopConfig.zero_imu_readings (Experiment 2's IMU-zeroed control): both tips' readings
    are 0 in SI when the policy and the tilt guard get them; without it the chips' noise."""
    policy = _RecordingPolicy([0.0, 0.0, 0.07])
    world, be, loop = make(policy, LoopConfig(zero_imu_readings=zeroed))
    guard_seen = []
    observe = loop.tilt_guard.observe
    loop.tilt_guard.observe = lambda left, right, **kw: (guard_seen.extend([left, right]), observe(left, right, **kw))
    stats = loop.run(0.5, gripper_width=0.04)
    assert len(policy.seen) == len(guard_seen) == 2 * stats.frames > 0
    for seen in (np.concatenate(policy.seen), np.concatenate(guard_seen)):
        assert seen.any() != zeroed


class _OpeningPolicy(ConstantPolicy):
    def observe(self, obs) -> None:
        super().observe(obs)
        self.openings = getattr(self, "openings", []) + [obs.get("observation.state.gripper")]


def test_the_measured_gripper_opening_is_observed_where_the_robot_can_tell_it():
    policy = _OpeningPolicy([0.0, 0.0, 0.07], width=0.03)
    world, be, loop = make(policy)
    loop.run(0.3, gripper_width=0.04)
    assert policy.openings and all(o is None for o in policy.openings)  # FakeWorld cannot tell
    policy = _OpeningPolicy([0.0, 0.0, 0.07], width=0.03)
    world, be, loop = make(policy)
    world.gripper_width = lambda: world.width - 0.001  # measured: squeezed 1 mm under the command
    loop.run(0.3, gripper_width=0.04)
    seen = np.array([o for o in policy.openings])
    assert seen.shape[1:] == (1,) and seen.dtype == np.float32
    assert seen[-1, 0] == pytest.approx(0.029, abs=1e-6)  # the policy's own command, measured
