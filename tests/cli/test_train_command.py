"""`trantac train` on a real (synthetic-content) zarr store through trantac.data."""

import json

import pytest

from trantac.cli.main import main
from trantac.data import EpisodeStore
from trantac.data.synthetic_episodes import SynthConfig, write_synthetic
from trantac.policy import PolicyRunner


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("data") / "demos.zarr"
    with EpisodeStore(path, fsync=False) as st:
        for seed in range(2):
            write_synthetic(st, seed, SynthConfig(duration_s=1.5, image_hw=(32, 32)))
    return path


def _train(store, out, *extra):
    return main(["train", "--dataset", str(store), "--out", str(out), "--steps", "3", "--batch-size", "8",
                 "--threads", "1", "--no-progress", "--checkpoint-every", "2", *extra])


def test_train_tactile_writes_a_loadable_policy(store, tmp_path, capsys):
    out = tmp_path / "run"
    assert _train(store, out, "--policy", "tactile") == 0
    for name in ("config.json", "model.safetensors", "loss.png", "train_log.json"):
        assert (out / name).is_file(), name
    runner = PolicyRunner.from_pretrained(out)
    assert runner.config.variant == "tactile" and runner.config.preset == "cpu"
    log = json.loads((out / "train_log.json").read_text())  # what produced it, for a later reader
    assert log["packages"]["torch"] and log["machine"]["cpu_count"] and log["date_utc"]
    # the same command again resumes (nothing left to do) instead of starting over
    assert _train(store, out, "--policy", "tactile") == 0
    assert "resuming from" in capsys.readouterr().out
    assert _train(store, out, "--policy", "tactile", "--no-resume") == 2


def test_vision_variant_takes_the_image_shape_from_the_data(store, tmp_path):
    out = tmp_path / "vis"
    assert _train(store, out, "--policy", "vision_force") == 0
    config = PolicyRunner.from_pretrained(out).config
    assert config.image_shape == (3, 32, 32)
    assert not config.gripper_state and config.ee_frame  # auto: these demonstrations never move the gripper
    assert _train(store, tmp_path / "grip", "--policy", "vision", "--grasping", "on") == 0
    config = PolicyRunner.from_pretrained(tmp_path / "grip").config
    assert config.gripper_state and not config.ee_frame


def test_bad_input_gives_an_error_not_a_traceback(tmp_path, capsys):
    assert _train(tmp_path / "missing.zarr", tmp_path / "x", "--policy", "tactile") == 2
    assert "error:" in capsys.readouterr().err


def test_dropout_and_tilt_mix_options(store, tmp_path, capsys):
    out = tmp_path / "mix"
    assert _train(store, out, "--policy", "tactile", "--dropout", "0.1", "--imu-tilt-mix", "0.4") == 0
    assert PolicyRunner.from_pretrained(out).config.dropout == 0.1
    assert _train(store, tmp_path / "bad", "--policy", "tactile", "--imu-tilt-mix", "1.5") == 2
    assert "imu_tilt_mix" in capsys.readouterr().err


def test_set_overrides_any_config_field_and_refuses_unknown_ones(store, tmp_path, capsys):
    out = tmp_path / "set"
    assert _train(store, out, "--policy", "vision", "--set", "vision_downsample=3",
                  "--set", "vision_keypoints=8") == 0
    config = PolicyRunner.from_pretrained(out).config
    assert (config.vision_downsample, config.vision_keypoints) == (3, 8)
    assert _train(store, tmp_path / "bad1", "--policy", "vision", "--set", "no_such_field=1") == 2
    assert "no_such_field" in capsys.readouterr().err
    assert _train(store, tmp_path / "bad2", "--policy", "vision", "--set", "vision_keypoints") == 2
    assert "FIELD=VALUE" in capsys.readouterr().err


def test_distill_writes_a_student_that_inherits_the_teacher(store, tmp_path, capsys):
    teacher = tmp_path / "teacher"
    assert _train(store, teacher, "--policy", "tactile") == 0
    out = tmp_path / "student"
    assert _train(store, out, "--distill", str(teacher), "--solver-steps", "8") == 0
    assert "student written to" in capsys.readouterr().out
    runner = PolicyRunner.from_pretrained(out, num_inference_steps=1)
    cfg = runner.config
    assert cfg.is_student and cfg.distill_solver_steps == 8 and cfg.variant == "tactile"
    assert cfg.replace(sampler="ddim", distill_solver_steps=0, num_inference_steps=8) == \
        PolicyRunner.from_pretrained(teacher).config
    assert _train(store, tmp_path / "s2", "--distill", str(tmp_path / "missing")) == 2
    assert _train(store, tmp_path / "s3", "--distill", str(out)) == 2  # a student is no teacher
    assert "error:" in capsys.readouterr().err


def test_train_set_overrides_training_fields_and_a_waypoint_head_trains(store, tmp_path, capsys):
    out = tmp_path / "aug"
    assert _train(store, out, "--policy", "vision", "--set", "waypoint_aux_weight=1.0",
                  "--train-set", "image_color=0.3", "--train-set", "image_jitter=0.4") == 0
    log = json.loads((out / "train_log.json").read_text())
    assert (log["train_config"]["image_color"], log["train_config"]["image_jitter"]) == (0.3, 0.4)
    assert hasattr(PolicyRunner.from_pretrained(out).policy, "waypoint_head")
    assert _train(store, tmp_path / "bad1", "--policy", "vision", "--train-set", "no_such=1") == 2
    assert "TrainConfig has no field 'no_such'" in capsys.readouterr().err
    assert _train(store, tmp_path / "bad2", "--policy", "vision", "--train-set", "seed=3") == 2
    assert "--seed" in capsys.readouterr().err
    assert _train(store, tmp_path / "bad3", "--policy", "vision", "--train-set", "image_color=1.5") == 2
    assert "image_color" in capsys.readouterr().err
