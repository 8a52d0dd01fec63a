"""Does the camera find the part and the port in closed loop? One protocol rollout of a
policy with the waypoint head (PolicyConfig.waypoint_aux_weight), and at every policy call
the head's estimate of the next waypoint against the simulator's truth.

    .venv/bin/python experiments/exp1_waypoint_trace.py --task usb --policy P --seed 7200000 \
        [--gripper-latch] [--latency 0.006] [--every 6]

The truth is the tool point of the nominal grasp before the object is held, and after it
the tool point that puts the object's bottom over the hole. Printed per call (every
`--every`-th): time, stage, the hand, the head's lateral (world x, y) error, how far the
hand still is from the truth sideways and, before the grasp, the head's height error and
how far above the grasp's height the hand is (mm), and with a search anchor
(PolicyConfig.search_anchor) the hand's offset from it; then the median lateral error before
and after the grasp. Open loop, on recorded demonstrations, `experiments/reach_agreement.py`
gives the same head's error.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np


class _Traced:
    """A PolicyRunner that also evaluates its waypoint head at every call."""

    def __init__(self, runner, world):
        self.runner, self.world = runner, world
        self.config = runner.config
        self.rows: list[dict] = []

    @property
    def seed(self):
        return self.runner.seed

    @seed.setter
    def seed(self, value):
        self.runner.seed = value

    def reset(self):
        self.runner.reset()

    def observe(self, obs):
        self.runner.observe(obs)

    def predict_chunk(self):
        import torch

        from trantac import geometry as geo

        chunk = self.runner.predict_chunk()
        with torch.inference_mode():
            batch = self.runner.batch()
            est = self.runner.policy.waypoint_offsets(batch, self.runner.frame_features())[0].double().numpy()
        pose = batch["observation.state.ee_pose"][0, -1].double().numpy()
        guess = pose[:3] + geo.rot6d_to_mat(pose[3:9]) @ est  # the head answers in the hand's frame
        p = self.world.privileged()
        held = bool(p["grasped"])
        truth = np.asarray(p["ee_goal_pos"] if held else p["grasp_tcp_pos"], float)
        self.rows.append({"t": float(self.world.time), "stage": str(p["stage"]), "held": held, "hand": pose[:3],
                          "error_mm": 1e3 * float(np.linalg.norm((guess - truth)[:2])),
                          "z_error_mm": 1e3 * float(guess[2] - truth[2]),
                          "to_go_mm": 1e3 * float(np.linalg.norm((pose[:3] - truth)[:2])),
                          "above_mm": 1e3 * float(pose[2] - truth[2]),
                          "anchor": batch.get("observation.state.search_anchor")})
        return chunk


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="usb")
    ap.add_argument("--policy", required=True)
    ap.add_argument("--seed", type=int, default=7_200_000, help="env seed (protocol: 7,000,000 + 100,000 x task + rep)")
    ap.add_argument("--latency", type=float, default=0.006, help="seconds charged per policy call")
    ap.add_argument("--gripper-latch", action="store_true")
    ap.add_argument("--every", type=int, default=6, help="print every n-th call")
    ap.add_argument("--no-ensemble", action="store_true", help="execute only the newest chunk (no averaging)")
    a = ap.parse_args(argv)

    import torch

    torch.set_num_threads(1)
    from trantac.evaluation.exp1_protocol import Exp1Config, Exp1Spec, exp1_loop
    from trantac.evaluation.exp1_rollout import run_exp1_rollout
    from trantac.evaluation.exp1_run import InsertionEnvFactory
    from trantac.evaluation.exp2 import PretrainedPolicy
    from trantac.policy.policy_dir import load_config

    pcfg = load_config(a.policy)
    if pcfg.waypoint_aux_weight <= 0:
        raise SystemExit(f"{a.policy}: this policy has no waypoint head (waypoint_aux_weight is 0)")
    env = InsertionEnvFactory(a.task, render=pcfg.uses_vision, image_hw=tuple(pcfg.image_shape[1:]))()
    loop = dataclasses.replace(exp1_loop(), latency=a.latency)
    if a.gripper_latch:
        loop = dataclasses.replace(loop, gripper_latch=dataclasses.replace(loop.gripper_latch, enabled=True))
    if a.no_ensemble:
        loop = dataclasses.replace(loop, ensemble=dataclasses.replace(loop.ensemble, enabled=False))
    pol = _Traced(PretrainedPolicy(a.policy)(), env.unwrapped.world)
    r = run_exp1_rollout(env, pol, Exp1Spec(a.task, 0, a.seed), Exp1Config(task=a.task, loop=loop))
    print(f"{'t (s)':>6s} {'stage':10s} {'hand (mm)':>24s} {'head error':>10s} {'height':>8s} {'to go':>7s} "
          f"{'above':>7s} {'anchor (mm)' if pcfg.search_anchor is not None else ''}")
    for i, row in enumerate(pol.rows):
        if i % a.every == 0:
            hand = " ".join(f"{1e3 * v:7.1f}" for v in row["hand"])
            z = "" if row["held"] else f"{row['z_error_mm']:+6.1f}"
            above = "" if row["held"] else f"{row['above_mm']:+6.1f}"
            anchor = row["anchor"]
            anchor = "" if anchor is None else ("not set" if not anchor[0, 2] else
                                                 f"{float(anchor[0, 0]):+5.1f} {float(anchor[0, 1]):+5.1f}")
            print(f"{row['t']:6.2f} {row['stage']:10s} {hand:>24s} {row['error_mm']:8.1f} mm {z:>8s} "
                  f"{row['to_go_mm']:5.1f} mm {above:>7s} {anchor}")
    for held, name in ((False, "before the grasp"), (True, "holding")):
        err = [row["error_mm"] for row in pol.rows if row["held"] == held]
        if err:
            print(f"{name}: {len(err)} calls, lateral head error median {np.median(err):.1f} mm "
                  f"(p90 {np.percentile(err, 90):.1f})")
    print(f"seed {a.seed}: {r.outcome}, {r.time_s:.1f} s, largest contact {r.max_contact_force_n:.2f} N")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
