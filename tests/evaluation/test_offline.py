"""`trantac eval offline`: a policy against recorded demonstrations, open loop. A stand-in
runner that answers with a fixed gripper pins the early-close and early-open counts."""

from types import SimpleNamespace

import numpy as np
import pytest

from trantac.cli.main import main
from trantac.data.windows import WindowDataset
from trantac.data.writer import EpisodeStore
from trantac.evaluation.offline import replay_episodes, summarize
from trantac.sensing.imu_model import IMUSpec

META = {"task": "usb", "object": "usb", "delta_mm": None, "direction": "none", "seed": 0,
        "success": True, "imu_scale": IMUSpec().scale, "imu_rate_hz": 1000.0}
OPEN, CLOSE_AT, N = 0.032, 20, 50  # the demonstration closes at frame 20 of 50


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("off") / "g.zarr"
    t = np.arange(0, 2.5, 1e-3)
    with EpisodeStore(path, fsync=False) as st:
        for _ in range(2):
            with st.episode(META) as ep:
                for tip in ("left", "right"):
                    ep.add_imu(tip, t, np.zeros((len(t), 6), np.int16))
                for k in range(N):
                    g = OPEN if k < CLOSE_AT else 0.0
                    ep.add_frame(0.1 + k / 24, ee_pos=[0, 0, 0.05 - 1e-3 * k], ee_quat=[1, 0, 0, 0],
                                 wrench=np.zeros(6), gripper=g,
                                 action=np.r_[0, 0, 0.05 - 1e-3 * (k + 1), 1, 0, 0, 0, 1, 0, g].astype(np.float32))
    return path


class FixedGripper:
    """Follows the demonstrated position exactly (it reads the pose) and commands one width."""

    def __init__(self, width):
        self.width = width
        self.config = SimpleNamespace(action_horizon=16)
        self.keys = ("observation.state.ee_pose",)

    def reset(self):
        pass

    def observe(self, obs):
        self.pose = obs["observation.state.ee_pose"]

    def predict_chunk(self):
        row = np.r_[self.pose[:2], self.pose[2] - 1e-3, 1, 0, 0, 0, 1, 0, self.width].astype(np.float32)
        return np.tile(row, (16, 1))


def test_a_closed_hand_closes_early_on_every_open_frame_and_an_open_one_opens_while_holding(store):
    ds = WindowDataset(store, images=False)
    lead = 8
    closed = summarize(replay_episodes(FixedGripper(0.0), ds, lead=lead))
    # eligible: frames whose next `lead` frames are all open, in each of the 2 episodes
    assert closed["early_close"] == {"frames": 2 * (CLOSE_AT - lead), "of": 2 * (CLOSE_AT - lead), "share": 1.0}
    assert closed["early_open"]["frames"] == 0 and closed["early_open"]["of"] > 0
    assert closed["position_error_mm"]["median"] == pytest.approx(0.0, abs=1e-3)
    # the stand-in holds one step ahead for the whole chunk, the demonstration goes on down
    assert closed["chunk_end_error_mm"]["median"] == pytest.approx(15.0, abs=1e-3)
    opened = summarize(replay_episodes(FixedGripper(OPEN), ds, lead=lead))
    assert opened["early_close"]["frames"] == 0 and opened["early_open"]["share"] == 1.0
    with pytest.raises(ValueError, match="lead"):
        replay_episodes(FixedGripper(0.0), ds, lead=0)


class TurnedHand(FixedGripper):
    """The same, with the hand turned 10 degrees about the approach axis."""

    def predict_chunk(self):
        from trantac.geometry import axis_angle_to_quat, quat_to_rot6d

        chunk = super().predict_chunk()
        chunk[:, 3:9] = quat_to_rot6d(axis_angle_to_quat([0.0, 0.0, 1.0], np.radians(10.0)))
        return chunk


def test_the_orientation_error_is_the_angle_between_the_hands(store):
    ds = WindowDataset(store, images=False)
    assert summarize(replay_episodes(FixedGripper(0.0), ds))["rotation_error_deg"]["max"] == pytest.approx(0.0, abs=1e-3)
    turned = summarize(replay_episodes(TurnedHand(0.0), ds))["rotation_error_deg"]
    assert turned["median"] == pytest.approx(10.0, abs=1e-3) and turned["max"] == pytest.approx(10.0, abs=1e-3)


def test_the_command_writes_its_summary_and_plots_and_refuses_bad_input(store, tmp_path, capsys):
    from trantac.policy import make_config
    from trantac.training import TrainConfig, Trainer

    cfg = make_config("proprio", "cpu", down_dims=(16, 32), n_groups=4, step_embed_dim=16)
    pol = tmp_path / "pol"
    Trainer(cfg, TrainConfig(steps=2, batch_size=8, progress=False, imu_tilt_mix=0.0), WindowDataset.for_policy(store, cfg, images=False),
            pol).train()
    out = tmp_path / "off"
    assert main(["eval", "offline", "--policy", str(pol), "--dataset", str(store), "--episodes", "0-1",
                 "--out", str(out), "--plots", "1", "--quiet"]) == 0
    assert (out / "offline.json").is_file() and (out / "offline_ep0.png").is_file()
    assert "closes early on" in capsys.readouterr().out
    assert main(["eval", "offline", "--policy", str(pol), "--dataset", str(store), "--episodes", "x"]) == 2
    assert "--episodes" in capsys.readouterr().err
