"""The deploy command's start-up checklist: each check passes or names what to do.

  robot ready        the arm reports no fault and takes commands
  tactile stream     a complete, gap-free IMU window from both tips, and fresh
  camera frames      a frame fresher than the watchdog's limit (only for vision policies)
  F/T tared          the wrist wrench reads ~0 N with the object held in free air, and its
                     torsion about the tool's axis stays under the torsion limit's setpoint
  workspace box      a box centre is set and the start pose lies inside the box
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from trantac.runtime.config import LoopConfig
from trantac.runtime.deploy import Bench, Check, ChecklistFailed, DeployConfig
from trantac.runtime.robot.base import moment_about_tcp


def robot_check(bench: Bench) -> Check:
    why = bench.backend.robot.fault()
    if why is not None:
        return Check("robot ready", False, why, "clear the fault (Flexiv Elements), release the E-stop, "
                     "then start again")
    return Check("robot ready", True, "no fault, accepting commands")


def tactile_check(bench: Bench, loop_cfg: LoopConfig) -> Check:
    src, robot = bench.backend.tactile, bench.backend.robot
    now = robot.time()
    window = src.window(now, loop_cfg.imu_window)
    newest = src.latest_time()
    fix = ("check both tips' cables and that `trantac sensor stream` runs on the Pi "
           "(`trantac sensor monitor` shows both tips)")
    if window is None:
        why = getattr(src, "rejected", None)
        detail = f"no complete {loop_cfg.imu_window}-sample window from both tips"
        return Check("tactile stream", False, detail + (f" ({why})" if why else ""), fix)
    age = now - float(newest)
    if age > loop_cfg.safety.stale_after_s:
        return Check("tactile stream", False, f"newest sample {age * 1e3:.0f} ms old", fix)
    # aligned device times can lie a fraction of a millisecond ahead of the host's now
    return Check("tactile stream", True, f"both tips, newest sample {max(age, 0.0) * 1e3:.1f} ms old")


def camera_check(bench: Bench, loop_cfg: LoopConfig) -> Check:
    cam, robot = bench.backend.camera, bench.backend.robot
    if cam is None:
        return Check("camera frames", True, "not used by this policy (tactile only)")
    now = robot.time()
    frame = cam.latest(now)
    fix = "check the camera's USB 3 cable and that no other program holds it (`realsense-viewer`)"
    if frame is None:
        return Check("camera frames", False, "no frame yet", fix)
    age = frame.age(now)
    if age > loop_cfg.safety.stale_after_s:
        return Check("camera frames", False, f"newest frame {age * 1e3:.0f} ms old", fix)
    h, w = frame.image.shape[:2]
    return Check("camera frames", True, f"{w}x{h}, newest frame {age * 1e3:.0f} ms old")


def tare_check(bench: Bench, cfg: DeployConfig, loop_cfg: LoopConfig | None = None) -> Check:
    robot = bench.backend.robot
    if not getattr(robot, "tared", True):
        return Check("F/T tared", False, "the wrist sensor was never tared", "restart the command")
    w = np.asarray(robot.wrench(), float)
    force = float(np.linalg.norm(w[:3]))
    if force > cfg.max_tare_force_n:
        return Check("F/T tared", False, f"{force:.2f} N with nothing touching (limit {cfg.max_tare_force_n:g} N)",
                     "lift the object clear of any contact and start again (the sensor tares at connect)")
    # torsion about the TCP's +z (the approach axis), from the same reading
    torsion = abs(float(moment_about_tcp(w, getattr(robot, "wrench_point_in_tcp", (0.0, 0.0, 0.0)))[2]))
    torsion_cfg = None if loop_cfg is None else loop_cfg.torsion
    if torsion_cfg is not None and torsion_cfg.enabled and torsion > torsion_cfg.setpoint_nm:
        return Check("F/T tared", False, f"{torsion:.3f} N m of torsion with nothing touching (the torsion limit "
                     f"turns the hand above {torsion_cfg.setpoint_nm:g} N m)",
                     "lift the object clear and start again; for a wrench this noisy raise TorsionConfig.limit_nm")
    return Check("F/T tared", True, f"{force:.2f} N, {torsion:.3f} N m of torsion at rest")


def workspace_check(bench: Bench, loop_cfg: LoopConfig) -> Check:
    centre = bench.workspace_center
    if centre is None:
        return Check("workspace box", False, "no box centre", "pass --workspace-center X,Y,Z (m, robot base "
                     "frame): the hole's opening, taught by jogging the held object onto it")
    s = loop_cfg.safety
    lo, hi = centre + np.asarray(s.workspace_low), centre + np.asarray(s.workspace_high)
    pos, _ = bench.backend.robot.ee_target()
    outside = np.maximum(lo - pos, 0.0) + np.maximum(pos - hi, 0.0)
    box = " x ".join(f"{1e3 * (b - a):.0f}" for a, b in zip(lo, hi))
    if np.any(outside > 0):
        return Check("workspace box", False, f"the start pose is {1e3 * np.linalg.norm(outside):.1f} mm outside "
                     f"the {box} mm box", "jog the arm above the hole, or correct --workspace-center")
    return Check("workspace box", True, f"{box} mm about ({', '.join(f'{v:.3f}' for v in centre)}) m, "
                 "start pose inside")


def _wait_for(probe: Callable[[], Check], wait_s: float) -> Check:
    """Re-run a check until it passes or wait_s has passed (streams need a moment)."""
    t_end = time.monotonic() + wait_s
    check = probe()
    while not check.ok and time.monotonic() < t_end:
        time.sleep(0.05)
        check = probe()
    return check


def run_checklist(bench: Bench, cfg: DeployConfig, loop_cfg: LoopConfig, out=print) -> list[Check]:
    """Run every check in order, printing each; raise ChecklistFailed at the first failure."""
    wait = 0.0 if cfg.dry_run else cfg.startup_wait_s
    probes = [lambda: robot_check(bench), lambda: tactile_check(bench, loop_cfg),
              lambda: camera_check(bench, loop_cfg), lambda: tare_check(bench, cfg, loop_cfg),
              lambda: workspace_check(bench, loop_cfg)]
    out("start-up checklist:")
    done = []
    for probe in probes:
        check = _wait_for(probe, wait)
        out(check.line())
        done.append(check)
        if not check.ok:
            raise ChecklistFailed(check)
    return done
