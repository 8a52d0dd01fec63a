"""Can the tips alone tell the part's first touch of the board from the carry to it?

    .venv/bin/python experiments/exp1_tip_touch_vs_carry.py runs/demo/fmb_rect/demos.zarr [--episodes 40]

For every Experiment 1 demonstration with a `touch` event: the contact detector of the
demonstrators (`ContactDetector`: the IMU windows' spread and largest sample against the
free-motion feel it learns online) is run over the stored IMU stream frame by frame, as a
runtime aid would run it, armed once the gripper command has been steady for 1.5 s after
the grasp (the touch settle's gate), learning while no touch is known. Printed per
episode: the largest score (window spread / free-motion spread) and peak (largest sample
deviation, in free-motion stds) in the carry (from arming to 50 ms before the
demonstrator's touch) and at the touch (the 200 ms after it). A detector can only take
the touch from the tips if the touch's figures stand above the carry's.

The demonstrator itself does not face this: it knows its own phase and re-learns the
free-motion feel at the start of its slow descent.
"""

from __future__ import annotations

import argparse

import numpy as np

FRAME_S = 1 / 24


def scores(ep, steady_s: float = 1.5) -> tuple[list[float], list[float]] | None:
    from trantac.demonstrators.detect import ContactDetector, DetectorConfig
    from trantac.runtime.types import SteadyGrip
    from trantac.sensing.timing import IMU_WINDOW

    touch = [e["t"] for e in ep.events if e["name"] == "touch"]
    if not touch:
        return None
    t_touch = touch[0]
    imu = {tip: ep.imu_si(tip) for tip in ("left", "right")}
    stamps = ep.imu_t
    never = 1e9
    det = ContactDetector(DetectorConfig(imu_ratio=never, peak_sigma=never))  # never fires: we only read
    grip = SteadyGrip(1e-3, unmoved_is_steady=False)  # not armed before the grasp, as the tilt guard
    carry, at = [0.0, 0.0], [0.0, 0.0]
    for k, t in enumerate(ep.frames["t"]):
        grip.update(ep.frames["action"][k, -1], FRAME_S)
        ends = {tip: int(np.searchsorted(stamps[tip], t, side="right")) for tip in imu}
        if min(ends.values()) < IMU_WINDOW:
            continue
        if not grip.held(steady_s):
            det.reset()
            continue
        before = t < t_touch - 0.05
        det.update(*(imu[tip][ends[tip] - IMU_WINDOW:ends[tip]] for tip in ("left", "right")), np.zeros(6),
                   learn=before)
        if before:
            carry = [max(carry[0], det.score), max(carry[1], det.peak)]
        elif t < t_touch + 0.2:
            at = [max(at[0], det.score), max(at[1], det.peak)]
    return carry, at


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("store")
    ap.add_argument("--episodes", type=int, default=40)
    args = ap.parse_args()
    from trantac.data.reader import EpisodeReader

    reader = EpisodeReader(args.store)
    rows = []
    for i in reader.indices[:args.episodes]:
        got = scores(reader.load(i, images=False))
        if got is None:
            continue
        (cs, cp), (ts, tp) = got
        rows.append((cs, cp, ts, tp))
        print(f"episode {i:3d}  carry score {cs:6.1f} peak {cp:6.1f}   touch score {ts:6.1f} peak {tp:6.1f}")
    if not rows:
        raise SystemExit(f"{args.store}: no episode with a touch event")
    a = np.array(rows)
    above = int(np.sum((a[:, 2] > a[:, 0]) & (a[:, 3] > a[:, 1])))
    thr_s, thr_p = a[:, 0].max(), a[:, 1].max()
    caught = int(np.sum((a[:, 2] > thr_s) | (a[:, 3] > thr_p)))
    print(f"\n{len(a)} episodes: the touch above its own carry on both figures in {above}; "
          f"above every carry's largest (score {thr_s:.1f}, peak {thr_p:.1f}) in {caught}")
    print(f"median carry score {np.median(a[:, 0]):.1f} peak {np.median(a[:, 1]):.1f}; "
          f"median touch score {np.median(a[:, 2]):.1f} peak {np.median(a[:, 3]):.1f}")


if __name__ == "__main__":
    main()
