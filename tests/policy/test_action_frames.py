"""The modelled action frames (relative, end-effector frame, incremental) are exact
inverses of each other, and the end-effector frame makes a correction yaw-invariant."""

import numpy as np
import pytest
import torch

from trantac import geometry as geo
from trantac.policy.config import ACTION_KEY, POSE_KEY, make_config
from trantac.policy.model import DiffusionPolicy


def _pose(yaw: float, pos=(0.1, -0.2, 0.05)) -> torch.Tensor:
    down = geo.axis_angle_to_quat((1, 0, 0), np.pi)  # gripper +z along world -z
    q = geo.quat_mul(geo.axis_angle_to_quat((0, 0, 1), yaw), down)
    row = np.concatenate([pos, geo.quat_to_rot6d(q)])
    return torch.tensor(row, dtype=torch.float64).repeat(1, 2, 1)  # (B=1, To=2, 9)


def _fit_normaliser(model: DiffusionPolicy, actions: torch.Tensor, poses: torch.Tensor) -> None:
    """Fit the action and pose statistics as the trainer does (its other keys unused here)."""
    model.normalizer.fit({ACTION_KEY: model.action_stats(actions, poses), POSE_KEY: model.pose_stats(poses)})


@pytest.mark.parametrize("ee_frame", [False, True])
@pytest.mark.parametrize("incremental", [False, True])
def test_model_action_frames_round_trip(ee_frame, incremental):
    torch.manual_seed(0)
    # random rows are not rotations: this test is about the position frames only
    cfg = make_config("proprio", "cpu", ee_frame=ee_frame, incremental_position=incremental, relative_rotation=False)
    model = DiffusionPolicy(cfg)
    pose = _pose(0.4)
    action = torch.randn(1, 16, 10, dtype=torch.float64)
    back = model.from_model_actions(model.to_model_actions(action, pose), pose)
    torch.testing.assert_close(back, action, rtol=0, atol=1e-12)


def test_ee_frame_makes_the_correction_independent_of_yaw():
    cfg = make_config("proprio", "cpu", ee_frame=True, incremental_position=True)
    model = DiffusionPolicy(cfg)
    step_gripper = np.array([1e-3, 0.0, 0.0])  # 1 mm along gripper +x
    seen = []
    for yaw in (-0.6, 0.0, 0.6):
        pose = _pose(yaw)
        r = geo.rot6d_to_mat(pose[0, -1, 3:9].numpy())
        target = pose[0, -1, :3].numpy() + r @ step_gripper  # the same correction, world frame
        action = torch.zeros(1, 16, 10, dtype=torch.float64)
        action[0, :, :3] = torch.tensor(target)
        seen.append(model.to_model_actions(action, pose)[0, 0, :3].numpy())
    for s in seen:
        np.testing.assert_allclose(s, step_gripper, atol=1e-12)
    # and the rows after the first are zero steps: the target does not move along the chunk
    action = torch.zeros(1, 16, 10, dtype=torch.float64)
    action[0, :, :3] = torch.tensor(target)
    np.testing.assert_allclose(model.to_model_actions(action, _pose(0.6))[0, 1:, :3].numpy(), 0, atol=1e-12)


def _valid_actions(rng, n=16) -> torch.Tensor:
    rows = []
    for _ in range(n):
        q = rng.normal(size=4)
        rows.append(np.concatenate([rng.normal(size=3), geo.quat_to_rot6d(q / np.linalg.norm(q)), [0.02]]))
    return torch.tensor(np.array(rows), dtype=torch.float64)[None]


@pytest.mark.parametrize("ee_frame", [False, True])
def test_relative_rotation_round_trips_and_holding_is_the_identity(ee_frame):
    cfg = make_config("proprio", "cpu", ee_frame=ee_frame, incremental_position=ee_frame, relative_rotation=True)
    model = DiffusionPolicy(cfg)
    pose = _pose(0.5)
    action = _valid_actions(np.random.default_rng(1))
    back = model.from_model_actions(model.to_model_actions(action, pose), pose)
    torch.testing.assert_close(back, action, rtol=0, atol=1e-12)
    # the demonstrations' "keep the hand's rotation": whatever the yaw, the model sees identity
    for yaw in (-0.6, 0.0, 0.6):
        p = _pose(yaw)
        hold = action.clone()
        hold[..., 3:9] = p[:, -1:, 3:9]
        rel = model.to_model_actions(hold, p)[0, :, 3:9].numpy()
        np.testing.assert_allclose(rel, np.tile([1, 0, 0, 0, 1, 0], (16, 1)), atol=1e-12)


def test_lateral_history_false_hides_only_the_sideways_motion():
    pose = _pose(0.3).clone()
    pose[0, 0, :3] += torch.tensor([1e-3, -2e-3, 0.5e-3], dtype=torch.float64)  # the older step
    shown = DiffusionPolicy(make_config("proprio", "cpu", ee_frame=True, lateral_history=True)).to_model_pose(pose)
    hidden = DiffusionPolicy(make_config("proprio", "cpu", ee_frame=True, lateral_history=False)).to_model_pose(pose)
    assert shown[0, 0, :2].abs().max() > 5e-4  # the motion is visible by default
    np.testing.assert_allclose(hidden[0, :, :2].numpy(), 0.0)
    torch.testing.assert_close(hidden[..., 2:], shown[..., 2:])  # approach axis and rotation kept


def test_height_history_false_shows_the_latest_height_only():
    """World frame (the grasping tasks' conditioning): the absolute height stays, the
    descent between the observation steps goes; the rotation is untouched."""
    pose = _pose(0.3).clone()
    pose[0, 0, 2] += 2e-3  # the older step was 2 mm higher: descending
    kw = dict(ee_frame=False, lateral_history=False)
    shown = DiffusionPolicy(make_config("proprio", "cpu", **kw)).to_model_pose(pose)
    hidden = DiffusionPolicy(make_config("proprio", "cpu", height_history=False, **kw)).to_model_pose(pose)
    assert float(shown[0, 0, 2] - shown[0, 1, 2]) == pytest.approx(2e-3)
    np.testing.assert_allclose(hidden[0, :, 2].numpy(), float(pose[0, 1, 2]))  # both at the latest height
    torch.testing.assert_close(hidden[..., 3:], shown[..., 3:])


def test_absolute_xy_keeps_the_latest_world_xy_only():
    """A board in a fixed place: the latest step's world x, y is conditioned on, the older
    steps' lateral motion stays hidden, and the actions are unchanged."""
    pose = _pose(0.3).clone()
    pose[0, 1, :2] = torch.tensor([0.031, -0.012], dtype=torch.float64)
    pose[0, 0, :2] = pose[0, 1, :2] + torch.tensor([1e-3, 2e-3], dtype=torch.float64)
    kw = dict(ee_frame=False, lateral_history=False)
    plain = DiffusionPolicy(make_config("proprio", "cpu", **kw))
    placed = DiffusionPolicy(make_config("proprio", "cpu", absolute_xy=True, **kw))
    np.testing.assert_allclose(placed.to_model_pose(pose)[0, 1, :2].numpy(), [0.031, -0.012])
    np.testing.assert_allclose(placed.to_model_pose(pose)[0, 0, :2].numpy(), 0.0)
    np.testing.assert_allclose(plain.to_model_pose(pose)[0, :, :2].numpy(), 0.0)
    torch.testing.assert_close(placed.to_model_pose(pose)[..., 2:], plain.to_model_pose(pose)[..., 2:])
    chunk = pose[:, -1:, :].repeat(1, 16, 1)
    chunk = torch.cat([chunk, torch.zeros_like(chunk[..., :1])], dim=-1)
    torch.testing.assert_close(placed.to_model_actions(chunk, pose), plain.to_model_actions(chunk, pose))
    with pytest.raises(ValueError, match="absolute_xy"):
        make_config("proprio", "cpu", ee_frame=True, absolute_xy=True)


@pytest.mark.parametrize("incremental", [False, True])
def test_absolute_height_models_world_z_and_round_trips(incremental):
    """The height is modelled as the absolute target, the lateral position as before."""
    torch.manual_seed(1)
    kw = dict(ee_frame=False, incremental_position=incremental, relative_rotation=False)
    plain = DiffusionPolicy(make_config("proprio", "cpu", **kw))
    model = DiffusionPolicy(make_config("proprio", "cpu", absolute_height=True, **kw))
    pose = _pose(0.2)
    action = torch.randn(1, 16, 10, dtype=torch.float64)
    modelled = model.to_model_actions(action, pose)
    torch.testing.assert_close(modelled[..., 2], action[..., 2], rtol=0, atol=0)
    torch.testing.assert_close(modelled[..., [0, 1, *range(3, 10)]],
                               plain.to_model_actions(action, pose)[..., [0, 1, *range(3, 10)]])
    back = model.from_model_actions(modelled, pose)
    torch.testing.assert_close(back, action, rtol=0, atol=1e-12)


def test_absolute_height_bounds_the_target_by_the_demonstrated_heights():
    """Fitted on actions that never go below 3.5 mm, the most extreme sample the clipped
    sampler can draw ([-1, 1] after normalisation) targets no lower than that, whatever
    the observed height; a relative step has no such floor."""
    cfg = make_config("proprio", "cpu", ee_frame=False, absolute_height=True)
    model = DiffusionPolicy(cfg)
    poses = _pose(0.0).repeat(64, 1, 1)
    poses[:, :, 2] = torch.linspace(0.0035, 0.045, 64, dtype=torch.float64)[:, None]
    actions = torch.cat([poses[:, -1:, :9].repeat(1, 16, 1), torch.zeros(64, 16, 1, dtype=torch.float64)], -1)
    actions[..., 2] -= torch.linspace(0, 2e-3, 16, dtype=torch.float64)  # descending, but
    actions[..., 2] = actions[..., 2].clamp(min=0.0035)  # never below the grasp height
    _fit_normaliser(model, actions, poses)
    lowest = -torch.ones(1, 16, 10)
    low_pose = _pose(0.0, pos=(0.1, -0.2, -0.02)).float()  # the hand 23.5 mm below the grasp
    targets = model.from_model_actions(model.normalizer.unnormalize(ACTION_KEY, lowest), low_pose)
    assert float(targets[..., 2].min()) >= 0.0035 - 1e-6


def test_absolute_height_needs_world_frame_relative_positions():
    with pytest.raises(ValueError, match="absolute_height"):
        make_config("proprio", "cpu", ee_frame=True, absolute_height=True)
    with pytest.raises(ValueError, match="absolute_height"):
        make_config("proprio", "cpu", ee_frame=False, relative_position=False, absolute_height=True)


def test_height_floor_clamps_targets_to_the_lowest_demonstrated_height(tmp_path):
    """Relative steps that would carry the hand 5 mm below every demonstrated height stop
    at the lowest one; higher targets and the lateral position are untouched; the floor
    lives in the checkpoint."""
    from trantac.policy.policy_dir import load_pretrained, save_pretrained

    kw = dict(ee_frame=False, relative_rotation=False)
    plain = DiffusionPolicy(make_config("proprio", "cpu", **kw))
    model = DiffusionPolicy(make_config("proprio", "cpu", height_floor=True, **kw))
    demos = torch.zeros(8, 16, 10, dtype=torch.float64)
    demos[..., 2] = torch.linspace(0.0035, 0.05, 8, dtype=torch.float64)[:, None]
    model.fit_height_floor(demos)
    pose = _pose(0.0, pos=(0.1, -0.2, 0.006))  # 2.5 mm above the floor
    steps = torch.zeros(1, 16, 10, dtype=torch.float64)
    steps[..., 0] = 1e-4
    steps[..., 2] = -0.5e-3  # 0.5 mm down per row: 8 mm over the chunk
    free, floored = plain.from_model_actions(steps, pose), model.from_model_actions(steps, pose)
    assert float(free[..., 2].min()) == pytest.approx(0.006 - 8e-3)
    np.testing.assert_allclose(floored[..., 2].numpy(), np.maximum(free[..., 2].numpy(), 0.0035))
    torch.testing.assert_close(floored[..., [0, 1]], free[..., [0, 1]])
    poses = demos[:, :2, :9].clone()
    _fit_normaliser(model, demos, poses)
    save_pretrained(model, tmp_path / "p")
    loaded = load_pretrained(tmp_path / "p")
    assert float(loaded.height_floor) == pytest.approx(0.0035)
    with pytest.raises(ValueError, match="height floor"):
        plain.fit_height_floor(demos)


def test_height_ceiling_clamps_targets_to_the_highest_demonstrated_height(tmp_path):
    from trantac.policy.policy_dir import load_pretrained, save_pretrained

    kw = dict(ee_frame=False, relative_rotation=False)
    plain = DiffusionPolicy(make_config("proprio", "cpu", **kw))
    model = DiffusionPolicy(make_config("proprio", "cpu", height_floor=True, height_ceiling=True, **kw))
    demos = torch.zeros(8, 16, 10, dtype=torch.float64)
    demos[..., 2] = torch.linspace(0.0035, 0.0405, 8, dtype=torch.float64)[:, None]
    model.fit_height_floor(demos)
    pose = _pose(0.0, pos=(0.1, -0.2, 0.038))  # 2.5 mm under the ceiling
    steps = torch.zeros(1, 16, 10, dtype=torch.float64)
    steps[..., 2] = 0.5e-3  # 0.5 mm up per row
    free, capped = plain.from_model_actions(steps, pose), model.from_model_actions(steps, pose)
    assert float(free[..., 2].max()) == pytest.approx(0.038 + 8e-3)
    np.testing.assert_allclose(capped[..., 2].numpy(), np.minimum(free[..., 2].numpy(), 0.0405))
    _fit_normaliser(model, demos, demos[:, :2, :9].clone())
    save_pretrained(model, tmp_path / "p")
    loaded = load_pretrained(tmp_path / "p")
    assert float(loaded.height_ceiling) == pytest.approx(0.0405) and float(loaded.height_floor) == pytest.approx(0.0035)
