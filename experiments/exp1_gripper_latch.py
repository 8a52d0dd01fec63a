"""Does a trained Experiment 1 policy grasp when its gripper command is latched?

In closed loop the camera policies closed the fingers early on the approach: one call
that samples a close starts the fingers moving, the next observations show closing
fingers, which in the demonstrations only happens at the part, and the policy closes on
air. Here the chunk's gripper column is replaced by a latch: open until K consecutive
calls average below half open over their first 8 rows (1/3 s), then closed for good. The
positions are the policy's own. Prints per rollout where it ended and whether it grasped.

    .venv/bin/python experiments/exp1_gripper_latch.py --task usb --policy P --rollouts 6 --calls 3
"""

from __future__ import annotations

import argparse

import numpy as np


class LatchedGripper:
    """A PolicyRunner whose chunks' gripper column is open until `calls` consecutive calls
    ask for less than half `open_width` (mean of the first 8 rows), then 0."""

    def __init__(self, runner, calls: int, open_width: float) -> None:
        self.runner, self.calls, self.open_width = runner, calls, open_width
        self.config, self.keys = runner.config, runner.keys
        self.reset()

    def reset(self) -> None:
        self.runner.reset()
        self.low, self.closed = 0, False

    def observe(self, obs) -> None:
        self.runner.observe(obs)

    def predict_chunk(self) -> np.ndarray:
        chunk = np.array(self.runner.predict_chunk(), copy=True)
        self.low = self.low + 1 if float(chunk[:8, 9].mean()) < 0.5 * self.open_width else 0
        self.closed = self.closed or self.low >= self.calls
        chunk[:, 9] = 0.0 if self.closed else self.open_width
        return chunk


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="usb", choices=["fmb_rect", "fmb_circle_square", "usb", "key"])
    ap.add_argument("--policy", required=True, help="trained policy directory")
    ap.add_argument("--rollouts", type=int, default=6)
    ap.add_argument("--calls", type=int, default=3, help="consecutive closing calls that close the latch")
    ap.add_argument("--max-duration", type=float, default=40.0, help="s per rollout")
    ap.add_argument("--seed-base", type=int, help="first env seed (default: the protocol's)")
    args = ap.parse_args()

    from trantac.demonstrators.insertion_eval import make_task_env
    from trantac.evaluation.exp1_protocol import EXP1_SEED_BASE, Exp1Config
    from trantac.evaluation.exp1_rollout import run_exp1_rollout
    from trantac.policy import PolicyRunner

    cfg = Exp1Config(task=args.task, rollouts=args.rollouts, max_duration_s=args.max_duration,
                     seed_base=EXP1_SEED_BASE if args.seed_base is None else args.seed_base)
    env = make_task_env(args.task, render=True)
    world = env.unwrapped.world
    env.reset(seed=0)
    policy = LatchedGripper(PolicyRunner.from_pretrained(args.policy), args.calls, float(world.gripper_command()))
    grasped = 0
    for spec in cfg.specs():
        res = run_exp1_rollout(env, policy, spec, cfg)
        grasped += bool(res.ever_grasped)
        print(f"seed {spec.seed}: {res.outcome}, grasped {res.ever_grasped}, lifted {res.ever_lifted}, "
              f"largest contact {res.max_contact_force_n:.2f} N", flush=True)
    print(f"grasped in {grasped} of {args.rollouts} rollouts")
    env.close()


if __name__ == "__main__":
    main()
