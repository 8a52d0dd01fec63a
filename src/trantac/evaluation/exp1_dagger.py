"""Demonstrations from a learned policy's own states (DAgger: Ross et al., AISTATS 2011):
`trantac collect --task T --dagger POLICY_DIR`. The policy drives the control loop from
the start until a hand-over time drawn per episode; from then on the demonstrator does.
Every frame is labelled with the demonstrator's command, whoever drove, so that the store
holds the states the policy drifts into (the hand beside the part at the grasp height, a
grasp off the shell's centre) with the command that leads out of them, and then the
demonstrator's way to a finished insertion from there. Where the hand is off the
demonstrator's plan the label leads it by at most a reach's frame step (`LABEL_STEP_M`)
towards the demonstrator's target, not all the way to it.

The demonstrator plans from its scene estimate at the episode's start and follows the
measured hand only at its arrival checks, so while the policy drives its target waits at
the next goal of its plan and each label points there. At the hand-over the hand is
wherever the policy left it: the executed command is the demonstrator's plus the offset
the hand had from it, and that offset decays with `PerturbConfig.settle_tau`, as a
disturbed demonstration's does (demonstrators/perturb.py), but by at most a label's step
per frame, so that the hand is not yanked. The hand-over is drawn before the grasp closes
(`handover_s`): after a grasp the policy made, the demonstrator's plan no longer matches
the scene.

The store, the seeds, the retries and the loop are those of `exp1_record` (a failed
episode is dropped and retried on another seed); the metadata adds `recorded_through:
"dagger"`, the policy's directory and the hand-over time.
"""

from __future__ import annotations

import numpy as np

from trantac.evaluation.exp1_record import _RecordingDemonstrator, record_loop_episode

HANDOVER_S = (1.0, 6.0)  # s after the start: the policy's reach, descent and close
# m per frame (36 mm/s at 24 Hz, the demonstrator's reach speed): how far a label may lead
# the hand while the hand is off the demonstrator's plan
LABEL_STEP_M = 1.5e-3
OFF_PLAN_M = 1e-3  # m: after the hand-over, the hand is off the plan while its offset is over this


class _DaggerDriver(_RecordingDemonstrator):
    """The policy's command until `handover` (s after the first call), then the
    demonstrator's; every frame written with the demonstrator's command."""

    def __init__(self, world, demo, writer, images: bool, seed: int, policy, handover: float):
        super().__init__(world, demo, writer, images, seed)
        self.policy, self.handover = policy, float(handover)
        self.config = policy.config  # the loop feeds the windows, camera and force the policy takes
        self._demo_window = int(world.cfg.imu_window)  # the demonstrator's detector reads its own window length

    def reset(self):
        super().reset()
        if hasattr(self.policy, "seed"):
            self.policy.seed = self.seed
        self.policy.reset()
        self.t0, self.offset, self.handed_over = None, np.zeros(3), False

    def label(self, pos: np.ndarray) -> np.ndarray:
        """The demonstrator's command, its position brought to within LABEL_STEP_M of the
        hand while the hand is off its plan: the policy may leave the hand tens of mm from
        the plan's next goal (17-139 mm at the hand-over on usb), and a policy trained on
        labels that far ahead of the hand commands jumps of that size. Led by a step, the
        label is the way to the goal at the demonstrator's own reach speed."""
        out = np.array(self.command, dtype=np.float32, copy=True)
        gap = np.asarray(out[:3], float) - np.asarray(pos, float)
        n = float(np.linalg.norm(gap))
        off_plan = not self.handed_over or float(np.linalg.norm(self.offset)) > OFF_PLAN_M
        if off_plan and n > LABEL_STEP_M:
            out[:3] = (np.asarray(pos, float) + gap * (LABEL_STEP_M / n)).astype(np.float32)
        return out

    def observe(self, obs):
        self.policy.observe(obs)
        w = self._demo_window
        self.obs = {k: (v[-w:] if k.startswith("observation.imu.") else v) for k, v in obs.items()}

    def predict_chunk(self):
        demo = super().predict_chunk()[0]  # writes the frame with the demonstrator's own command
        t = float(self.world.time)
        self.t0 = t if self.t0 is None else self.t0
        if t - self.t0 < self.handover:
            own = self.policy.predict_chunk()[0]
            self.offset = np.asarray(own[:3], float) - np.asarray(demo[:3], float)
            return np.asarray(own, dtype=np.float32)[None]
        if not self.handed_over:
            self.handed_over = True
            self.demo._event("handover", offset_m=float(np.linalg.norm(self.offset)))
        # the offset decays as a disturbed demonstration's, at most a label's step per frame
        n = float(np.linalg.norm(self.offset))
        if n > 0:
            shrink = min(n * (1 - np.exp(-self.world.frame_dt / self.demo.cfg.perturb.settle_tau)), LABEL_STEP_M)
            self.offset *= 1 - shrink / n
        out = np.asarray(demo, dtype=np.float32).copy()
        out[:3] += self.offset.astype(np.float32)
        return out[None]


def dagger_recorder(policy, policy_dir: str, handover_s: tuple[float, float] = HANDOVER_S):
    """A `record_episode` for `collect_insertion`: the policy drives until a hand-over drawn
    uniformly in `handover_s` (seeded by the episode's seed), the demonstrator after."""
    lo, hi = handover_s
    if not 0 <= lo <= hi:
        raise ValueError(f"handover_s must be an ordered non-negative range, got {handover_s}")

    def record(store, env, agent, meta, images):
        handover = float(np.random.default_rng([int(meta["seed"]), 0xDA66]).uniform(lo, hi))

        def driver(world, demo, writer, imgs, seed):
            return _DaggerDriver(world, demo, writer, imgs, seed, policy, handover)

        w, out = record_loop_episode(store, env, agent, meta, images, make_driver=driver)
        w.meta.update({"recorded_through": "dagger", "dagger_policy": str(policy_dir), "handover_s": handover})
        return w, out

    return record


def collect_dagger(out, cfg, policy_dir: str, handover_s: tuple[float, float] = HANDOVER_S,
                   progress: bool = True) -> dict:
    """`collect_insertion` (same config, same store) with the policy in `policy_dir` driving
    each episode until its hand-over."""
    from trantac.data.record_insertion import collect_insertion
    from trantac.errors import UserError
    from trantac.policy.runner import PolicyRunner

    if not cfg.images:
        raise UserError("--dagger records the camera the policy drives by: drop --no-images")
    policy = PolicyRunner.from_pretrained(policy_dir)
    if not policy.config.uses_vision:
        raise UserError(f"{policy_dir}: an Experiment 1 policy sees the camera; this one does not")
    return collect_insertion(out, cfg, progress, record_episode=dagger_recorder(policy, policy_dir, handover_s),
                             label=" (dagger)")
