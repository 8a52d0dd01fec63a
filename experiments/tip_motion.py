"""Do the tips' accelerometers read the hand's own motion, and does imu_motion_removal
take it off?

Per recorded demonstration store: over every frame of the first `--episodes`
demonstrations, the correlation between the hand's acceleration along each gripper axis
(trantac.sensing.motion: from the poses) and the tips' specific force along the same axis
(the newest frame's mean of both chips, tared at the episode start as the policies see
it), its regression slope (1 for a rigid mount), and the 99th percentile of that force:
once as the policy sees it by default, once with the hand's motion removed.

    .venv/bin/python experiments/tip_motion.py usb.zarr [--episodes 6]

About 10 s a store.
"""

from __future__ import annotations

import argparse

import numpy as np


def rows(path: str, episodes: int, removal: bool) -> list[str]:
    from trantac.data.windows import WindowDataset
    from trantac.sensing.motion import pose_accelerations
    from trantac.sensing.mounting import in_gripper
    from trantac.sensing.timing import IMU_WINDOW

    ds = WindowDataset(path, obs_horizon=1, action_horizon=1, imu_window=IMU_WINDOW, images=False,
                       imu_tare=IMU_WINDOW, imu_motion_removal=removal,
                       episodes=list(range(episodes)))
    acc = np.concatenate([pose_accelerations(e.pose) for e in ds.episodes])
    force = np.array([[in_gripper(s["observation.imu.left"][0].mean(0), s["observation.imu.right"][0].mean(0), a)
                       for a in (0, 1)] for s in (ds[i] for i in range(len(ds)))])
    out = []
    for a, name in enumerate("xy"):
        keep = np.abs(acc[:, a]) < 5.0  # a frame's pose jump (a grasp's jolt) is no acceleration to copy
        r = np.corrcoef(force[keep, a], acc[keep, a])[0, 1]
        slope = np.polyfit(acc[keep, a], force[keep, a], 1)[0]
        out.append(f"  gripper {name}: correlation {r:+.2f}, slope {slope:+.2f}, force p99 "
                   f"{np.percentile(np.abs(force[:, a]), 99):.3f} m/s^2 (hand p99 {np.percentile(np.abs(acc[:, a]), 99):.3f})")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("stores", nargs="+")
    ap.add_argument("--episodes", type=int, default=6)
    args = ap.parse_args()
    for path in args.stores:
        for removal in (False, True):
            print(f"{path}, {'hand motion removed' if removal else 'as recorded'}:")
            print("\n".join(rows(path, args.episodes, removal)))


if __name__ == "__main__":
    main()
