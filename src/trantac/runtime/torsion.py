"""Torsion limit: the admittance's twin for the moment about the tool's own axis.

The force admittance (admittance.py) bounds the net force on the tool. A hand turned about
its approach axis while the held object sits in a keyed hole (a rectangular peg, a plug, a
key) loads the object through a couple: the hole's walls push on opposite corners with
forces that cancel in the wrist's force and add up in its moment. The fmb_rect peg twisted
0.3 rad in its hole showed a wrist force under 2 N with 0.3 N m of torsion and contact
forces that jumped to 45 N; no position offset relieves that. This layer turns the
commanded orientation about the approach axis a, by an angle phi, so that the torsion
tau = m . a (m: the wrist's moment about the TCP, world frame) stays at or under the limit:

    e = |tau| - T_set,                T_set = setpoint_fraction * limit_nm
    phi_I <- phi_I + ki * e * sign(tau) * dt      while e > 0
    phi_I shrinks towards 0 at min(ki |e|, release_speed) while e <= 0
    phi   = phi_I + kp * max(e, 0) * sign(tau)
    q_cmd = rot(a, phi) * q_policy

Turning along +tau yields to the torque the environment applies. As in the force loop, the
part of the policy's own turn that goes further against the torsion is absorbed into
phi_I once in contact (faster than contact_turn_speed below the setpoint, all of it above),
so a fast turn cannot outrun the integrator. Below the setpoint the layer is passive.

Only the torsion is limited. The bending moment about the TCP comes mostly from lateral
forces on the object's far end (92 mm below the TCP for the FMB pegs), which the force
loop already bounds; a bending limit low enough to matter would fight them.

The limit: the 5 N force limit on the two opposite corners of the FMB rectangle's 32 mm
long side (a couple of 5 N x 32 mm = 0.16 N m). For a narrower part the same torsion is a
larger corner force (the key's 8.6 mm blade: 19 N); a limit scaled down to it would sit in
the sensor's noise (0.01 N m per axis in simulation), so the limit is set per payload
where one knows better (`limit_nm`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from trantac import geometry as geo


@dataclass(frozen=True)
class TorsionConfig:
    limit_nm: float = 0.16  # N m about the tool's axis (see the module docstring)
    # Regulate to half the limit: demonstrations twist the FMB rectangle by at most 0.04 N m
    # and the trained camera policy's insertions by 0.03 N m, the sensor's noise is
    # 0.01 N m, so 0.08 N m is passive in every nominal insertion and clear of the noise.
    setpoint_fraction: float = 0.5
    # rad/(N m s): with the tips' lumped torsional stiffness about the approach axis
    # (0.9-2.7 N m/rad from the key's grasp to the rectangle's, TipParams.lumped_table) the
    # loop settles at 9-27 /s, 0.04-0.11 of the 250 Hz tick: well inside discrete stability.
    ki: float = 10.0
    kp: float = 0.1  # rad/(N m)
    max_turn_rad: float = 1.0  # never turn further than this from the policy's orientation
    contact_fraction: float = 0.5  # of the setpoint: above it, the object is held against a turn
    contact_turn_speed_rad_s: float = 0.05  # fastest turn into a twisted contact, and the release
    enabled: bool = True

    def __post_init__(self) -> None:
        if not self.limit_nm > 0:
            raise ValueError("limit_nm must be positive")
        if not 0.0 < self.setpoint_fraction <= 1.0 or not 0.0 < self.contact_fraction < 1.0:
            raise ValueError("setpoint_fraction must be in (0, 1], contact_fraction in (0, 1)")
        if self.ki <= 0 or self.kp < 0 or self.max_turn_rad <= 0 or self.contact_turn_speed_rad_s <= 0:
            raise ValueError("ki, max_turn_rad and contact_turn_speed_rad_s must be > 0, kp >= 0")

    @property
    def setpoint_nm(self) -> float:
        return self.setpoint_fraction * self.limit_nm


def turn_about(axis: np.ndarray, q_from: np.ndarray, q_to: np.ndarray) -> float:
    """The signed angle (rad) of the rotation from q_from to q_to (world frame) about the
    unit `axis`: its rotation vector's component along it."""
    rel = geo.quat_mul(np.asarray(q_to, dtype=np.float64), geo.quat_conj(np.asarray(q_from, dtype=np.float64)))
    if rel[0] < 0:
        rel = -rel
    v = rel[1:]
    s = float(np.linalg.norm(v))
    if s < 1e-12:
        return 0.0
    return 2.0 * math.atan2(s, float(rel[0])) * float(v @ axis) / s


class TorsionLimiter:
    """Stateful PI torsion limiter; call `update` once per control tick."""

    def __init__(self, cfg: TorsionConfig | None = None) -> None:
        self.cfg = cfg or TorsionConfig()
        self.reset()

    def reset(self) -> None:
        self._phi_i = 0.0
        self._sign = 1.0  # the last torsion's direction
        self._prev: np.ndarray | None = None
        self.offset_rad = 0.0
        self.active_ticks = 0  # ticks where the limiter turned the command
        self.max_torsion_nm = 0.0  # largest |torsion| read at any tick

    def update(self, target_quat: np.ndarray, moment_world: np.ndarray, dt: float,
               approach: np.ndarray | None = None) -> np.ndarray:
        """target_quat (4,) wxyz, moment_world (3,) N m about the TCP on the tool, dt s ->
        the commanded orientation (4,). approach: target_quat's approach axis in the world,
        where the caller has it already."""
        cfg = self.cfg
        q = np.asarray(target_quat, dtype=np.float64)
        m = np.asarray(moment_world, dtype=np.float64)
        if not np.all(np.isfinite(m)):
            m = np.zeros(3)  # a broken reading must not turn the arm; hold the offset
        axis = geo.approach_axis(q) if approach is None else np.asarray(approach, dtype=np.float64)
        tau = float(m @ axis)
        mag = abs(tau)
        self.max_torsion_nm = max(self.max_torsion_nm, mag)  # read even when the layer is off
        if not cfg.enabled:
            return q.copy()
        if mag > 0.5 * cfg.contact_fraction * cfg.setpoint_nm:  # below: too small to tell a side
            self._sign = math.copysign(1.0, tau)
        e = mag - cfg.setpoint_nm
        step = 0.0 if self._prev is None else turn_about(axis, self._prev, q)
        self._prev = q.copy()
        if mag > cfg.contact_fraction * cfg.setpoint_nm:
            into = -step * self._sign  # > 0: the policy turns further against the torsion
            allowed = 0.0 if e > 0 else cfg.contact_turn_speed_rad_s * dt
            if into > allowed:
                self._phi_i += (into - allowed) * self._sign
        if e > 0:
            self._phi_i += cfg.ki * e * self._sign * dt
        else:
            shrink = min(cfg.ki * (-e), cfg.contact_turn_speed_rad_s) * dt
            self._phi_i = math.copysign(max(0.0, abs(self._phi_i) - shrink), self._phi_i)
        self._phi_i = float(np.clip(self._phi_i, -cfg.max_turn_rad, cfg.max_turn_rad))
        phi = float(np.clip(self._phi_i + cfg.kp * max(e, 0.0) * self._sign, -cfg.max_turn_rad, cfg.max_turn_rad))
        self.offset_rad = phi
        if phi == 0.0:
            return q.copy()
        self.active_ticks += 1
        return geo.quat_mul(geo.axis_angle_to_quat(axis, phi), q)
