"""The Experiment 1 demonstrator's stage logic, in a kinematic stand-in world (fast, no
MuJoCo): a TCP that follows its target, a peg that is carried once the fingers close on
it, a board that holds the peg up unless it is within the opening's capture width, a
wrist force from the arm's stiffness, and IMU windows that ring at each touch. The
physical behaviour is tested against the real world elsewhere; this pins the sequence
of felt transitions, the force bound and the ablation."""

from __future__ import annotations

import numpy as np
import pytest

from trantac.demonstrators.episode import run_with_options
from trantac.demonstrators.insertion import InsertionDemoConfig, InsertionDemonstrator, peck_points
from trantac.demonstrators.scene import SceneEstimate, wrap, yaw_of
from trantac import geometry as geo

DOWN_R = np.diag([1.0, -1.0, -1.0])  # gripper pointing down, heading 0
K_ARM = 4000.0  # N/m
CAPTURE = 0.5e-3  # m: within this of the hole's centre (per axis) the peg drops in
GRIP_WIDTH = 0.02


class StandInWorld:
    """Implements what run_with_options and the demonstrator use of an env."""

    frame_dt = 1 / 24

    def __init__(self, hole_xy=(0.0, 0.0), yaw=0.05):
        self.hole = np.array([*hole_xy, 0.0])
        self.yaw = yaw
        self.unwrapped = self
        self.world = self

    # env API
    def reset(self, seed=None, options=None):
        self.rng = np.random.default_rng(seed)
        self.t = 0.0
        self.bottom = np.array([0.1, 0.05, -0.05])  # object bottom on the table
        self.grasp = self.bottom + np.array([0.0, 0.0, 0.09])
        self.tcp = self.grasp + np.array([0.01, -0.01, 0.03])
        self.R = geo.quat_to_mat(geo.axis_angle_to_quat(np.array([0, 0, 1.0]), self.yaw)) @ DOWN_R
        self.width, self.attached, self.offset = 0.05, False, None
        self.close_frames, self.force, self.ring, self.contact_force = 0, np.zeros(3), 0.0, 0.0
        self.last_imu = None
        return self._obs(), self._info()

    def step(self, action):
        a = np.asarray(action, dtype=np.float64)
        target, self.R, width = a[:3], geo.rot6d_to_mat(a[3:9]), float(a[9])
        was_touching = self.contact_force > 0
        self._close(width)
        self._move(target)
        self.t += self.frame_dt
        if self.contact_force > 0 and not was_touching:
            self.ring = 5.0
        info = self._info()
        return self._obs(), 0.0, info["is_success"], self.t > 30.0, info

    def _close(self, width):
        self.width = width
        if width < GRIP_WIDTH and not self.attached:
            self.close_frames += 1
            if self.close_frames == 7:  # the pads meet the object (12 mm of travel at 40 mm/s)
                self.ring = 5.0
                self.attached = np.linalg.norm(self.tcp - self.grasp) < 1.5e-3
                self.offset = self.R.T @ (self.bottom - self.tcp)

    def _move(self, target):
        self.force[:] = 0.0
        self.contact_force = 0.0
        if not self.attached:
            self.tcp = target.copy()
            return
        bottom = target + self.R @ self.offset
        inside = np.all(np.abs((bottom - self.hole)[:2]) < CAPTURE)
        on_board = np.linalg.norm((bottom - self.hole)[:2]) < 0.03  # the table is elsewhere
        if bottom[2] < 0.0 and on_board and not inside:  # held up by the board: the arm's spring pushes
            pen = -bottom[2]
            self.force[2] = -K_ARM * pen  # gripper z is down: the board pushes along -z
            self.contact_force = K_ARM * pen
            target = target + np.array([0.0, 0.0, pen])
        self.tcp = target.copy()
        self.bottom = self.tcp + self.R @ self.offset

    def _obs(self):
        imu = self.rng.normal(0.0, 0.02, (146, 6))
        if self.ring:
            imu[-20:, :3] += self.ring
            self.ring = 0.0
        wrench = np.concatenate([self.force, np.zeros(3)]) + self.rng.normal(0.0, 0.05, 6)
        return {"observation.imu.left": imu.astype(np.float32), "observation.imu.right": imu.astype(np.float32),
                "observation.state.ee_pose": geo.pose_to_vec9(self.tcp, geo.mat_to_quat(self.R)).astype(np.float32),
                "observation.state.wrench": wrench.astype(np.float32)}

    def _info(self):
        depth = -float(self.bottom[2])
        inside = bool(np.all(np.abs((self.bottom - self.hole)[:2]) < CAPTURE))
        success = bool(self.attached and inside and depth >= 0.01)
        grasp_R = geo.quat_to_mat(geo.axis_angle_to_quat(np.array([0, 0, 1.0]), 0.0)) @ DOWN_R
        priv = {"task": "fmb_rect", "hole_pos": self.hole.copy(), "hole_quat": np.array([1.0, 0, 0, 0]),
                "grasp_tcp_pos": self.grasp.copy(), "grasp_tcp_quat": geo.mat_to_quat(grasp_R),
                "object_bottom": self.bottom.copy(), "object_quat": np.array([1.0, 0, 0, 0]),
                "open_width": 0.05, "success_depth": 0.01, "contact_force": self.contact_force,
                "stage": "success" if success else "x"}
        return {"privileged": priv, "is_success": success, "time": self.t}

    # world API
    def gripper_command(self):
        return self.width

    def gripper_width(self):
        return self.width

    def ee_pose(self):
        return self.tcp.copy(), geo.mat_to_quat(self.R)


def _run(cfg, seed=0):
    env, agent = StandInWorld(), InsertionDemonstrator(cfg)
    out = run_with_options(env, agent, seed, None)
    return out, [e["name"] for e in agent.events], agent


@pytest.mark.parametrize("seed", range(6))
def test_contact_strategy_finds_the_opening_by_feel(seed):
    out, names, agent = _run(InsertionDemoConfig(), seed)
    assert out.success, (agent.stage, names)
    order = [names.index(n) for n in ("close_command", "closing", "touch", "opening_found")]
    assert order == sorted(order)
    assert out.max_contact_force <= 5.0


def test_without_the_strategy_it_pushes_on_the_rim_and_fails():
    outs = [_run(InsertionDemoConfig(contact_strategy=False, max_time=16.0), s) for s in range(4)]
    assert not any(o.success for o, _, _ in outs)
    assert all("touch" in names and "opening_found" not in names for _, names, _ in outs)
    assert max(o.max_contact_force for o, _, _ in outs) <= 5.0


def test_the_estimate_is_off_by_the_configured_amount():
    env = StandInWorld()
    _, info = env.reset(seed=0)
    errs = []
    for s in range(200):
        est = SceneEstimate.from_privileged(info["privileged"], np.random.default_rng(s), (1e-3, 2e-3), (0.0, 0.5e-3),
                                            0.003)
        errs.append(np.linalg.norm(est.hole_pos - env.hole))
        assert abs(wrap(yaw_of(est.hole_R))) < 0.02
    assert 1e-3 - 1e-9 <= min(errs) and max(errs) <= 2e-3 + 1e-9


def test_peck_points_cover_the_disc_within_half_a_pitch_nearest_first():
    pitch, radius = 0.5e-3, 2e-3
    pts = peck_points(pitch, radius, 1.0)
    np.testing.assert_array_equal(pts[0], 0.0)  # the first touch itself
    rings = np.round(np.linalg.norm(pts, axis=1) / pitch)
    assert np.all(np.diff(rings) >= 0)  # ring by ring outwards
    grid = np.stack(np.meshgrid(*[np.linspace(-radius, radius, 41)] * 2), -1).reshape(-1, 2)
    grid = grid[np.linalg.norm(grid, axis=1) <= radius]
    nearest = np.min(np.max(np.abs(grid[:, None] - pts[None]), axis=-1), axis=1)  # per axis, as the capture
    assert nearest.max() <= pitch / 2 + 1e-9


def test_the_staggered_pass_touches_the_centres_of_the_first_grid_cells():
    pitch, radius = 0.6e-3, 2.6e-3
    first, second = peck_points(pitch, radius, 1.0), peck_points(pitch, radius, -1.0, stagger=True)
    # every staggered point is half a pitch off the first grid on both axes
    frac = np.mod(second / pitch, 1.0)
    np.testing.assert_allclose(frac, 0.5, atol=1e-9)
    # and together they leave no spot of the disc more than a quarter pitch off a touch, per
    # axis along a diagonal: the second pass fills the first one's gaps
    both = np.vstack([first, second])
    grid = np.stack(np.meshgrid(*[np.linspace(-radius, radius, 53)] * 2), -1).reshape(-1, 2)
    grid = grid[np.linalg.norm(grid, axis=1) <= radius]
    l1 = np.min(np.sum(np.abs(grid[:, None] - both[None]), axis=-1), axis=1)
    assert l1.max() <= pitch / 2 + 1e-9


def _search_at(points, index=1):
    from trantac.demonstrators.touch_search import TouchSearch

    c = InsertionDemoConfig()
    search = TouchSearch(np.zeros(2), np.eye(2), c.search_pitch, c.search_radius, 1.0, c.yaw_wiggle)
    search.points, search.index = np.asarray(points, float), index
    return search


def test_a_dip_queues_the_turned_point_then_the_half_pitch_ring_around_it():
    c = InsertionDemoConfig()
    p, h, w = c.search_pitch, c.search_pitch / 2, c.yaw_wiggle
    later = [3 * p, 0.0, 0.0]
    search = _search_at([[0.0, 0.0, 0.0], [p, 0.0, 0.0], later])  # touched the origin, now at (p, 0)
    assert search.refine_around_current() == 10
    pts = search.points
    np.testing.assert_allclose(pts[2], [p, 0.0, w])
    np.testing.assert_allclose(pts[3], [p, 0.0, -w])
    ring = pts[4:-1]
    assert len(ring) == 8  # none of the ring is near the origin, touched before
    np.testing.assert_allclose(np.max(np.abs(ring[:, :2] - [p, 0.0]), axis=1), h)
    np.testing.assert_allclose(pts[-1], later)  # the rest of the search follows


def test_a_dip_at_a_turned_point_does_not_turn_again_and_refines_are_bounded():
    from trantac.demonstrators.touch_search import MAX_REFINES

    w = InsertionDemoConfig().yaw_wiggle
    search = _search_at([[0.0, 0.0, 0.0], [0.0, 0.0, w]])
    search.refine_around_current()
    assert np.all(search.points[2:, 2] == 0.0)  # only the ring, at the carry heading
    search.refines = MAX_REFINES
    assert search.refine_around_current() == 0


def test_the_search_goes_over_the_staggered_grid_once_then_ends():
    search = _search_at([[0.0, 0.0, 0.0]], index=1)
    assert search.exhausted and search.second_pass_left
    search.queue_staggered()  # the second grid
    assert not search.exhausted and not search.second_pass_left
    search.index = len(search.points)
    assert search.exhausted
    with pytest.raises(RuntimeError):
        search.queue_staggered()


class SpikyStandInWorld(StandInWorld):
    """The F/T sensor reads one 2 N spike while the peg is still 3 mm over the board."""

    def _obs(self):
        obs = super()._obs()
        if self.attached and 2.5e-3 < self.bottom[2] < 3.5e-3 and not getattr(self, "spiked", False):
            self.spiked = True
            obs["observation.state.wrench"][2] -= 2.0
        return obs


def test_a_touch_felt_high_over_the_board_is_no_touch():
    env, agent = SpikyStandInWorld(), InsertionDemonstrator()
    out = run_with_options(env, agent, 0, None)
    names = [e["name"] for e in agent.events]
    assert env.spiked and "false_touch" in names, names
    false = next(e for e in agent.events if e["name"] == "false_touch")
    assert false["height_m"] > InsertionDemoConfig().touch_window
    assert out.success and names.index("false_touch") < names.index("touch"), names


def test_the_start_wait_holds_the_hand_still_and_open_then_the_episode_succeeds():
    actions = {}
    for wait in ((0, 0), (6, 6)):
        env, agent = StandInWorld(), InsertionDemonstrator(InsertionDemoConfig(start_wait_frames=wait))
        acts = []
        out = run_with_options(env, agent, 3, None, lambda f: acts.append(np.asarray(f.action)))
        assert out.success
        actions[wait] = np.array(acts)
    waited, plain = actions[(6, 6)], actions[(0, 0)]
    assert np.ptp(waited[:6, :3], axis=0).max() < 2e-5  # only the tremor moves the target
    assert np.all(waited[:6, 9] == plain[0, 9]) and plain[0, 9] > 0  # open
    assert np.linalg.norm(waited[6, :3] - waited[5, :3]) > 0  # then it moves


def test_a_fixed_search_side_walks_every_ring_from_that_side():
    for side in (1.0, -1.0):
        signs = set()
        for seed in range(6):
            out, names, agent = _run(InsertionDemoConfig(search_side=side), seed)
            signs.add(agent.search_sign)
            assert out.success, (agent.stage, names)
        assert signs == {side}
    drawn = {_run(InsertionDemoConfig(), s)[2].search_sign for s in range(6)}
    assert drawn == {1.0, -1.0}
    with pytest.raises(ValueError, match="search_side"):
        InsertionDemoConfig(search_side=0.5)


def test_an_off_centre_grasp_keeps_the_part_where_it_is_seen():
    """The stand-in world holds the part at the nominal grasp whatever the hand does, so
    only the belief is checked here; MuJoCo's grasp is the collection's (trantac collect
    --grasp-offset)."""
    base = InsertionDemoConfig()
    agent = _run(base, 2)[2]
    seen = agent.scene.grasp_pos + agent.scene.grasp_R @ agent.scene.object_in_grasp
    moved = agent.scene.grasped_off_centre(2.5e-3)
    np.testing.assert_allclose(moved.grasp_pos + moved.grasp_R @ moved.object_in_grasp, seen, atol=1e-12)
    np.testing.assert_allclose(moved.grasp_pos - agent.scene.grasp_pos, 2.5e-3 * agent.scene.grasp_R[:, 0])
    assert abs(agent.scene.grasp_R[2, 0]) < 1e-9  # along the pads' face, horizontal
    _, _, off = _run(InsertionDemoConfig(grasp_offset=(2e-3, 2.5e-3), max_time=2.0), 2)
    shift = off.scene.grasp_pos - agent.scene.grasp_pos
    assert 2e-3 - 1e-9 <= np.linalg.norm(shift) <= 2.5e-3 + 1e-9
    assert off.search_sign == agent.search_sign and off.press == agent.press  # the other draws stay


def test_a_random_search_draws_its_points_afresh_over_the_disc_and_still_finds_the_opening():
    from trantac.demonstrators.scene import rot_z
    from trantac.demonstrators.touch_search import RANDOM_POINTS, TouchSearch

    c = InsertionDemoConfig()
    origin, axes = np.array([0.1, -0.2]), rot_z(0.3)[:2, :2]
    a = TouchSearch.random(origin, axes, c.search_pitch, c.search_radius, c.yaw_wiggle, np.random.default_rng(4))
    b = TouchSearch.random(origin, axes, c.search_pitch, c.search_radius, c.yaw_wiggle, np.random.default_rng(4))
    np.testing.assert_array_equal(a.points, b.points)  # the same stream, the same search
    off = np.linalg.norm(a.points[:, :2] - origin, axis=1)
    assert len(a.points) == RANDOM_POINTS and off.max() <= c.search_radius + 1e-12
    # uniform over the area: half the points within radius / sqrt(2), none favoured by side
    assert abs(np.mean(off < c.search_radius / np.sqrt(2)) - 0.5) < 0.08
    assert np.all(np.abs(np.mean(a.points[:, :2] - origin, axis=0)) < 0.2e-3)
    a.index = len(a.points)
    assert a.exhausted and not a.second_pass_left  # no second pass to queue
    with pytest.raises(RuntimeError):
        a.queue_staggered()
    for seed in range(4):
        out, names, agent = _run(InsertionDemoConfig(search_pattern="random"), seed)
        assert out.success, (agent.stage, names)
    # the episode's other draws are the grid demonstrator's
    grid, rand = _run(InsertionDemoConfig(), 1)[2], _run(InsertionDemoConfig(search_pattern="random"), 1)[2]
    assert grid.v == rand.v and grid.press == rand.press and grid.pauses == rand.pauses
    with pytest.raises(ValueError, match="search_pattern"):
        InsertionDemoConfig(search_pattern="spiral")
