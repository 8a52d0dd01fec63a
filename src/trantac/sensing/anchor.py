"""The search anchor (PolicyConfig.search_anchor): where the hand first came down over the
fixture, and its offset from there since, as a policy's condition.

A touch search that is laid out around the first touch (the Experiment 1 demonstrator's
grid, walked ring by ring outwards) picks its next point by the hand's offset from that
touch. The board's place is drawn per episode, so the latest world xy does not say where
the first touch was, and the camera sees nothing of it once the part covers the port.
The anchor is computed from the end-effector pose alone, by the same rule in training
(WindowDataset, over a recorded episode) and at run time (PolicyRunner, frame by frame):

  the anchor is the hand's x, y at the first frame at which the TCP is below `z` and
  within `radius` of (x, y) laterally (the spec (x, y, z, radius), base frame);
  the feature is (dx, dy, 1) with the offset in millimetres from then on, (0, 0, 0) before.

With z a little above the touch height the descent onto the board crosses it straight
above the first touch, so the anchor falls within micrometres of it. The lateral gate
keeps the grasp, which goes lower beside the board, from setting it.
"""

from __future__ import annotations

import numpy as np

ANCHOR_SCALE = 1e-3  # m per unit of the feature: offsets of a few mm come out of order 1
FEATURE_DIM = 3  # dx, dy, set


def check_spec(spec) -> tuple[float, float, float, float]:
    """A search anchor spec as a tuple of floats; ValueError where it is not one."""
    if spec is None or len(spec) != 4 or not float(spec[3]) > 0:
        raise ValueError(f"a search anchor is (x, y, z, radius) with radius > 0, got {spec}")
    return tuple(float(v) for v in spec)


def over_fixture(pos: np.ndarray, spec) -> np.ndarray:
    """(..., 3) TCP positions -> (...) bool: below the anchor height, within its radius."""
    x, y, z, r = check_spec(spec)
    pos = np.asarray(pos, dtype=np.float64)
    return (pos[..., 2] < z) & (np.hypot(pos[..., 0] - x, pos[..., 1] - y) <= r)


def anchor_feature(pos_xy: np.ndarray, anchor_xy: np.ndarray | None) -> np.ndarray:
    """(2,) hand x, y and the anchor's (None: not set yet) -> (3,) float32 feature."""
    if anchor_xy is None:
        return np.zeros(FEATURE_DIM, np.float32)
    d = (np.asarray(pos_xy, np.float64)[:2] - anchor_xy) / ANCHOR_SCALE
    return np.array([d[0], d[1], 1.0], np.float32)


def anchor_features(pos: np.ndarray, spec) -> np.ndarray:
    """(T, 3) TCP positions of one episode -> (T, 3) float32: each frame's feature, the
    anchor taken at the first frame over the fixture (causal: a frame sees no later one)."""
    pos = np.asarray(pos, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise ValueError(f"need (T, 3) positions, got {pos.shape}")
    tracker = AnchorTracker(spec)  # the runner's rule, frame by frame: one definition of the feature
    return np.stack([tracker.update(p) for p in pos]) if len(pos) else np.zeros((0, FEATURE_DIM), np.float32)


class AnchorTracker:
    """The run-time twin of anchor_features: feed one TCP position per frame."""

    def __init__(self, spec):
        self.spec = check_spec(spec)
        self.anchor_xy: np.ndarray | None = None

    def reset(self) -> None:
        self.anchor_xy = None

    def update(self, pos: np.ndarray) -> np.ndarray:
        """(3,) this frame's TCP position -> (3,) float32 feature."""
        pos = np.asarray(pos, np.float64)
        if self.anchor_xy is None and bool(over_fixture(pos, self.spec)):
            self.anchor_xy = pos[:2].copy()
        return anchor_feature(pos[:2], self.anchor_xy)


__all__ = ["ANCHOR_SCALE", "AnchorTracker", "FEATURE_DIM", "anchor_feature", "anchor_features", "check_spec",
           "over_fixture"]
