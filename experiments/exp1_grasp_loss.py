"""How did an Experiment 1 rollout lose its grasp? Reruns one protocol rollout and reports
the grasp's largest squeeze and the held object's fastest motion, from the simulator.

    .venv/bin/python experiments/exp1_grasp_loss.py --task usb --policy P --seed 7200011 \
        [--latency 0.0155] [--gripper-latch] [--pad-collider box] [--record calls.npz]
    .venv/bin/python experiments/exp1_grasp_loss.py --task usb --seed 7200011 \
        --replay calls.npz [--pad-collider mesh]

A fixed latency (seconds charged per policy call, e.g. the evaluation's mean call) makes
the rerun independent of the machine's load. A dropped object falls at about 1 m/s from
the hand's height; an object leaving the fingers much faster, with the squeeze above the
fingers' force cap (12 N), was ejected by the contact model. Privileged state only.

`--record` keeps the simulator's state and the arm's and fingers' commands at every
physics advance from 0.3 s before the largest squeeze to 0.1 s after it; `--replay` plays
those commands from the first recorded state in a world built with `--pad-collider`, so
one contact model's failure can be rerun in another without the policy (the state vector
is the same for both pad colliders: a geom adds no degree of freedom).
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

# the world's commanded motion between advances: the arm interpolator's segment and the
# fingers' width command (set by set_ee_target / set_gripper, read by advance)
_COMMANDS = ("_from_pos", "_from_quat", "_tgt_pos", "_tgt_quat", "_t_from", "_t_to", "_finger_cmd", "_finger_ramp")


def _state(world) -> np.ndarray:
    import mujoco

    s = np.empty(mujoco.mj_stateSize(world.model, mujoco.mjtState.mjSTATE_INTEGRATION))
    mujoco.mj_getState(world.model, world.data, s, mujoco.mjtState.mjSTATE_INTEGRATION)
    return s


def _record(world, calls: list) -> None:
    """Wrap world.advance so that each call's starting state and commands are kept."""
    advance = world.advance

    def recorded(n):
        # the integration state holds the solver's warm start too, so a replay starts exactly here
        calls.append({"n": int(n), "state": _state(world),
                      **{k: np.array(getattr(world, k), dtype=np.float64) for k in _COMMANDS}})
        return advance(n)

    world.advance = recorded


def _summary(t, squeeze, pos) -> tuple[float, float, float, float]:
    speed = np.linalg.norm(np.diff(pos, axis=0), axis=1) / np.maximum(np.diff(t), 1e-9)
    i = int(speed.argmax())
    return float(squeeze.max()), float(t[squeeze.argmax()]), float(speed[i]), float(t[i + 1])


def replay(env, path: str, seed: int) -> int:
    """Play recorded advance calls from the first recorded state."""
    import mujoco

    rec = np.load(path)
    env.reset(seed=seed)
    w = env.unwrapped.world
    size = _state(w).size
    if rec["state"].shape[1] != size:
        raise SystemExit(f"{path}: state size {rec['state'].shape[1]} is not this world's ({size})")
    mujoco.mj_setState(w.model, w.data, rec["state"][0], mujoco.mjtState.mjSTATE_INTEGRATION)
    mujoco.mj_forward(w.model, w.data)
    S = mujoco.mjtState
    ctrl0 = sum(mujoco.mj_stateSize(w.model, f) for f in (S.mjSTATE_TIME, S.mjSTATE_QPOS, S.mjSTATE_QVEL,
                                                          S.mjSTATE_ACT, S.mjSTATE_WARMSTART))
    rows = []
    for i, n in enumerate(rec["n"]):
        for k in _COMMANDS:
            v = rec[k][i]
            setattr(w, k, v.copy() if v.ndim else float(v))
        w.data.ctrl[:6] = rec["state"][i][ctrl0:ctrl0 + 6]  # a duration-0 arm target is written to ctrl
        w.advance(int(n))
        p = w.privileged()
        rows.append((w.time, float(p["squeeze"]), np.asarray(p["object_bottom"], float)))
    t = np.array([r[0] for r in rows])
    sq, t_sq, sp, t_sp = _summary(t, np.array([r[1] for r in rows]), np.stack([r[2] for r in rows]))
    print(f"replay of {len(rows)} advances ({t[0]:.2f}-{t[-1]:.2f} s), pad collider {w.cfg.pad_collider}: "
          f"largest squeeze {sq:.1f} N at {t_sq:.2f} s; fastest object motion {sp:.2f} m/s at {t_sp:.2f} s; "
          f"grasped at the end: {w.privileged()['grasped']}")
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="usb")
    ap.add_argument("--policy", help="policy directory (not with --replay)")
    ap.add_argument("--seed", type=int, required=True, help="env seed of the rollout (protocol: 7,000,000 + ...)")
    ap.add_argument("--latency", type=float, default=0.0155, help="seconds charged per policy call")
    ap.add_argument("--gripper-latch", action="store_true")
    ap.add_argument("--pad-collider", choices=["mesh", "box"], default="mesh", help="the pads' collision shape")
    ap.add_argument("--record", metavar="NPZ", help="keep the advances around the largest squeeze here")
    ap.add_argument("--replay", metavar="NPZ", help="play a --record file instead of running the policy")
    a = ap.parse_args(argv)
    if (a.policy is None) == (a.replay is None):
        ap.error("give exactly one of --policy and --replay")

    import gymnasium as gym
    import torch

    torch.set_num_threads(1)
    import trantac.sim  # noqa: F401  (registers the envs)
    from trantac.evaluation.exp1_protocol import Exp1Config, Exp1Spec, exp1_loop
    from trantac.evaluation.exp1_rollout import run_exp1_rollout
    from trantac.evaluation.exp2 import PretrainedPolicy
    from trantac.sim.insertion import TASK_ENV_IDS

    env = gym.make(TASK_ENV_IDS[a.task], pad_collider=a.pad_collider)
    if a.replay:
        return replay(env, a.replay, a.seed)
    loop = dataclasses.replace(exp1_loop(), latency=a.latency)
    if a.gripper_latch:
        loop = dataclasses.replace(loop, gripper_latch=dataclasses.replace(loop.gripper_latch, enabled=True))
    rows: list[tuple[float, float, float, np.ndarray]] = []
    calls: list[dict] = []
    if a.record:
        _record(env.unwrapped.world, calls)

    def tick(t, lp) -> None:
        p = env.unwrapped.world.privileged()
        rows.append((t, float(p["squeeze"]), float(np.linalg.norm(lp.last_force)), np.asarray(p["object_bottom"], float)))

    r = run_exp1_rollout(env, PretrainedPolicy(a.policy)(), Exp1Spec(a.task, 0, a.seed), Exp1Config(task=a.task, loop=loop),
                         on_tick=tick)
    t = np.array([x[0] for x in rows])
    squeeze = np.array([x[1] for x in rows])
    wrist = np.array([x[2] for x in rows])
    sq, t_sq, sp, t_sp = _summary(t, squeeze, np.stack([x[3] for x in rows]))
    print(f"seed {a.seed}, pad collider {a.pad_collider}: {r.outcome}, largest wrist force {r.max_wrist_force_n:.2f} N, "
          f"contact {r.max_contact_force_n:.2f} N")
    print(f"largest squeeze {sq:.1f} N at {t_sq:.2f} s; fastest object motion {sp:.2f} m/s at {t_sp:.2f} s; "
          f"largest wrist force at {t[wrist.argmax()]:.2f} s")
    if a.record:
        keep = [c for c in calls if t_sq - 0.3 <= c["state"][0] <= t_sq + 0.1]
        np.savez_compressed(a.record, **{k: np.stack([c[k] for c in keep]) for k in keep[0]})
        print(f"{len(keep)} advances ({keep[0]['state'][0]:.2f}-{keep[-1]['state'][0]:.2f} s) written to {a.record}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
