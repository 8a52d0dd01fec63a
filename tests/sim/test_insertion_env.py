"""Contract tests of Experiment 1's envs: registration, spaces, seeded determinism, the
start distribution, the wrist camera's view, and a scripted episode of every task."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import trantac.sim  # noqa: F401  (registers the envs)
from trantac.sim import INSERTION_ENV_IDS
from trantac.sim.insertion.config import InsertionWorldConfig
from trantac.sim.insertion.scripted import PrivilegedInserter
from trantac.sim.insertion.world import InsertionWorld

TASKS = tuple(INSERTION_ENV_IDS)


def _segmentation(w: InsertionWorld) -> np.ndarray:
    """(96, 96) geom id seen at each pixel of the wrist camera."""
    import mujoco  # after trantac.sim, which picks the headless GL backend

    r = mujoco.Renderer(w.model, 96, 96)
    r.enable_segmentation_rendering()
    r.update_scene(w.data, camera="wrist")
    seg = r.render()[:, :, 0]
    r.close()
    return seg


KEYS = ("observation.imu.left", "observation.imu.right", "observation.state.ee_pose", "observation.state.wrench")


def test_check_env_and_observation_contract():
    env = gym.make("trantac/Insertion-v0", task="usb")
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=0)
    assert obs["observation.imu.left"].shape == (146, 6)
    assert obs["observation.image.wrist"].shape == (3, 96, 96)
    assert obs["observation.state.ee_pose"].shape == (9,) and obs["observation.state.wrench"].shape == (6,)
    assert all(v.dtype == np.float32 for v in obs.values()) and env.observation_space.contains(obs)
    p = info["privileged"]
    assert p["task"] == "usb" and p["stage"] == "on_table" and not p["success"]
    env.close()


def test_same_seed_same_episode_and_seeds_differ():
    runs = []
    for seed in (3, 3, 4):
        env = gym.make(INSERTION_ENV_IDS["key"], render=False)
        obs, info = env.reset(seed=seed)
        a = np.concatenate([env.unwrapped.world.ee_target()[0] - [0, 0, 0.002], obs["observation.state.ee_pose"][3:],
                            [0.02]]).astype(np.float32)
        traj = [obs] + [env.step(a)[0] for _ in range(3)]
        runs.append((traj, info["privileged"]))
        env.close()
    (ta, pa), (tb, pb), (_, pc) = runs
    np.testing.assert_array_equal(pa["hole_pos"], pb["hole_pos"])
    for oa, ob in zip(ta, tb):
        for k in KEYS:
            np.testing.assert_array_equal(oa[k], ob[k])
    assert not np.allclose(pa["hole_pos"], pc["hole_pos"]) and not np.allclose(pa["object_pos"], pc["object_pos"])


def test_start_distribution_is_the_configured_one():
    cfg = InsertionWorldConfig(task="fmb_rect", render=False, settle_time=0.0)
    w = InsertionWorld(cfg)
    offs, yaws, rel = [], [], []
    for seed in range(40):
        p = w.reset(seed)
        ee, q = w.ee_pose()
        offs.append(ee - p["grasp_tcp_pos"])
        yaws.append(math.atan2(*(w.data.xmat[w._b_wrist].reshape(3, 3)[[1, 0], 0])) -
                    math.atan2(*(w.data.xmat[w._b_obj].reshape(3, 3)[[1, 0], 0])))
        rel.append(p["object_pos"][:2] - p["hole_pos"][:2])
    offs, yaws, rel = np.array(offs), np.array(yaws), np.array(rel)
    assert np.all(np.abs(offs[:, :2]) <= cfg.start_xy_range + 1e-6) and offs[:, :2].std() > 0.4 * cfg.start_xy_range
    assert np.all((offs[:, 2] >= 0.02 - 1e-6) & (offs[:, 2] <= 0.04 + 1e-6))
    assert np.all(np.abs(yaws) <= cfg.start_yaw_range + 1e-6) and yaws.std() > 0.03
    # the object-to-hole placement is fixed up to the jitter
    np.testing.assert_allclose(rel.mean(0), w.task.object_offset, atol=1e-3)
    assert np.all(np.abs(rel - w.task.object_offset) <= cfg.object_xy_jitter + 1e-6)


def _project(world: InsertionWorld, point: np.ndarray) -> tuple[float, float]:
    """Pixel (column, row) of a world point in the wrist camera, from its sensor-size
    intrinsics (the same pinhole model MuJoCo renders with)."""
    m, d = world.model, world.data
    cid = m.camera("wrist").id
    pc = d.cam_xmat[cid].reshape(3, 3).T @ (point - d.cam_xpos[cid])
    fx, fy = (m.cam_intrinsic[cid][:2] / m.cam_sensorsize[cid])  # focal over sensor size
    w, h = world.cfg.image_width, world.cfg.image_height
    return w / 2 + fx * w * pc[0] / -pc[2], h / 2 - fy * h * pc[1] / -pc[2]


def test_camera_has_the_d435i_field_of_view():
    w = InsertionWorld(InsertionWorldConfig(render=False))
    cid = w.model.camera("wrist").id
    half = np.degrees(2 * np.arctan(w.model.cam_sensorsize[cid] / 2 / w.model.cam_intrinsic[cid][:2]))
    np.testing.assert_allclose(half, (69.0, 42.0), atol=0.05)


@pytest.mark.parametrize("task", TASKS)
def test_every_hole_is_in_view_at_the_start(task):
    w = InsertionWorld(InsertionWorldConfig(task=task, render=False, settle_time=0.0))
    margin = 4  # pixels of the 96 x 96 image
    for seed in range(12):
        p = w.reset(seed)
        for hole in p["holes"]:
            u, v = _project(w, hole["pos"])
            assert margin < u < 96 - margin and margin < v < 96 - margin, (task, seed, hole["name"], u, v)


def test_rendered_marker_lands_where_projected():
    """The projection the in-view test uses agrees with MuJoCo's renderer: the object's
    pixels in a segmentation render surround its projected bottom centre."""
    w = InsertionWorld(InsertionWorldConfig(task="fmb_rect"))
    p = w.reset(0)
    seg = _segmentation(w)
    ys, xs = np.nonzero(np.isin(seg, w.appearance.g_object))
    top = p["object_pos"] + [0, 0, w.task.height]
    u, v = _project(w, top)
    assert xs.min() - 2 <= u <= xs.max() + 2 and ys.min() - 2 <= v <= ys.max() + 2


def test_circle_square_peg_hides_the_square_hole_near_the_entrance():
    """The paper's occlusion: held just above its holes, the peg covers the square hole's
    centre in the wrist camera's view, not the round one's surroundings entirely."""
    w = InsertionWorld(InsertionWorldConfig(task="fmb_circle_square"))
    p = w.reset(0, start="held", held_offset=(0.0, 0.0, 0.004))
    seg = _segmentation(w)
    square = next(h for h in p["holes"] if h["name"] == "square")
    u, v = _project(w, square["pos"])
    assert seg[int(round(v)), int(round(u))] in set(w.appearance.g_object)


@pytest.mark.parametrize("task", TASKS)
def test_scripted_episode_grasps_lifts_and_inserts(task):
    env = gym.make(INSERTION_ENV_IDS[task], render=False)
    obs, info = env.reset(seed=1)
    drv = PrivilegedInserter()
    drv.reset(info, *env.unwrapped.world.ee_target())
    stages = []
    for _ in range(env.unwrapped.config.max_steps):
        obs, reward, term, trunc, info = env.step(drv.act(info))
        stages.append(info["privileged"]["stage"])
        if term or trunc:
            break
    assert term and info["is_success"] and reward == 1.0
    order = [s for i, s in enumerate(stages) if i == 0 or stages[i - 1] != s]
    for a, b in (("grasped", "lifted"), ("lifted", "inserting"), ("inserting", "success")):
        assert order.index(a) < order.index(b), order
    assert "dropped" not in order
    env.close()


def test_episode_imu_shows_the_grasp_events(tmp_path):
    """The tips' IMU marks closing, lift-off and the touch at the hole (the paper's Fig. 3
    top panel): each event's transient stands well above the sensor noise."""
    from trantac.sensing.imu_model import IMUSpec
    from trantac.sim.insertion.episode_figure import EVENTS, event_transients, plot, record_episode

    rec = record_episode("usb", seed=2)
    assert rec["success"] and set(rec["events"]) == set(EVENTS)
    ev = rec["events"]
    assert ev["closing"] < ev["lift-off"] < ev["touch"] < ev["success"]
    spec = IMUSpec()
    for name, e in event_transients(rec).items():
        assert e["peak_acc_m_s2"] > 10 * spec.accel_noise_rms or e["peak_gyro_rad_s"] > 10 * spec.gyro_noise_rms, name
    plot(rec, tmp_path / "episode.png")
    assert (tmp_path / "episode.png").stat().st_size > 10_000


def test_appearance_is_seeded_and_varies():
    w = InsertionWorld(InsertionWorldConfig(task="fmb_rect"))
    images = []
    for seed in (5, 5, 6):
        w.reset(seed)
        images.append(w.render().astype(float))
    assert np.array_equal(images[0], images[1])
    assert np.abs(images[0] - images[2]).mean() > 5.0  # colours and light differ: pixels change
    w.close()


@pytest.mark.parametrize("task", ["fmb_rect", "key"])
def test_half_millimetre_per_side_clearance_works(task):
    env = gym.make(INSERTION_ENV_IDS[task], render=False, clearance=0.5e-3)
    _, info = env.reset(seed=3)
    assert info["privileged"]["clearance"] == 0.5e-3
    np.testing.assert_allclose(info["privileged"]["holes"][0]["opening"],
                               np.array(env.unwrapped.world.task.prongs[0].size) + 1e-3)
    drv = PrivilegedInserter()
    drv.reset(info, *env.unwrapped.world.ee_target())
    for _ in range(env.unwrapped.config.max_steps):
        _, _, term, trunc, info = env.step(drv.act(info))
        if term or trunc:
            break
    assert info["is_success"]
    env.close()


def test_named_ft_sensor_plugs_into_the_wrench():
    pytest.importorskip("trantac.sim.ft_sensor")
    env = gym.make(INSERTION_ENV_IDS["usb"], render=False, ft_sensor="robotiq_ft300s")
    obs, _ = env.reset(seed=0)
    w = env.unwrapped.world
    assert w.ft_model is not None
    readings = np.array([w.wrench() for _ in range(200)])
    assert readings[:, :3].std(0).min() > 0.02  # the named sensor's noise, not zero
    assert np.all(np.isfinite(obs["observation.state.wrench"]))
    with pytest.raises(ValueError):
        InsertionWorld(InsertionWorldConfig(render=False, ft_sensor="no_such_sensor"))
    env.close()
