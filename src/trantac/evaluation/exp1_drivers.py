"""Scripted drivers of Experiment 1's world behind the runtime's PolicyLike interface, for
checking the runtime, not policies: each reads the world's privileged state (the replay
and the hostile press the true poses; the demonstrator its vision-level estimate at reset,
then the observation), so that what the ControlLoop does to a known-good or a hostile
command stream can be measured (tests/evaluation/test_exp1.py, experiments/exp1_runtime.py).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

# What the drivers "observe" as far as the runtime's aids go: the tips and the wrist, no
# camera (they do not look at images, so the rollout need not render).
DRIVER_SENSES = SimpleNamespace(uses_vision=False, uses_imu=True, uses_force=True)
class PrivilegedReplay:
    """A 'policy' that runs the world's privileged scripted inserter (it reads the true
    poses, never the observation) and answers each 12 Hz call with a two-step chunk: the
    inserter's action for this frame and its linear extrapolation to the next. Through the
    ControlLoop it must grasp from the table, lift, carry and insert."""

    def __init__(self, world):
        from trantac.sim.insertion.scripted import PrivilegedInserter

        self.config = DRIVER_SENSES
        self.world, self.inserter = world, PrivilegedInserter()
        self.observations = 0
        self.widths: list[float] = []

    def _info(self) -> dict:
        return {"privileged": self.world.privileged(), "time": self.world.time}

    def reset(self):
        self.inserter.reset(self._info(), *self.world.ee_target())
        self.last = self.prev = None

    def observe(self, obs):
        self.observations += 1
        self.prev, self.last = self.last, self.inserter.act(self._info())

    def predict_chunk(self):
        prev = self.last if self.prev is None else self.prev
        nxt = self.last.copy()
        nxt[:3] += self.last[:3] - prev[:3]
        self.widths.append(float(self.last[9]))
        return np.stack([self.last, nxt])


class HostilePress(PrivilegedReplay):
    """Replays the inserter until it starts its descent over the rim beside the hole, then
    stays there and asks for a target 2 cm below the hand at every call: a policy that
    pushes the object into the board's top face."""

    def predict_chunk(self):
        chunk = super().predict_chunk()
        if self.inserter.phase not in ("approach", "close", "lift", "carry"):
            if not hasattr(self, "rim_xy"):
                self.rim_xy = chunk[0, :2].copy()
            chunk[:, :2] = self.rim_xy
            chunk[:, 2] = self.world.ee_pose()[0][2] - 0.02
        return chunk


class DemonstratorDriver:
    """The Experiment 1 demonstrator (it records the demonstrations) as a 24 Hz 'policy':
    one-step chunks of its action on each frame's observation (the executed one, where the
    demonstrator disturbs its commands; `command` is its own). Run with policy_hz = 24 and
    no ensembling, it shows whether the runtime keeps what the demonstrations did."""

    def __init__(self, world, seed: int = 0, demo=None):
        """demo: the InsertionDemonstrator to drive (default one with its default config)."""
        from trantac.demonstrators.insertion import InsertionDemonstrator

        self.config = DRIVER_SENSES
        self.world, self.demo, self.seed = world, demo or InsertionDemonstrator(), seed

    def reset(self):
        self.started, self.obs = False, None

    def observe(self, obs):
        self.obs = obs

    def predict_chunk(self):
        w = self.world
        if not self.started:
            self.demo.reset(self.seed, self.obs, w.privileged(), w.frame_dt, w.gripper_command())
            self.started = True
        self.command = np.asarray(self.demo.act(self.obs, w.privileged(), w.time), dtype=np.float32)
        return np.asarray(self.demo.executed(self.command), dtype=np.float32)[None]
