"""Where does an Experiment 1 rollout's largest force come from? One rollout, every control
tick: the object's contact force (simulator truth), the wrist force the admittance reads,
the admittance's offset, the true wrist torque about the flange and about the TCP (no sensor
noise drawn: the rollout stays the protocol's), the hand's pose and its command.

    .venv/bin/python experiments/exp1_force_trace.py --task fmb_rect --policy P --seed 8000043 \
        [--gripper-latch] [--latency 0.008] [--window 0.2] [--json trace.json]

The rollout is the protocol's own for that env seed (`trantac eval exp1` numbers its
rollouts seed_base + 100,000 x task + rep). Printed: the result, then the ticks within
--window seconds before and after the tick of the largest contact force (every 4th), with
the commanded orientation's angle from the first command's. The JSON has every tick.
"""

from __future__ import annotations

import argparse
import dataclasses
import json

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--task", default="fmb_rect")
    ap.add_argument("--policy", required=True)
    ap.add_argument("--seed", type=int, required=True, help="env seed (the rollout's, e.g. 8000043)")
    ap.add_argument("--gripper-latch", action="store_true")
    ap.add_argument("--latency", default="measured", help="'measured' or seconds per call")
    ap.add_argument("--inference-steps", type=int, default=None)
    ap.add_argument("--window", type=float, default=0.2, help="s printed either side of the peak")
    ap.add_argument("--json", default=None, help="write every tick here")
    args = ap.parse_args()

    from trantac.evaluation.exp1_protocol import Exp1Config, Exp1Spec, exp1_loop
    from trantac.evaluation.exp1_rollout import run_exp1_rollout
    from trantac.evaluation.exp1_run import InsertionEnvFactory
    from trantac.evaluation.exp2 import PretrainedPolicy
    from trantac.geometry import quat_angle
    from trantac.policy.policy_dir import load_config
    from trantac.runtime.robot.base import moment_about_tcp

    latency = args.latency if args.latency == "measured" else float(args.latency)
    cfg = Exp1Config(task=args.task, loop=dataclasses.replace(exp1_loop(), latency=latency))
    if args.gripper_latch:
        cfg = cfg.with_gripper_latch()
    pcfg = load_config(args.policy)
    policy = PretrainedPolicy(args.policy, num_inference_steps=args.inference_steps)()
    env = InsertionEnvFactory(args.task, render=pcfg.uses_vision, image_hw=tuple(pcfg.image_shape[1:]))()
    world = env.unwrapped.world
    rows: list[dict] = []

    def tick(t: float, lp) -> None:
        cmd = lp.last_command
        p = world.privileged()
        w = world.true_wrench()
        rows.append({"t": t, "contact_n": float(world.contact_force()), "wrist_n": lp.last_force.tolist(),
                     "hand": lp.robot.ee_pose()[0].tolist(), "command": cmd.pos.tolist(), "quat": cmd.quat.tolist(),
                     "offset": lp.admittance.offset.tolist(),
                     "torque_nm": w[3:].tolist(), "moment_tcp_nm": moment_about_tcp(w, world.ft_point_in_tcp).tolist(), "stage": str(p["stage"]), "depth": float(p["depth"])})

    result = run_exp1_rollout(env, policy, Exp1Spec(args.task, 0, args.seed), cfg, on_tick=tick)
    print(result)
    fc = np.array([r["contact_n"] for r in rows])
    k = int(np.argmax(fc))
    q0 = np.asarray(rows[0]["quat"])
    print(f"largest contact {fc[k]:.2f} N at t = {rows[k]['t']:.3f} s; ticks over 5.5 N: {int((fc > 5.5).sum())}")
    mt = np.array([np.linalg.norm(r["moment_tcp_nm"]) for r in rows])
    print(f"largest moment about the TCP {mt.max():.3f} N m at t = {rows[int(np.argmax(mt))]['t']:.3f} s")
    print("   t (s)  stage       depth  contact  wrist xyz (N)          hand - command (mm)     offset (mm)       "
          "turn (rad)  torque, moment at TCP (N m)")
    span = int(args.window / cfg.loop.control_dt)
    for r in rows[max(0, k - span):k + span:4]:
        h, c = 1e3 * np.asarray(r["hand"]), 1e3 * np.asarray(r["command"])
        print(f"{r['t']:8.3f}  {r['stage']:10s} {1e3 * r['depth']:6.1f} {r['contact_n']:7.2f}  "
              f"{np.array2string(np.asarray(r['wrist_n']), precision=1, floatmode='fixed'):22s} "
              f"{np.array2string(h - c, precision=1, floatmode='fixed'):23s} "
              f"{np.array2string(1e3 * np.asarray(r['offset']), precision=1, floatmode='fixed'):17s} "
              f"{quat_angle(q0, np.asarray(r['quat'])):.3f}      {np.linalg.norm(r['torque_nm']):.3f}  "
              f"{np.linalg.norm(r['moment_tcp_nm']):.3f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"result": result.row(), "ticks": rows}, f)
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
