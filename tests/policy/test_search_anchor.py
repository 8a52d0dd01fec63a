"""The search anchor (PolicyConfig.search_anchor): where the hand first came down over the
fixture, and its offset from there, the same in the training samples and at run time."""

import numpy as np
import pytest
import torch

from _policy_helpers import tiny_config
from trantac.data.synthetic_episodes import SynthConfig, write_synthetic
from trantac.data.windows import WindowDataset
from trantac.data.writer import EpisodeStore
from trantac.policy import DiffusionPolicy, PolicyConfig, PolicyRunner
from trantac.policy.config import ANCHOR_KEY
from trantac.sensing.anchor import AnchorTracker, anchor_features
from trantac.sim.insertion.parts import get_task
from trantac.sim.insertion.tasks import search_anchor

POSE = "observation.state.ee_pose"
SPEC = (0.0, 0.0, 0.03, 0.015)


def _path():
    """A grasp 55 mm off the port (low, outside the gate), a carry, a descent onto the
    board at (1, -2) mm, then a search hop of 0.6 mm."""
    grasp = [(0.0, -0.055, z) for z in np.linspace(0.04, 0.004, 6)]
    carry = [(0.001 * s, -0.055 + 0.053 * s, 0.04) for s in np.linspace(0, 1, 6)]
    descend = [(0.001, -0.002, z) for z in np.linspace(0.034, 0.0285, 6)]
    hop = [(0.0016, -0.002, 0.029)]
    return np.array(grasp + carry + descend + hop)


def test_the_anchor_is_set_at_the_first_frame_over_the_fixture_only():
    pos = _path()
    f = anchor_features(pos, SPEC)
    first = int(np.flatnonzero(pos[:, 2] < 0.03)[0])  # the grasp, outside the gate
    assert first < 6 and not f[: 6 + 6].any()
    k = int(np.flatnonzero(f[:, 2])[0])
    assert 12 <= k < 18 and pos[k, 2] < 0.03 and pos[k - 1, 2] >= 0.03
    np.testing.assert_allclose(f[k:, :2], (pos[k:, :2] - pos[k, :2]) * 1e3, atol=1e-5)
    np.testing.assert_allclose(f[-1], [0.6, 0.0, 1.0], atol=1e-4)
    tracker = AnchorTracker(SPEC)
    np.testing.assert_array_equal(np.stack([tracker.update(p) for p in pos]), f)
    tracker.reset()
    assert not tracker.update(pos[0]).any()


def test_bad_specs_are_refused():
    with pytest.raises(ValueError, match="radius"):
        PolicyConfig(variant="vision", ee_frame=False, search_anchor=(0.0, 0.0, 0.03, 0.0))
    with pytest.raises(ValueError, match="x, y, z, radius"):
        PolicyConfig(variant="vision", ee_frame=False, search_anchor=(0.0, 0.0, 0.03))
    with pytest.raises(ValueError, match="radius"):
        search_anchor(get_task("usb"), radius=0.06)  # would reach the grasp
    usb = search_anchor(get_task("usb"))
    assert usb[2] == pytest.approx(get_task("usb").grip_height + 1.5e-3)


def test_training_samples_and_the_runner_agree_and_the_network_reads_it(tmp_path):
    path = tmp_path / "s.zarr"
    with EpisodeStore(path, fsync=False) as st:
        write_synthetic(st, 0, SynthConfig(duration_s=1.0, image_hw=None))
    plain = WindowDataset(path, obs_horizon=2, action_horizon=4, images=False)
    z = plain.episodes[0].pose[:, 2]  # the synthetic hand wanders by tenths of a mm
    prior_min = np.minimum.accumulate(z)
    k0 = next(k for k in range(len(z) // 4, len(z)) if z[k] < prior_min[k - 1])  # a new low, not at the start
    below = float(0.5 * (z[k0] + prior_min[k0 - 1]))  # first crossed at k0
    spec = (float(plain.episodes[0].pose[0, 0]), float(plain.episodes[0].pose[0, 1]), below, 0.05)
    cfg = tiny_config("proprio", ee_frame=False, search_anchor=spec)
    ds = WindowDataset.for_policy(path, cfg, images=False)
    ep = ds.episodes[0]
    assert 0 < int(np.flatnonzero(ep.anchor[:, 2])[0]) < len(ep.frame_t) - 1
    pol = DiffusionPolicy(cfg)
    pol.normalizer.fit(ds.stats())
    runner = PolicyRunner(pol, num_inference_steps=2, fast=False)
    runner.reset()
    for k in range(len(ep.frame_t)):
        runner.observe({POSE: plain[k][POSE][-1]})
        # float32 poses half a metre out: 0.1 um resolution
        np.testing.assert_allclose(runner.batch()[ANCHOR_KEY][0].numpy(), ds[k][ANCHOR_KEY], atol=2e-4)
    batch = {k: torch.as_tensor(v)[None] for k, v in ds[len(ds) - 1].items() if k.startswith("observation")}
    with torch.no_grad():
        cond = pol.encode_obs(batch)
        moved = pol.encode_obs({**batch, ANCHOR_KEY: batch[ANCHOR_KEY] + 1.0})
        assert cond.shape[1] == pol.global_cond_dim and not torch.allclose(cond, moved)
        with pytest.raises(KeyError, match="search anchor"):
            pol.encode_obs({k: v for k, v in batch.items() if k != ANCHOR_KEY})
    fast = PolicyRunner(pol, num_inference_steps=2, fast=True)
    fast.reset()
    for k in range(len(ep.frame_t)):
        fast.observe({POSE: plain[k][POSE][-1]})
    assert fast.predict_chunk().shape == (cfg.action_horizon, cfg.action_dim)


def test_the_train_cli_fills_a_tasks_spec():
    from trantac.cli.train import _task_anchor

    assert _task_anchor("key") == search_anchor(get_task("key"))
    with pytest.raises(ValueError, match="Experiment 1 task"):
        _task_anchor("prism40")


def test_the_tips_read_nothing_before_the_anchor_in_training_and_at_run_time(tmp_path):
    path = tmp_path / "s.zarr"
    with EpisodeStore(path, fsync=False) as st:
        write_synthetic(st, 0, SynthConfig(duration_s=1.0, image_hw=None))
    raw = WindowDataset(path, obs_horizon=1, action_horizon=4, imu_window=146, imu_tare=40, images=False)
    pose = raw.episodes[0].pose
    prior_min = np.minimum.accumulate(pose[:, 2])
    k0 = next(k for k in range(len(pose) // 4, len(pose)) if pose[k, 2] < prior_min[k - 1])
    spec = (float(pose[0, 0]), float(pose[0, 1]), float(0.5 * (pose[k0, 2] + prior_min[k0 - 1])), 0.05)
    cfg = tiny_config("tactile", ee_frame=False, imu_window=146, imu_tare=40, search_anchor=spec,
                      imu_from_anchor=True)
    ds = WindowDataset.for_policy(path, cfg, images=False)
    L, R = "observation.imu.left", "observation.imu.right"
    assert not ds[k0 - 1][L].any() and ds[k0 - 1][R].shape == (2, 146, 6)
    assert not ds[k0][L][0].any() and ds[k0][L][1].any()  # the older frame before, the newer after
    pol = DiffusionPolicy(cfg)
    pol.normalizer.fit(ds.stats())
    runner = PolicyRunner(pol, num_inference_steps=2, fast=False)
    runner.reset()
    for k in range(len(pose)):
        r = raw[k]
        runner.observe({L: r[L][0], R: r[R][0], POSE: r[POSE][0]})
        for key in (L, R):
            np.testing.assert_allclose(runner.batch()[key][0].numpy(), ds[k][key], atol=2e-5)
    with pytest.raises(ValueError, match="imu_from_anchor"):
        tiny_config("vision", ee_frame=False, search_anchor=spec, imu_from_anchor=True)


def test_the_experiment_1_demo_gives_each_task_its_anchor():
    import dataclasses

    from trantac.evaluation.pipeline_exp1 import Exp1DemoConfig, policy_config

    plain = Exp1DemoConfig()
    assert policy_config("vision", plain, "usb").search_anchor is None
    anchored = dataclasses.replace(plain, search_anchor=True)
    assert policy_config("trantac", anchored, "key").search_anchor == search_anchor(get_task("key"))
    with pytest.raises(ValueError, match="task"):
        policy_config("vision", anchored)


def test_the_trainer_refuses_samples_built_without_the_anchor(tmp_path):
    from trantac.training import TrainConfig, Trainer

    path = tmp_path / "s.zarr"
    with EpisodeStore(path, fsync=False) as st:
        write_synthetic(st, 0, SynthConfig(duration_s=0.5, image_hw=None))
    cfg = tiny_config("proprio", ee_frame=False, search_anchor=SPEC)
    plain = WindowDataset(path, obs_horizon=cfg.obs_horizon, action_horizon=cfg.action_horizon, images=False)
    with pytest.raises(ValueError, match="search_anchor"):
        Trainer(cfg, TrainConfig(steps=1, progress=False, symmetry="off"), plain, tmp_path / "out")
    with pytest.raises(ValueError, match="search anchor"):  # a world-frame offset is not mirrored
        Trainer(cfg, TrainConfig(steps=1, progress=False, symmetry="all"),
                WindowDataset.for_policy(path, cfg, images=False), tmp_path / "out2")
