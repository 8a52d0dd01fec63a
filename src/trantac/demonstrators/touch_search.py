"""Where the Experiment 1 demonstrator touches the board next, while it looks for the
opening by feel: the bookkeeping of its search, apart from how it moves and what it feels
(demonstrators/insertion.py).

The plan is a queue of touch points (world x, y, and a turn off the carry heading). It
starts as a square grid around the first touch, visited ring by ring outwards. A touch
that dips (a corner over the opening) puts that point turned by +-`yaw_wiggle` and the
eight points half a pitch around it next in the queue. When the queue runs out the whole
disc is gone over once more on the grid shifted by half a pitch, whose points are the
centres of the first grid's cells.

The random pattern (`TouchSearch.random`) draws every point afresh, uniformly over the disc
around the first touch, with no second pass: where the next touch lands then depends on
where the opening is seen and on nothing the hand did before, so a policy that observes
only the last frames can draw its touches from the same distribution. A grid's next point
depends on the points already visited, which two frames do not show (docs/findings.md,
"Experiment 1 policies").
"""

from __future__ import annotations

import numpy as np

SEARCH_PATTERNS = ("grid", "random")  # TouchSearch() and TouchSearch.random; InsertionDemoConfig.search_pattern
MAX_REFINES = 4  # dips felt around per search
RANDOM_POINTS = 400  # a random search's draws: more touches than fit in the demonstrator's 40 s


def peck_points(pitch: float, radius: float, first_sign: float, stagger: bool = False) -> np.ndarray:
    """(N, 2) touch points of a square grid of `pitch` within `radius` of the origin,
    nearest first: ring by ring of distance (the estimate's error has no preferred
    direction), each ring walked round from the side `first_sign`. Every point of the
    disc is within pitch/2 of one, per axis. `stagger` shifts the grid by half a pitch on
    both axes: its points are the centres of the first grid's cells."""
    k = int(np.ceil(radius / pitch))
    ij = np.array([(i, j) for i in range(-k - 1, k + 2) for j in range(-k - 1, k + 2)], dtype=float)
    xy = (ij + (0.5 if stagger else 0.0)) * pitch
    r = np.linalg.norm(xy, axis=1)
    keep = r <= radius + pitch / 2
    xy, r = xy[keep], r[keep]
    angle = np.mod(first_sign * np.arctan2(xy[:, 1], xy[:, 0]), 2 * np.pi)
    order = np.lexsort((angle, np.round(r / pitch)))
    return xy[order]


class TouchSearch:
    """The queue of touch points around a first touch at `origin_xy` (world), on a grid
    laid along the hole's axes `axes` (the (2, 2) top-left of its rotation)."""

    def __init__(self, origin_xy: np.ndarray, axes: np.ndarray, pitch: float, radius: float,
                 first_sign: float, yaw_wiggle: float, offsets: np.ndarray | None = None):
        """offsets: (N, 2) the touch points in the hole's axes, from the first touch; None:
        the grid (`peck_points`), with its staggered second pass to come."""
        self.origin, self.axes = np.asarray(origin_xy, float), np.asarray(axes, float)
        self.pitch, self.radius, self.first_sign, self.yaw_wiggle = pitch, radius, first_sign, yaw_wiggle
        self.second_pass_left = offsets is None  # the staggered grid, queued once the first runs out
        if offsets is None:
            pts = peck_points(pitch, radius, first_sign)
            offsets = pts[np.any(pts != 0, axis=1)]  # not the first touch itself
        self.points = self._on_board(np.asarray(offsets, float))
        self.index = 0  # the point being touched
        self.refines = 0

    @classmethod
    def random(cls, origin_xy: np.ndarray, axes: np.ndarray, pitch: float, radius: float, yaw_wiggle: float,
               rng: np.random.Generator, n: int = RANDOM_POINTS) -> TouchSearch:
        """A search whose `n` points are drawn independently and uniformly over the disc of
        `radius` around the first touch (module doc); the refinements at a dip are as the
        grid's. It has no second pass: once its points run out it is exhausted."""
        r = radius * np.sqrt(rng.uniform(0.0, 1.0, n))  # uniform over the disc's area
        a = rng.uniform(0.0, 2 * np.pi, n)
        return cls(origin_xy, axes, pitch, radius, 1.0, yaw_wiggle, offsets=np.column_stack([r * np.cos(a), r * np.sin(a)]))

    def _on_board(self, pts: np.ndarray, dyaw: float = 0.0) -> np.ndarray:
        """(N, 3): world xy of offsets given in the hole's axes, and the turn to touch them with."""
        return np.column_stack([self.origin + pts @ self.axes.T, np.full(len(pts), dyaw)])

    @property
    def current(self) -> np.ndarray:
        """(x, y, dyaw) of the point being touched."""
        return self.points[self.index]

    def advance(self) -> None:
        self.index += 1

    @property
    def exhausted(self) -> bool:
        """Whether every queued point has been touched."""
        return self.index >= len(self.points)

    def queue_staggered(self) -> None:
        """Queue the grid shifted by half a pitch (once: the second pass over the disc)."""
        if not self.second_pass_left:
            raise RuntimeError("the staggered grid is queued once per search, and only after a grid")
        pts = peck_points(self.pitch, self.radius, -self.first_sign, stagger=True)
        self.points = np.vstack([self.points, self._on_board(pts)])
        self.second_pass_left = False

    def refine_around_current(self) -> int:
        """A dip at the current point: queue it turned by +-yaw_wiggle (sight's heading is
        off by a few tenths of a degree, which a two-prong peg or a long one cannot take),
        then the eight points half a pitch around it (axes first), skipping any near a point
        already touched. Returns how many were queued (0 once MAX_REFINES dips were)."""
        if self.refines >= MAX_REFINES:
            return 0
        point, h, w = self.current, 0.5 * self.pitch, self.yaw_wiggle
        touched = self.points[: self.index + 1]
        ring = np.array([(h, 0), (-h, 0), (0, h), (0, -h), (h, h), (-h, h), (h, -h), (-h, -h)])
        near = [np.array([*xy, 0.0]) for xy in point[:2] + ring @ self.axes.T
                if np.min(np.linalg.norm(touched[:, :2] - xy, axis=1)) > 0.5 * h]
        turned = [np.array([point[0], point[1], point[2] + d]) for d in (w, -w)] if point[2] == 0 and w > 0 else []
        new = turned + near
        if new:
            self.refines += 1
            self.points = np.vstack([touched, new, self.points[self.index + 1:]])
        return len(new)


__all__ = ["MAX_REFINES", "SEARCH_PATTERNS", "TouchSearch", "peck_points"]
