"""Disturbed demonstrations (DART: Laskey et al., "DART: Noise Injection for Robust
Imitation Learning", CoRL 2017): the hand executes the demonstrator's command plus a slowly
wandering offset while it moves through the air, and the store records the demonstrator's
own, undisturbed command.

Why: a policy trained only on the demonstrator's states drifts in closed loop into states
no demonstration visits (on usb the traced policies stay 8-9 mm beside the part all the
way down and never correct it) and there it has nothing to copy. With the offset, the
demonstrations hold states beside the planned path, each labelled with the command that
leads back onto it, since the demonstrator's target does not follow the disturbance.

The offset is, per axis, an Ornstein-Uhlenbeck process (correlation time `tau`) passed
through a first-order low-pass of the same time constant, scaled to the standard deviation
`std`. An Ornstein-Uhlenbeck process alone moves by std * sqrt(2 dt / tau) in a frame
(1.5 mm at 4 mm, 0.6 s, 24 Hz): a jerk the tips would ring at and the part could slip
under. Filtered, a frame's step is 0.27 mm rms and the offset's acceleration 0.08 m/s^2
rms, 0.3 at most (the demonstrator's own speed ramps use 0.3). Vertically it only lifts
the hand (a smooth |z|), so that a disturbed hand never pushes fingers or part into the
table or the board. It runs only while the demonstrator
moves towards a goal in the air (reach, lift, carry); once its target has arrived there,
or in any other stage, the offset decays with `settle_tau` and nothing new is drawn, so
that the hand converges where the demonstrator sent it before the fingers close or the
descent starts, and the contact stages run undisturbed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

AIR_STAGES = ("reach", "lift", "carry")
MAX_STD_M = 0.02  # m: a larger offset is no longer a disturbance of the task but another task
_Z_SOFT = 1e-3  # m: the |z| is smoothed below this, so that the lift has no kink at zero


@dataclass(frozen=True)
class PerturbConfig:
    std: float = 0.0  # m, per horizontal axis (0: no disturbance)
    vertical: float = 0.5  # the vertical offset's scale relative to std (upwards only)
    tau: float = 0.6  # s, correlation time (a reach or a carry lasts ~1 s)
    settle_tau: float = 0.12  # s, decay once the target has arrived or the stage is not moving in the air
    stages: tuple[str, ...] = AIR_STAGES

    def __post_init__(self) -> None:
        if self.std < 0 or self.vertical < 0:
            raise ValueError(f"perturbation std and vertical scale must be >= 0, got {self.std}, {self.vertical}")
        if self.std > MAX_STD_M:
            raise ValueError(f"perturbation std {self.std} m is over {1e3 * MAX_STD_M:g} mm: a disturbance, not a new task")
        if self.tau <= 0 or self.settle_tau <= 0:
            raise ValueError("tau and settle_tau must be positive")


class CommandPerturbation:
    """`reset(seed, dt)`, then `step(active)` once per frame; `offset` is the position offset
    (3,) to add to the executed command."""

    def __init__(self, cfg: PerturbConfig):
        self.cfg = cfg
        self.offset = np.zeros(3)
        self._noise = np.zeros(3)
        self._state = np.zeros(3)

    def reset(self, seed: int, dt: float) -> None:
        # its own stream: a demonstrator with and without the disturbance draws its style alike
        self.rng = np.random.default_rng([int(seed), 0xDA27])
        self.dt = float(dt)
        self._noise = np.zeros(3)
        self._state = np.zeros(3)
        self.offset = np.zeros(3)

    @property
    def enabled(self) -> bool:
        return self.cfg.std > 0

    def step(self, active: bool) -> np.ndarray:
        c = self.cfg
        if not self.enabled:
            return self.offset
        if active:
            a = np.exp(-self.dt / c.tau)
            # sqrt(2): a first-order low-pass of time constant tau halves an OU process's variance
            drive = np.sqrt(2.0) * c.std
            self._noise = a * self._noise + np.sqrt(1 - a * a) * drive * self.rng.standard_normal(3)
            self._state = a * self._state + (1 - a) * self._noise
        else:
            decay = np.exp(-self.dt / c.settle_tau)
            self._noise = self._noise * decay
            self._state = self._state * decay
        x, y, z = self._state
        lift = c.vertical * (np.sqrt(z * z + _Z_SOFT ** 2) - _Z_SOFT)
        self.offset = np.array([x, y, lift])
        return self.offset


__all__ = ["AIR_STAGES", "MAX_STD_M", "CommandPerturbation", "PerturbConfig"]
