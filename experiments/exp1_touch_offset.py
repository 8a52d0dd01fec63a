"""Does a touch in Experiment 1 say which way the opening is?

The insertion demonstrator's search presses the held object on the board point by point
(trantac.demonstrators.touch_search) and visits its grid in a fixed order: it does not
steer by what a touch feels. A policy can only learn a search from its observations if
they carry the direction. This runs the demonstrator on `--episodes` seeds and, at the
frame where each press feels the board, compares the true lateral offset from the hand to
where it would insert (privileged `ee_goal_pos`, gripper frame) with what the hand could
feel:

- the tips' tilt (trantac.runtime.tilt.tilt_from_imu on the newest frame's mean specific
  force, minus its value in free air over the port),
- the wrist's lateral force (the object-board contact as the F/T sensor reads it).

For each axis and cue it prints on how many presses the cue's sign agrees with the
offset's (taking whichever of the two sign conventions fits better: a cue that agrees on
50 % carries nothing, 100 % says the direction every time), over the presses with that
axis's offset beyond `--min-offset` mm, and the correlation.

    .venv/bin/python experiments/exp1_touch_offset.py --task usb [--episodes 8] [--seed 9200000]

About 15 s an episode on one core.
"""

from __future__ import annotations

import argparse

import numpy as np


def run(task: str, episodes: int, seed: int) -> list[dict]:
    from trantac import geometry as geo
    from trantac.demonstrators.episode import run_with_options
    from trantac.demonstrators.insertion import InsertionDemoConfig, InsertionDemonstrator
    from trantac.demonstrators.insertion_eval import make_task_env
    from trantac.runtime.tilt import tilt_from_imu

    env = make_task_env(task, render=False)
    world = env.unwrapped.world
    scale = np.asarray(world.imu_scale, float)
    presses: list[dict] = []
    for i in range(episodes):
        agent = InsertionDemonstrator(InsertionDemoConfig())
        state = {"rest": None, "prev": None}

        def on_frame(fr, agent=agent, state=state):
            if fr.imu is None or len(fr.imu) == 0:
                return
            acc_l = fr.imu.left[:, :3].mean(0) * scale[:3]
            acc_r = fr.imu.right[:, :3].mean(0) * scale[:3]
            stage = agent.stage
            if stage == "descend" and state["rest"] is None:
                state["rest"] = (acc_l, acc_r)  # free air over the port, the object held
            phase = agent._phase if stage == "search" else None
            pressed = state["prev"] == "down" and phase == "move"  # this frame felt the board: next point
            state["prev"] = phase
            if not pressed or state["rest"] is None:
                return
            R = geo.quat_to_mat(fr.ee_quat)
            offset = R.T @ (np.asarray(fr.privileged["ee_goal_pos"], float) - fr.ee_pos)
            tilt = tilt_from_imu(acc_l - state["rest"][0], acc_r - state["rest"][1])
            wrench = np.asarray(fr.obs["observation.state.wrench"], float)
            presses.append({"episode": i, "offset": offset[:2], "tilt": tilt, "force": (R.T @ wrench[:3])[:2]})

        out = run_with_options(env, agent, seed + i, None, on_frame)
        print(f"  seed {seed + i}: {'inserted' if out.success else 'failed'} in {out.duration_s:.1f} s, "
              f"{sum(p['episode'] == i for p in presses)} presses", flush=True)
    env.close()
    return presses


def agreement(offset: np.ndarray, cue: np.ndarray, min_offset: float) -> tuple[float, float, int]:
    keep = np.abs(offset) > min_offset
    if keep.sum() < 3:
        return float("nan"), float("nan"), int(keep.sum())
    o, c = offset[keep], cue[keep]
    agree = float(np.mean(np.sign(o) == np.sign(c)))
    corr = float(np.corrcoef(o, c)[0, 1]) if np.std(c) > 0 else float("nan")
    return max(agree, 1 - agree), corr, int(keep.sum())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--task", default="usb")
    ap.add_argument("--episodes", type=int, default=8)
    ap.add_argument("--seed", type=int, default=9200000)
    ap.add_argument("--min-offset", type=float, default=0.3, help="mm: presses with a smaller offset on an "
                                                                  "axis are left out of that axis")
    args = ap.parse_args()
    presses = run(args.task, args.episodes, args.seed)
    if not presses:
        print("no presses: every episode went in at the first touch")
        return
    off = np.array([p["offset"] for p in presses])
    for name, key, rows in (("tilt (tips)", "tilt", (1, 0)), ("lateral force (wrist)", "force", (0, 1))):
        cue = np.array([p[key] for p in presses])
        for axis, label in enumerate("xy"):
            # the tilt about gripper y answers an offset along x and the one about x an
            # offset along y; the force answers along its own axis
            a, r, n = agreement(off[:, axis], cue[:, rows[axis]], args.min_offset * 1e-3)
            print(f"{args.task} offset along gripper {label}: {name} agrees in sign on {100 * a:.0f} % of {n} "
                  f"presses (correlation {r:+.2f})")


if __name__ == "__main__":
    main()
