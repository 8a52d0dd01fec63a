"""Gripper latch: the fingers close once, after several policy calls in a row ask for it.

A policy that grasps (Experiment 1) samples an early close now and then on the approach,
a few percent of the calls. In closed loop one such call starts the fingers moving; the
next observations show closing fingers, which in the demonstrations happens only at the
part, so the policy goes on closing, on air. The latch reads the chunks' gripper column
only: the commanded opening stays at the start's until `calls` consecutive chunks ask,
over their first `rows` rows, for less than `fraction` of it, and from then on it is
closed (0: the fingers stop on the part). The positions are the policy's own.

It reads no sensor, only the policy's output, so any row of a comparison may have it.
Off by default: a task that re-opens the gripper (a release, a re-grasp) must not use it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trantac.runtime.types import ACTION_DIM

GRIPPER_COLUMN = ACTION_DIM - 1


@dataclass(frozen=True)
class GripperLatchConfig:
    enabled: bool = False
    calls: int = 3  # consecutive closing chunks that close the latch (3 calls = 1/4 s at 12 Hz)
    rows: int = 8  # the rows of each chunk averaged (1/3 s at 24 Hz)
    fraction: float = 0.5  # "closing": below this fraction of the start's opening

    def __post_init__(self) -> None:
        if self.calls < 1 or self.rows < 1:
            raise ValueError("gripper latch calls and rows must be >= 1")
        if not 0.0 < self.fraction < 1.0:
            raise ValueError("gripper latch fraction must be in (0, 1)")


class GripperLatch:
    def __init__(self, cfg: GripperLatchConfig | None = None) -> None:
        self.cfg = cfg or GripperLatchConfig()
        self.reset()

    def reset(self, open_width: float = 0.0) -> None:
        """At every run start: `open_width` (m) is the opening commanded until it closes."""
        if not (np.isfinite(open_width) and open_width >= 0.0):
            raise ValueError("open_width must be a finite opening >= 0 m")
        self.open_width = float(open_width)
        self.closing_calls = 0
        self.closed = False
        self.closed_at_call: int | None = None
        self._calls = 0

    def apply(self, chunk: np.ndarray) -> np.ndarray:
        """A copy of the (Ta, 10) chunk with its gripper column latched (unchanged when off)."""
        if not self.cfg.enabled:
            return chunk
        out = np.array(chunk, dtype=np.float64, copy=True)
        self._calls += 1
        asked = float(out[: self.cfg.rows, GRIPPER_COLUMN].mean())
        self.closing_calls = self.closing_calls + 1 if asked < self.cfg.fraction * self.open_width else 0
        if not self.closed and self.closing_calls >= self.cfg.calls:
            self.closed, self.closed_at_call = True, self._calls
        out[:, GRIPPER_COLUMN] = 0.0 if self.closed else self.open_width
        return out
