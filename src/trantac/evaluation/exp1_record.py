"""Experiment 1 demonstrations recorded through the runtime's control loop (`trantac
collect --task T --through-loop`): the demonstrator drives the same ControlLoop that runs
a learned policy in `trantac eval exp1` (24 Hz calls, one-step chunks, the 250 Hz target
interpolation, admittance and safety, no aids, no latency), and each frame's observation,
the full-rate IMU stream and the demonstrator's command are written to the store.

Why: the env (`trantac collect` without the flag) moves the hand along one linear ramp
per 24 Hz frame, while the loop sends a new target at every 250 Hz tick. The soft tips
ring differently under the two (the tips' own motion is most of what their IMUs read
before the first touch), so a policy whose windows come from the env's ramps sees other
windows in closed loop than in training. Recorded through the loop, the windows hold the
runtime's own motion (0.45 m/s^2 rms at the tips before the grasp on usb, against 0.10
from the env). A usb TranTac policy trained on them did no better in closed loop
(docs/findings.md, "Experiment 1 policies"); the env stays the default recorder.

The store's format, seeds, retries and metadata are those of
`trantac.data.record_insertion`; the metadata adds `recorded_through: "control_loop"`
and the loop's rates.
"""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np

from trantac.data.writer import EpisodeStore
from trantac.evaluation.exp1_drivers import DemonstratorDriver


class _RecordingDemonstrator(DemonstratorDriver):
    """The demonstrator as a 24 Hz 'policy' that also writes each call's frame: the
    observation the loop assembled and the demonstrator's own command (a disturbed
    demonstrator executes another, demonstrators/perturb.py)."""

    def __init__(self, world, demo, writer, images: bool, seed: int):
        super().__init__(world, seed=seed, demo=demo)
        # what the rollout wires up: the camera only when images are recorded
        self.config = SimpleNamespace(uses_vision=images, uses_imu=True, uses_force=True)
        self.writer, self.images = writer, images

    def predict_chunk(self) -> np.ndarray:
        chunk = super().predict_chunk()
        w, obs = self.world, self.obs
        pos, quat = w.ee_pose()
        img = None
        if self.images:
            img = np.rint(obs["observation.image.wrist"] * 255.0).astype(np.uint8).transpose(1, 2, 0)
        self.writer.add_frame(float(w.time), ee_pos=pos, ee_quat=quat, wrench=obs["observation.state.wrench"],
                              gripper=float(w.gripper_width()), action=self.label(pos), action_t=float(w.time),
                              image=img)
        return chunk

    def label(self, pos: np.ndarray) -> np.ndarray:
        """The command recorded for this frame (the hand at `pos`): the demonstrator's."""
        return self.command


def loop_recording_config(task: str, max_duration_s: float = 40.0):
    """The Experiment 1 protocol's runtime as the demonstrator runs it: 24 Hz calls, no
    ensembling (each call's one-step chunk is the command), no aids (the demonstrator has
    its own contact search), nothing charged for inference."""
    from trantac.evaluation.exp1_protocol import Exp1Config
    from trantac.runtime import EnsembleConfig

    cfg = Exp1Config(task=task, rollouts=1, aids=False, max_duration_s=max_duration_s)
    loop = dataclasses.replace(cfg.loop, latency=0.0, policy_hz=24.0, ensemble=EnsembleConfig(enabled=False))
    return dataclasses.replace(cfg, loop=loop)


@dataclasses.dataclass
class _Outcome:  # what record_with_retries reads of an attempt
    success: bool
    max_contact_force: float


def record_loop_episode(store: EpisodeStore, env, agent, meta: dict, images: bool, make_driver=None):
    """One demonstration through the control loop into a new writer; returns (writer not
    yet committed, outcome). `make_driver(world, demo, writer, images, seed)` builds what
    drives the loop (default the demonstrator alone; `exp1_dagger` hands over from a policy)."""
    from trantac.evaluation.exp1_protocol import Exp1Spec
    from trantac.evaluation.exp1_rollout import run_exp1_rollout

    world = env.unwrapped.world
    wc = world.cfg
    cfg = loop_recording_config(meta["task"])
    w = store.episode(meta, image_shape=(wc.image_height, wc.image_width) if images else None)
    driver = (make_driver or _RecordingDemonstrator)(world, agent, w, images, int(meta["seed"]))
    try:
        res = run_exp1_rollout(env, driver, Exp1Spec(meta["task"], 0, int(meta["seed"])), cfg,
                               on_imu=w.add_imu_batch)
    except BaseException:
        w.abort()
        raise
    w.add_events(agent.events)
    w.meta.update({"success": res.success, "max_contact_force_n": res.max_contact_force_n,
                   "duration_s": res.time_s, "final_stage": res.final_stage, "outcome": res.outcome,
                   "max_wrist_force_n": res.max_wrist_force_n,
                   "delta_mm": round(1e3 * float(np.linalg.norm(agent.scene.hole_error)), 4),
                   "recorded_through": "control_loop",
                   "loop": {"policy_hz": cfg.loop.policy_hz, "control_hz": cfg.loop.control_hz,
                            "interpolation": cfg.loop.interpolation}})
    return w, _Outcome(res.success, res.max_contact_force_n)


def collect_through_loop(out, cfg, progress: bool = True) -> dict:
    """`trantac.data.record_insertion.collect_insertion` (same config, same store), with
    every demonstration run through the control loop."""
    from trantac.data.record_insertion import collect_insertion

    return collect_insertion(out, cfg, progress, record_episode=record_loop_episode, label=" (loop)")
