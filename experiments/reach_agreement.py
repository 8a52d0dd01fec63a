"""Does the camera find the part? Open loop on recorded Experiment 1 demonstrations, the
frames before each demonstration's grasp (the reach).

    .venv/bin/python experiments/reach_agreement.py --policy runs/exp1/usb_vision \
        --dataset runs/exp1/usb_heldout.zarr [--json out.json]

Per frame of the reach it compares the policy's chunk with the demonstration: the
chunk's planned sideways move (its last row's position minus the latest, world x, y)
against the demonstration's over the same rows, as a cosine where the demonstration moves
more than 3 mm sideways; and, for a policy with the auxiliary waypoint head
(PolicyConfig.waypoint_aux_weight), the head's error (mm) on the hand-frame offset to the
grasp. Prints the share of frames with cosine > 0.7, the median cosine and the head's
median error; the frames of a still start are counted separately (there only the image
says where the part is). Use demonstrations no training saw for a held-out figure.
"""

from __future__ import annotations

import argparse
import json

import numpy as np


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", required=True)
    ap.add_argument("--dataset", required=True)
    ap.add_argument("--episodes", help="comma-separated episode indices (default all)")
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--json")
    a = ap.parse_args(argv)

    import torch

    torch.set_num_threads(1)
    from trantac.data import WindowDataset
    from trantac.data.windows import closed_commands
    from trantac.policy.config import POSE_KEY, WAYPOINT_KEY
    from trantac.policy.policy_dir import load_pretrained

    policy = load_pretrained(a.policy).eval()
    cfg = policy.config
    eps = [int(e) for e in a.episodes.split(",")] if a.episodes else None
    ds = WindowDataset.for_policy(a.dataset, cfg, episodes=eps)
    frames = []
    for (lo, hi), e in zip(ds.episode_ranges(), ds.episodes):
        closed = closed_commands(e.action[:, -1])
        close = int(np.argmax(closed)) if closed.any() else hi - lo
        pos = e.pose[:, :3]
        moved = np.linalg.norm(pos - pos[0], axis=1) > 0.5e-3
        first_move = int(np.argmax(moved)) if moved.any() else close
        frames += [(lo + k, k < first_move) for k in range(close)]
    keys = (*cfg.observation_keys, "action", WAYPOINT_KEY)
    cos, still, err = [], [], []
    g = torch.Generator().manual_seed(0)
    for i in range(0, len(frames), a.batch):
        part = frames[i:i + a.batch]
        items = [ds[j] for j, _ in part]
        batch = {k: torch.from_numpy(np.stack([it[k] for it in items])) for k in keys}
        with torch.no_grad():
            chunk = policy.generate_actions(batch, generator=g)
            if hasattr(policy, "waypoint_head"):
                pred = policy.waypoint_offsets(batch)
                true = policy.waypoint_targets(batch[WAYPOINT_KEY], batch[POSE_KEY])
                err += (pred - true)[:, :2].norm(dim=1).mul(1e3).tolist()
        latest = batch[POSE_KEY][:, -1, :2]
        plan = (chunk[:, -1, :2] - latest).numpy()
        demo = (batch["action"][:, -1, :2] - latest).numpy()
        for (_, s), p, d in zip(part, plan, demo):
            if np.linalg.norm(d) > 3e-3:
                c = float(p @ d / (np.linalg.norm(p) * np.linalg.norm(d) + 1e-12))
                (still if s else cos).append(c)
    out = {"policy": a.policy, "dataset": a.dataset, "reach_frames": len(frames)}
    for name, c in (("moving", cos), ("still_start", still)):
        c = np.asarray(c)
        out[name] = {"frames": int(len(c)), "agree_share": float((c > 0.7).mean()) if len(c) else None,
                     "median_cosine": float(np.median(c)) if len(c) else None}
    out["waypoint_head_median_error_mm"] = float(np.median(err)) if err else None
    print(json.dumps(out, indent=2))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
