"""How did an Experiment 1 rollout lose its grasp? Reruns one protocol rollout and reports
the grasp's largest squeeze and the held object's fastest motion, from the simulator.

    .venv/bin/python experiments/exp1_grasp_loss.py --task usb --policy P --seed 7200011 \
        [--latency 0.0155] [--gripper-latch]

A fixed latency (seconds charged per policy call, e.g. the evaluation's mean call) makes
the rerun independent of the machine's load. A dropped object falls at about 1 m/s from
the hand's height; an object leaving the fingers much faster, with the squeeze above the
fingers' force cap (12 N), was ejected by the contact model. Privileged state only.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="usb")
    ap.add_argument("--policy", required=True)
    ap.add_argument("--seed", type=int, required=True, help="env seed of the rollout (protocol: 7,000,000 + ...)")
    ap.add_argument("--latency", type=float, default=0.0155, help="seconds charged per policy call")
    ap.add_argument("--gripper-latch", action="store_true")
    a = ap.parse_args(argv)

    import gymnasium as gym
    import torch

    torch.set_num_threads(1)
    import trantac.sim  # noqa: F401  (registers the envs)
    from trantac.evaluation.exp1_protocol import Exp1Config, Exp1Spec, exp1_loop
    from trantac.evaluation.exp1_rollout import run_exp1_rollout
    from trantac.evaluation.exp2 import PretrainedPolicy
    from trantac.sim.insertion import TASK_ENV_IDS

    loop = dataclasses.replace(exp1_loop(), latency=a.latency)
    if a.gripper_latch:
        loop = dataclasses.replace(loop, gripper_latch=dataclasses.replace(loop.gripper_latch, enabled=True))
    env = gym.make(TASK_ENV_IDS[a.task])
    rows: list[tuple[float, float, float, np.ndarray]] = []

    def tick(t, lp) -> None:
        p = env.unwrapped.world.privileged()
        rows.append((t, float(p["squeeze"]), float(np.linalg.norm(lp.last_force)), np.asarray(p["object_bottom"], float)))

    r = run_exp1_rollout(env, PretrainedPolicy(a.policy)(), Exp1Spec(a.task, 0, a.seed), Exp1Config(task=a.task, loop=loop),
                         on_tick=tick)
    t = np.array([x[0] for x in rows])
    squeeze = np.array([x[1] for x in rows])
    wrist = np.array([x[2] for x in rows])
    pos = np.stack([x[3] for x in rows])
    speed = np.linalg.norm(np.diff(pos, axis=0), axis=1) / np.maximum(np.diff(t), 1e-9)
    i = int(speed.argmax())
    print(f"seed {a.seed}: {r.outcome}, largest wrist force {r.max_wrist_force_n:.2f} N, contact {r.max_contact_force_n:.2f} N")
    print(f"largest squeeze {squeeze.max():.1f} N at {t[squeeze.argmax()]:.2f} s; fastest object motion "
          f"{speed[i]:.2f} m/s at {t[i + 1]:.2f} s; largest wrist force at {t[wrist.argmax()]:.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
