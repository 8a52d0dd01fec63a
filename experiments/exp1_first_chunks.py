"""Where does an Experiment 1 policy plan to go at the start, before the grasp?

Open loop on recorded demonstrations (a store no training saw): at frames 0, 5, 10, 20 and
30 of each of the first `--episodes` demonstrations, the policy samples one chunk from the
recorded observations; printed is where the chunk's last row puts the hand relative to the
latest position (world mm), beside where the demonstration's own chunk went. At the
paper's start the part lies below the open fingers, so the demonstrations come straight
down; a policy that plans large sideways moves there has the carry's steps (towards the
port) in its approach.

    .venv/bin/trantac collect --task usb --episodes 5 --seed 6100000 --out held_out.zarr
    .venv/bin/python experiments/exp1_first_chunks.py --policy P --dataset held_out.zarr

About 10 s.
"""

from __future__ import annotations

import argparse

import numpy as np

FRAMES = (0, 5, 10, 20, 30)


def main() -> None:
    import torch

    from trantac.data.windows import WindowDataset
    from trantac.policy.policy_dir import load_pretrained

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--policy", required=True)
    ap.add_argument("--dataset", required=True)
    ap.add_argument("--episodes", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0, help="the sampler's noise seed")
    args = ap.parse_args()
    pol = load_pretrained(args.policy, use_ema=True).eval()
    ds = WindowDataset.for_policy(args.dataset, pol.config, images=pol.config.uses_vision)
    gen = torch.Generator().manual_seed(args.seed)
    sideways = []
    for e, (first, end) in enumerate(ds.episode_ranges()[:args.episodes]):
        for k in FRAMES:
            if first + k >= end:
                continue
            s = ds[first + k]
            batch = {key: torch.as_tensor(s[key])[None] for key in pol.config.observation_keys}
            with torch.inference_mode():
                chunk = pol.generate_actions(batch, generator=gen)[0].double().numpy()
            here = s["observation.state.ee_pose"][-1, :3]
            plan, demo = 1e3 * (chunk[-1, :3] - here), 1e3 * (s["action"][-1, :3] - here)
            sideways.append((np.hypot(*plan[:2]), np.hypot(*demo[:2])))
            print(f"episode {e} frame {k:2d}: planned dx {plan[0]:+5.1f} dy {plan[1]:+5.1f} dz {plan[2]:+5.1f}   "
                  f"demonstration dx {demo[0]:+5.1f} dy {demo[1]:+5.1f} dz {demo[2]:+5.1f} mm")
    side = np.array(sideways)
    print(f"sideways over the chunk: planned median {np.median(side[:, 0]):.1f} mm (max {side[:, 0].max():.1f}), "
          f"demonstrations median {np.median(side[:, 1]):.1f} mm (max {side[:, 1].max():.1f})")


if __name__ == "__main__":
    main()
