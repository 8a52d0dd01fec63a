"""Can a policy read the demonstrator's next touch point off what it observes?

The insertion demonstrator searches for the opening point by point around its first
touch (trantac.demonstrators.touch_search). A policy imitates that only if the next point
follows from what it sees. This takes each demonstration's touch points (the places the
hand pressed on the board, from the recorded TCP alone) and asks, leaving one
demonstration out at a time, whether the hop of the nearest touch point of the other
demonstrations, found by a given feature, predicts this hop to within a quarter pitch:

  world xy      the hand's world x, y (what PolicyConfig.absolute_xy shows);
  anchor        its offset from the first touch (PolicyConfig.search_anchor).

    .venv/bin/python experiments/exp1_search_markov.py STORE.zarr [STORE.zarr ...]

A store recorded with `trantac collect --search-side 1` walks every ring from the same
side; one recorded without draws the side per demonstration. A few seconds per store.
"""

from __future__ import annotations

import argparse

import numpy as np

PRESSED_M = 0.1e-3  # m: within this of the first touch's height the hand is on the board
MATCH_M = 0.15e-3  # m: a predicted hop within this of the true one (a quarter of the 0.6 mm pitch)


def touch_points(pos: np.ndarray, t: np.ndarray, events: list[dict]) -> np.ndarray:
    """(K, 2) world xy of each press on the board, from the first touch to the opening."""
    t0 = next(e["t"] for e in events if e["name"] == "touch")
    found = [e["t"] for e in events if e["name"] == "opening_found"]
    t1 = found[0] if found else float(t[-1])
    k0 = int(np.searchsorted(t, t0))
    z_touch = float(pos[k0, 2])
    window = (t >= t0) & (t <= t1)
    pressed = window & (pos[:, 2] < z_touch + PRESSED_M)
    points, run = [], []
    for k in range(len(t)):
        if pressed[k]:
            run.append(pos[k, :2])
        elif run:
            points.append(np.mean(run, axis=0))
            run = []
    if run:
        points.append(np.mean(run, axis=0))
    # presses at one place split by a small lift are one touch point
    merged = [points[0]] if points else []
    for p in points[1:]:
        if np.linalg.norm(p - merged[-1]) > 0.2e-3:
            merged.append(p)
    return np.array(merged).reshape(-1, 2)


def hops(path: str) -> list[dict]:
    """Per demonstration: its touch points' features and hops."""
    from trantac.data.reader import EpisodeReader

    reader = EpisodeReader(path)
    out = []
    for index in reader.indices:
        ep = reader.load(index, images=False)
        if not any(e["name"] == "touch" for e in ep.events):
            continue
        pts = touch_points(ep.frames["ee_pos"], ep.frames["t"], ep.events)
        if len(pts) < 2:
            continue
        out.append({"world": pts[:-1], "anchor": pts[:-1] - pts[0], "hop": np.diff(pts, axis=0)})
    return out


def predicted_share(episodes: list[dict], feature: str) -> tuple[float, int]:
    """Share of hops the nearest other demonstration's touch point (by `feature`) predicts."""
    hits = total = 0
    for i, ep in enumerate(episodes):
        others = [e for j, e in enumerate(episodes) if j != i]
        if not others:
            continue
        feats = np.concatenate([e[feature] for e in others])
        their = np.concatenate([e["hop"] for e in others])
        for f, hop in zip(ep[feature], ep["hop"]):
            nearest = int(np.argmin(np.linalg.norm(feats - f, axis=1)))
            hits += bool(np.linalg.norm(their[nearest] - hop) < MATCH_M)
            total += 1
    return (hits / total if total else float("nan")), total


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("stores", nargs="+")
    args = ap.parse_args()
    print(f"{'store':40s} {'hops':>5s} {'world xy':>9s} {'anchor':>7s}")
    for path in args.stores:
        eps = hops(path)
        world, n = predicted_share(eps, "world")
        anchor, _ = predicted_share(eps, "anchor")
        print(f"{path:40s} {n:5d} {world:9.1%} {anchor:7.1%}")


if __name__ == "__main__":
    main()
