"""The force limit under a hostile policy, as a measurement.

Push: a policy that asks, at every call, for a target 2 cm beyond the current pose along
the approach axis (straight into the board), on several objects x directions x deltas of
the slot world; the largest object-board contact force over all control ticks, with and
without the admittance.

Twist: on every Experiment 1 task, the object held 5 mm into its hole (aligned), a policy
that asks at every call for the current pose turned 0.3 rad about the approach axis and
pushed 2 cm along it: the hole's walls take the twist as a couple the wrist's force does
not show. The largest contact force and wrist torsion, with and without the torsion limit.

    python -m trantac.evaluation.hostile [--objects prism40,usb,key,ellipse60] [--seconds 2]
        [--tasks fmb_rect,fmb_circle_square,usb,key]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from trantac.evaluation.protocol import DIRECTIONS
from trantac.geometry import approach_axis, axis_angle_to_quat, quat_mul
from trantac.runtime import AdmittanceConfig, ControlLoop, LoopConfig, Target
from trantac.runtime.backends import grasping_sim_backend, sim_backend
from trantac.runtime.torsion import TorsionConfig


class PushInto:
    """Hostile policy: the measured pose moved `depth` m along the approach axis."""

    def __init__(self, world, depth: float = 0.02) -> None:
        self.world, self.depth = world, depth

    def reset(self) -> None:
        pass

    def observe(self, obs) -> None:
        pass

    def predict_chunk(self) -> np.ndarray:
        p, q = self.world.ee_pose()
        t = Target(p + self.depth * approach_axis(q), q, self.world.gripper_command())
        return np.tile(t.to_action(), (16, 1))


class TwistInto(PushInto):
    """Hostile policy: the measured pose turned `angle` rad about the approach axis (signed)
    and moved `depth` m along it."""

    def __init__(self, world, angle: float, depth: float = 0.02) -> None:
        super().__init__(world, depth)
        self.angle = angle

    def predict_chunk(self) -> np.ndarray:
        p, q = self.world.ee_pose()
        a = approach_axis(q)
        t = Target(p + self.depth * a, quat_mul(axis_angle_to_quat(a, self.angle), q), self.world.gripper_command())
        return np.tile(t.to_action(), (16, 1))


def twist_case(world, angle: float, cfg: LoopConfig, seconds: float, seed: int = 11) -> dict:
    """One InsertionWorld task, the object held 5 mm into its hole, turned by TwistInto."""
    world.reset(seed, start="held", held_offset=(0.0, 0.0, -0.005))
    be = grasping_sim_backend(world, camera=False)
    be.robot.wait_until(world.time + cfg.imu_window * world.imu_dt)
    loop = ControlLoop(be.robot, TwistInto(world, angle), be.tactile, None, cfg)
    peak = [0.0]

    def on_tick(t, lp):
        peak[0] = max(peak[0], world.contact_force())

    st = loop.run(seconds, gripper_width=world.gripper_command(),
                  workspace_reference=world.privileged()["hole_pos"], on_tick=on_tick)
    return {"task": world.task.name, "angle": angle, "max_contact_force_n": peak[0],
            "max_wrist_force_n": st.max_force_n, "max_torsion_nm": st.max_torsion_nm,
            "held": bool(world.privileged()["grasped"])}


def push_case(world, obj: str, direction: str, delta: float, cfg: LoopConfig, seconds: float, seed: int = 11) -> dict:
    world.reset(seed=seed, object=obj, delta_mm=delta, direction=direction)
    be = sim_backend(world, camera=False)
    be.robot.wait_until(world.time + cfg.imu_window * world.imu_dt)
    loop = ControlLoop(be.robot, PushInto(world), be.tactile, None, cfg)
    peak = [0.0]

    def on_tick(t, lp):
        peak[0] = max(peak[0], world.contact_force())

    st = loop.run(seconds, gripper_width=world.gripper_command(),
                  workspace_reference=world.privileged()["slot_pos"], on_tick=on_tick)
    return {"object": obj, "direction": direction, "delta_mm": delta, "max_contact_force_n": peak[0],
            "max_wrist_force_n": st.max_force_n, "final_contact_force_n": world.contact_force(),
            "inserted": bool(world.privileged()["success"])}


def main(argv: list[str] | None = None) -> int:
    from trantac.sim.config import WorldConfig
    from trantac.sim.world import SlotWorld

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objects", default="prism40,usb,key,ellipse60")
    ap.add_argument("--deltas", default="1,3")
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--control-hz", type=float, default=LoopConfig().control_hz)
    ap.add_argument("--tasks", default="fmb_rect,fmb_circle_square,usb,key",
                    help="Experiment 1 tasks for the twist cases ('' for none)")
    args = ap.parse_args(argv)
    world = SlotWorld(WorldConfig(render=False))
    base = LoopConfig(control_hz=args.control_hz)
    t0 = time.perf_counter()
    for label, cfg in (("admittance", base),
                       ("no admittance", dataclasses.replace(base, admittance=AdmittanceConfig(enabled=False)))):
        rows = [push_case(world, o, d, float(x), cfg, args.seconds)
                for o in args.objects.split(",") for d in DIRECTIONS for x in args.deltas.split(",")]
        worst = max(rows, key=lambda r: r["max_contact_force_n"])
        print(f"{label:14s}: {len(rows)} cases, largest contact force {worst['max_contact_force_n']:.2f} N "
              f"({worst['object']} {worst['direction']} {worst['delta_mm']:g} mm), largest wrist "
              f"{max(r['max_wrist_force_n'] for r in rows):.2f} N, inserted by pushing "
              f"{sum(r['inserted'] for r in rows)}/{len(rows)}")
    if args.tasks:
        from trantac.sim.insertion.config import InsertionWorldConfig
        from trantac.sim.insertion.world import InsertionWorld

        worlds = {t: InsertionWorld(InsertionWorldConfig(task=t, render=False)) for t in args.tasks.split(",")}
        for label, cfg in (("torsion limit", base),
                           ("no torsion limit", dataclasses.replace(base, torsion=TorsionConfig(enabled=False)))):
            rows = [twist_case(w, sign * 0.3, cfg, args.seconds) for w in worlds.values() for sign in (1.0, -1.0)]
            worst = max(rows, key=lambda r: r["max_contact_force_n"])
            print(f"twist, {label:16s}: {len(rows)} cases, largest contact force {worst['max_contact_force_n']:.2f} N "
                  f"({worst['task']} {worst['angle']:+.1f} rad), largest wrist {max(r['max_wrist_force_n'] for r in rows):.2f}"
                  f" N, largest torsion {max(r['max_torsion_nm'] for r in rows):.3f} N m, still held "
                  f"{sum(r['held'] for r in rows)}/{len(rows)}")
    print(f"{time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
