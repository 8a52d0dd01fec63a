"""How much do the tips shake before the grasp, in the demonstrations and in closed loop?

    .venv/bin/python experiments/exp1_tip_vibration.py --dataset runs/exp1/usb.zarr
    .venv/bin/python experiments/exp1_tip_vibration.py --task usb --policy P --seed 7700000 \
        [--interpolate] [--latency 0.02]

Both print the RMS of the tips' accelerometers and gyros (both tips, all axes, minus each
axis's mean over the first 0.3 s) from 0.5 s after the start until the gripper is first
commanded shut. For the demonstrations that is the recorded readings (with the sensor's
noise, about 0.03 m/s^2 and 0.004 rad/s rms at rest); for a policy it is the ideal IMU
of one protocol-style rollout through `trantac eval exp1`'s runtime (gripper latch on).
A policy that reads the tips sees its own motion in these windows: motion that shakes
the tips much more than the demonstrations did is out of its training distribution.

`--interpolate` makes the simulated robot ramp each control tick's target over the time
since the previous one (a robot's own setpoint interpolation) instead of stepping to it.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

START_S = 0.5  # s: the first 0.5 s are the still start and the first policy calls
TARE_S = 0.3


def _rms(x: np.ndarray) -> tuple[float, float]:
    return float(np.sqrt((x[:, [0, 1, 2, 6, 7, 8]] ** 2).mean())), float(np.sqrt((x[:, [3, 4, 5, 9, 10, 11]] ** 2).mean()))


def demonstrations(path: str) -> int:
    from trantac.data.reader import EpisodeReader
    from trantac.data.windows import closed_commands

    reader = EpisodeReader(path)
    acc, gyr = [], []
    for i in range(len(reader)):
        ep = reader.load(i, images=False)
        closed = closed_commands(ep.frames["action"][:, -1])
        if not closed.any():
            continue
        t_close = float(ep.frames["t"][int(np.argmax(closed))])
        t = ep.imu_t["left"]
        x = np.concatenate([ep.imu_si("left"), ep.imu_si("right")], axis=1)
        if t_close <= t[0] + START_S + 0.1:
            continue
        y = x[(t >= t[0] + START_S) & (t < t_close)] - x[t < t[0] + TARE_S].mean(axis=0)
        a, g = _rms(y)
        acc.append(a)
        gyr.append(g)
    print(f"{path}: {len(acc)} demonstrations, {START_S} s to the first close command: accel RMS median "
          f"{np.median(acc):.3f} m/s^2 (range {min(acc):.3f}-{max(acc):.3f}), gyro RMS median {np.median(gyr):.4f} rad/s")
    return 0


def rollout(task: str, policy: str, seed: int, latency: float, interpolate: bool) -> int:
    import gymnasium as gym
    import torch

    torch.set_num_threads(1)
    import trantac.sim  # noqa: F401  (registers the envs)
    from trantac.evaluation.exp1_protocol import Exp1Config, Exp1Spec, exp1_loop
    from trantac.evaluation.exp1_rollout import run_exp1_rollout
    from trantac.evaluation.exp2 import PretrainedPolicy
    from trantac.runtime.robot.sim import SimRobot
    from trantac.sim.insertion import TASK_ENV_IDS

    if interpolate:
        last: dict[int, float] = {}

        def ramped(self, pos, quat) -> None:
            t = self.world.time
            dt = min(max(t - last.get(id(self), t), 0.0), 0.05)
            last[id(self)] = t
            self.world.set_ee_target(np.asarray(pos, dtype=np.float64), np.asarray(quat, dtype=np.float64), duration=dt)

        SimRobot.set_ee_target = ramped
    loop = dataclasses.replace(exp1_loop(), latency=latency)
    loop = dataclasses.replace(loop, gripper_latch=dataclasses.replace(loop.gripper_latch, enabled=True))
    env = gym.make(TASK_ENV_IDS[task])
    world = env.unwrapped.world
    samples: list[tuple[float, np.ndarray]] = []
    closed_at = [np.inf]
    advance = world.advance

    def recorded(n):
        batch = advance(n)
        if n:
            samples.append((world.time, world.last_true.copy()))
        if closed_at[0] == np.inf and world.gripper_command() < 1e-4:
            closed_at[0] = world.time
        return batch

    world.advance = recorded
    r = run_exp1_rollout(env, PretrainedPolicy(policy)(), Exp1Spec(task, 0, seed), Exp1Config(task=task, loop=loop))
    tare = np.concatenate([s for t, s in samples if t < TARE_S]).mean(axis=0)
    y = np.concatenate([s for t, s in samples if START_S <= t < closed_at[0]]) - tare
    a, g = _rms(y)
    print(f"{policy}, seed {seed}{', interpolated targets' if interpolate else ''}: {r.outcome}; {START_S} s to the "
          f"first close command ({min(closed_at[0], r.time_s):.1f} s): accel RMS {a:.3f} m/s^2, gyro RMS {g:.4f} rad/s "
          f"(ideal IMU)")
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dataset", help="recorded Experiment 1 demonstrations")
    ap.add_argument("--task", default="usb")
    ap.add_argument("--policy")
    ap.add_argument("--seed", type=int, default=7_700_000)
    ap.add_argument("--latency", type=float, default=0.02, help="seconds charged per policy call")
    ap.add_argument("--interpolate", action="store_true")
    a = ap.parse_args(argv)
    if (a.dataset is None) == (a.policy is None):
        ap.error("give exactly one of --dataset and --policy")
    return demonstrations(a.dataset) if a.dataset else rollout(a.task, a.policy, a.seed, a.latency, a.interpolate)


if __name__ == "__main__":
    raise SystemExit(main())
