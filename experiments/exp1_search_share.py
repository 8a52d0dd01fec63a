"""How much of an Experiment 1 demonstration is the touch search, and what decides it?

The insertion demonstrator touches down where sight puts the opening (1-2 mm off), then
feels for it point by point on a grid around the first touch (trantac.demonstrators.
touch_search). Which point it visits next depends on the points already visited, which a
policy that sees two frames cannot observe. This prints, per store, the share of frames
between the first touch and the opening's discovery, how many grid points that took, and
how many demonstrations went in at the first touch.

    .venv/bin/python experiments/exp1_search_share.py STORE.zarr [STORE.zarr ...]

Reads the demonstrator's events (`touch`, `dip`, `opening_found`) that every episode of
`trantac collect --task T` stores; a second or so per store.
"""

from __future__ import annotations

import argparse

import numpy as np


def search_stats(path: str) -> dict:
    from trantac.data.reader import EpisodeReader

    reader = EpisodeReader(path)
    total = searched = 0.0
    points, first_touch_in = [], 0
    for index in reader.indices:
        ep = reader.load(index, images=False)
        t = ep.frames["t"]
        names = [e["name"] for e in ep.events]
        if "touch" not in names:
            continue
        t_touch = next(e["t"] for e in ep.events if e["name"] == "touch")
        found = [e for e in ep.events if e["name"] == "opening_found"]
        t_end = found[0]["t"] if found else float(t[-1])
        total += float(t[-1] - t[0])
        searched += t_end - t_touch
        n = int(found[0].get("point", 0)) if found else -1
        points.append(n)
        first_touch_in += n == 0
    pts = np.array([p for p in points if p >= 0])
    return {"episodes": len(points), "search_share": searched / max(total, 1e-9),
            "median_points": float(np.median(pts)) if len(pts) else float("nan"),
            "first_touch_in": first_touch_in, "not_found": int(sum(p < 0 for p in points))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("stores", nargs="+", help="episode stores of `trantac collect --task T`")
    args = ap.parse_args()
    for path in args.stores:
        s = search_stats(path)
        print(f"{path}: {s['episodes']} demonstrations, {100 * s['search_share']:.0f} % of their time from the "
              f"first touch to the opening, median grid point {s['median_points']:.0f}, in at the first touch "
              f"{s['first_touch_in']}, opening never found {s['not_found']}")


if __name__ == "__main__":
    main()
