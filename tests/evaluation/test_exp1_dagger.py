"""DAgger demonstrations (evaluation/exp1_dagger.py): a 'policy' drives the control loop
until the hand-over, the demonstrator after, and every frame is labelled with the
demonstrator's command. The stand-in policy holds the hand 8 mm beside where it started,
which no plain demonstration ever does."""

from types import SimpleNamespace

import numpy as np

from trantac.data.check import check_store
from trantac.data.reader import EpisodeReader
from trantac.data.record_insertion import InsertionCollectConfig, collect_insertion
from trantac.evaluation.exp1_dagger import LABEL_STEP_M, dagger_recorder

BESIDE = np.array([8e-3, 0.0, 0.0])


class HoldsBeside:
    config = SimpleNamespace(uses_vision=True, uses_imu=True, uses_force=True, imu_window=146)

    def reset(self):
        self.start = None
        self.calls = 0

    def observe(self, obs):
        self.obs = obs

    def predict_chunk(self):
        self.calls += 1
        pose = np.asarray(self.obs["observation.state.ee_pose"], np.float64)
        if self.start is None:
            self.start = pose.copy()
        return np.concatenate([self.start[:3] + BESIDE, self.start[3:9], [0.05]]).astype(np.float32)[None]


def test_the_policy_drives_until_the_handover_and_every_frame_has_the_demonstrators_label(tmp_path):
    out = tmp_path / "usb_dagger.zarr"
    policy = HoldsBeside()
    cfg = InsertionCollectConfig(task="usb", episodes=1, base_seed=3, images=True)
    stats = collect_insertion(out, cfg, progress=False, record_episode=dagger_recorder(policy, "holds-beside", (1.5, 1.5)))
    assert stats["committed"] == 1 and stats["dropped"] == 0
    assert [p for p in check_store(out) if p.severity == "error"] == []
    ep = EpisodeReader(out).load(0)
    assert ep.meta["success"] and ep.meta["recorded_through"] == "dagger" and ep.meta["handover_s"] == 1.5
    assert ep.meta["max_contact_force_n"] <= 5.0 and ep.frames["image"].shape[1:] == (96, 96, 3)
    names = [e["name"] for e in ep.events]
    assert "handover" in names and names.index("handover") < names.index("close_command")
    t = ep.frames["t"] - ep.frames["t"][0]
    pos, label = ep.frames["ee_pos"], ep.frames["action"][:, :3]
    driven = (t > 1.0) & (t < 1.5)
    # while the policy drove, the hand was where it sent it, 8 mm off the plan, and each
    # label leads it one reach step towards the demonstrator's target, not all the way
    lead = np.linalg.norm(pos[driven] - label[driven], axis=1)
    assert np.all(lead <= LABEL_STEP_M + 1e-6) and lead.min() > 0.9 * LABEL_STEP_M
    # after the hand-over the hand comes back at no more than that step per frame
    after = (t > 1.6) & (t < 2.2)
    assert np.linalg.norm(np.diff(pos[after], axis=0), axis=1).max() < 2.5 * LABEL_STEP_M
    assert int(1.5 * 24) - 1 <= policy.calls <= int(1.5 * 24) + 1  # and was not asked after the hand-over
