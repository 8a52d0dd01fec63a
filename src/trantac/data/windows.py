"""Training samples in the observation/action contract of DESIGN.md.

Axis letters: To observation steps, Ta action steps, W IMU window, H, W image, C channels.

A sample is anchored at frame k of an episode: observation frames (k-To+1 .. k), clamped
at the episode start (the first frame repeats), and actions k .. k+Ta-1, padded at the
episode end by repeating the last with `action_is_pad` True. For each observation frame
the IMU window is the W most recent samples of each tip with timestamp <= the frame's
timestamp, found by `np.searchsorted` on the per-sample timestamps: never by index, so a
dropped or late sample moves the window in time as it should. Windows that span a gap,
lack history (padded by repeating the earliest sample) or end long before their frame
(a stalled stream) are counted in `report()`.

Decoded arrays are cached per episode in memory (SI float32 IMU, uint8 images in C, H, W
order), so `__getitem__` is slicing and gathering only.
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass, field

import numpy as np

from trantac.data import layout as L
from trantac.data.reader import Episode, EpisodeReader
from trantac.geometry import pose_to_vec9
from trantac.sensing.anchor import anchor_features, check_spec
from trantac.sensing.motion import frames_per_window, pose_accelerations, remove_hand_motion
from trantac.sensing.timing import IMU_WINDOW

log = logging.getLogger(__name__)

IMU_KEYS = {tip: f"observation.imu.{tip}" for tip in L.TIPS}
IMAGE = "observation.image.wrist"
POSE = "observation.state.ee_pose"
WRENCH = "observation.state.wrench"
GRIPPER = "observation.state.gripper"
ACTION = "action"
WAYPOINT = "target.waypoint_pos"
ANCHOR = "observation.state.search_anchor"


@dataclass
class TipReport:
    """Timing health of one tip's IMU stream in one episode."""

    samples: int
    median_dt: float  # s
    jitter: float  # std(dt) / median(dt)
    gaps: int  # intervals longer than gap_factor x median dt
    missing_samples: int  # estimated from the gaps
    longest_gap_s: float
    windows_spanning_gap: int  # frames whose W-sample window contains a gap
    windows_short: int  # frames with fewer than W samples before them (start padded)
    windows_stale: int  # frames whose newest sample is older than gap_factor x median dt

    @property
    def clean(self) -> bool:
        return not (self.gaps or self.windows_short or self.windows_stale)


@dataclass
class _Cached:
    index: int
    frame_t: np.ndarray  # (T,)
    imu: dict[str, np.ndarray]  # tip -> (N, 6) float32 SI
    end: dict[str, np.ndarray]  # tip -> (T,) int: samples with t <= frame t
    pose: np.ndarray  # (T, 9) float32
    wrench: np.ndarray  # (T, 6) float32
    gripper: np.ndarray  # (T, 1) float32 measured opening, m
    action: np.ndarray  # (T, 10) float32
    image: np.ndarray | None  # (T, 3, H, W) uint8
    waypoint: np.ndarray  # (T, 3) float32 world position (see waypoint_positions)
    hand_acc: np.ndarray | None = None  # (T, 3) gripper frame, m/s^2 (imu_motion_removal)
    anchor: np.ndarray | None = None  # (T, 3) offset from the search anchor (search_anchor)
    report: dict[str, TipReport] = field(default_factory=dict)


def closed_commands(gripper_command: np.ndarray) -> np.ndarray:
    """(T,) gripper width commands -> (T,) bool: the frames that command "closed", split at
    the midpoint of the episode's range (all False where the command never changes)."""
    cmd = np.asarray(gripper_command, dtype=np.float64).reshape(-1)
    if len(cmd) == 0 or cmd.max() - cmd.min() <= 1e-4:
        return np.zeros(len(cmd), bool)
    return cmd < 0.5 * (cmd.min() + cmd.max())


def waypoint_positions(ee_pos: np.ndarray, gripper_command: np.ndarray) -> np.ndarray:
    """(T, 3) for each frame the hand's position at the demonstration's next waypoint: the
    next frame whose gripper command changes between open and closed (the grasp, a
    release), or after the last such change the episode's last frame (the insertion).

    Open and closed as closed_commands splits them; an episode whose command never changes
    has its last frame as the only waypoint. These are the labels of
    the auxiliary waypoint loss (PolicyConfig.waypoint_aux_weight): they come from the
    demonstration itself, as a recorded teleoperation has them too, not from the
    simulator's ground truth."""
    pos = np.asarray(ee_pos, dtype=np.float64)
    cmd = np.asarray(gripper_command, dtype=np.float64).reshape(-1)
    if len(pos) != len(cmd) or pos.ndim != 2 or pos.shape[1] != 3:
        raise ValueError(f"need (T, 3) positions and (T,) commands, got {pos.shape} and {cmd.shape}")
    T = len(cmd)
    if T == 0:
        return np.zeros((0, 3), np.float32)
    closed = closed_commands(cmd)
    events = np.flatnonzero(closed[1:] != closed[:-1]) + 1  # the first frame of each new command
    marks = np.append(events, T - 1)
    nxt = marks[np.searchsorted(marks, np.arange(T))]  # the first waypoint at or after each frame
    return pos[nxt].astype(np.float32)


def imu_window_ends(sample_t: np.ndarray, frame_t: np.ndarray) -> np.ndarray:
    """(N,) sorted sample times, (T,) frame times -> (T,) number of samples at or before
    each frame time; the window of frame k is samples [end[k] - W, end[k])."""
    return np.searchsorted(sample_t, frame_t, side="right")


def tip_report(sample_t: np.ndarray, frame_t: np.ndarray, end: np.ndarray, window: int,
               gap_factor: float = 1.5, nominal_dt: float | None = None) -> TipReport:
    n = len(sample_t)
    dt = np.diff(sample_t)
    med = float(nominal_dt or (np.median(dt) if len(dt) else 0.0))
    if len(dt) and np.any(dt <= 0):
        raise ValueError("IMU timestamps are not strictly increasing")
    gap_at = np.flatnonzero(dt > gap_factor * med) if med > 0 else np.array([], int)
    missing = int(np.sum(np.rint(dt[gap_at] / med) - 1)) if len(gap_at) else 0
    # a window [e-W, e) spans the gap between samples g and g+1 when e-W <= g and g+1 < e
    spanning = 0
    if len(gap_at):
        lo = np.searchsorted(gap_at, end - window, side="left")
        hi = np.searchsorted(gap_at, end - 1, side="left")
        spanning = int(np.sum(hi > lo))
    newest = np.where(end > 0, sample_t[np.maximum(end - 1, 0)], -np.inf) if n else np.full(len(end), -np.inf)
    stale = int(np.sum(frame_t - newest > gap_factor * med)) if med > 0 else 0
    return TipReport(
        samples=n, median_dt=med, jitter=float(np.std(dt) / med) if med > 0 else 0.0,
        gaps=len(gap_at), missing_samples=missing,
        longest_gap_s=float(dt[gap_at].max()) if len(gap_at) else 0.0,
        windows_spanning_gap=spanning, windows_short=int(np.sum(end < window)), windows_stale=stale,
    )


class WindowDataset:
    """`ds[i] -> dict[str, np.ndarray]`:

    observation.imu.left / .right  (To, W, 6)   float32 SI (m/s^2, rad/s); with imu_tare,
                                                relative to the episode start
    observation.image.wrist        (To, 3, H, W) float32 [0, 1]  (if the store has images)
    observation.state.ee_pose      (To, 9)      float32 pos (m) + rot6d
    observation.state.wrench       (To, 6)      float32 N, N m
    observation.state.gripper      (To, 1)      float32 measured opening, m
    action                         (Ta, 10)     float32
    action_is_pad                  (Ta,)        bool
    target.waypoint_pos            (3,)         float32 world position (m) of the hand at
                                                the demonstration's next waypoint
                                                (waypoint_positions)
    observation.state.search_anchor (3,)        float32 the latest frame's offset (mm) from
                                                the search anchor, and whether it is set
                                                (only with search_anchor)
    episode_index, frame_index     ()           int64
    """

    def __init__(self, path: str | os.PathLike, obs_horizon: int = 2, action_horizon: int = 16,
                 imu_window: int = IMU_WINDOW, episodes: list[int] | None = None, images: bool = True,
                 gap_factor: float = 1.5, imu_tare: int = 0, imu_motion_removal: bool = False,
                 search_anchor: tuple[float, float, float, float] | None = None,
                 imu_from_anchor: bool = False):
        """Every frame of every episode starts one sample, episode by episode.
        imu_tare n > 0: zero each tip's IMU at the episode start, as the runtime does
        (trantac.policy.PolicyRunner, PolicyConfig.imu_tare): every sample minus the mean
        of the n newest samples at the first frame (the robot still, before it moves).
        imu_motion_removal: take the hand's own acceleration off the accelerometer
        channels, frame by frame, as PolicyRunner does (trantac.sensing.motion).
        search_anchor (x, y, z, radius): each sample also gets the latest frame's offset
        from the episode's search anchor (trantac.sensing.anchor), as PolicyRunner has it.
        imu_from_anchor: the IMU windows of frames before the anchor is set are zeros."""
        if obs_horizon < 1 or action_horizon < 1 or imu_window < 1:
            raise ValueError("obs_horizon, action_horizon and imu_window must be >= 1")
        if imu_tare < 0:
            raise ValueError("imu_tare must be >= 0")
        self.imu_tare = int(imu_tare)
        self.imu_motion_removal = bool(imu_motion_removal)
        self.search_anchor = None if search_anchor is None else check_spec(search_anchor)
        if imu_from_anchor and search_anchor is None:
            raise ValueError("imu_from_anchor needs a search_anchor")
        self.imu_from_anchor = bool(imu_from_anchor)
        if gap_factor <= 1.0:
            raise ValueError("gap_factor must exceed 1 (a gap is longer than the usual interval)")
        self.path, self.To, self.Ta, self.W = path, obs_horizon, action_horizon, imu_window
        self.gap_factor = gap_factor
        reader = EpisodeReader(path)
        ids = reader.indices if episodes is None else [int(e) for e in episodes]
        unknown = sorted(set(ids) - set(reader.indices))
        if unknown:
            raise KeyError(f"episodes {unknown} are not committed in {path}")
        if not ids:
            raise ValueError(f"no episodes to sample from in {path}")
        self.episodes = [self._cache(reader.load(i, images=images)) for i in ids]
        with_img = {e.image is not None for e in self.episodes}
        if len(with_img) > 1:
            raise ValueError("some episodes have images and some do not; pass images=False")
        self.has_images = with_img == {True}
        lengths = [len(e.frame_t) for e in self.episodes]
        self._ep_of = np.repeat(np.arange(len(self.episodes)), lengths)  # sample -> episode
        self._frame_of = np.concatenate([np.arange(n) for n in lengths])  # sample -> frame
        # Gaps and stale samples are faults; windows reaching back before the first sample
        # are expected whenever the window is longer than the recording's lead-in (the
        # cpu preset's 730-sample window at every episode start) and are padded.
        bad = {e.index for e in self.episodes for r in e.report.values() if r.gaps or r.windows_stale}
        if bad:
            log.warning("%s: IMU timing irregularities in %d episode(s); see report()", path, len(bad))
        short = sum(r.windows_short for e in self.episodes for r in e.report.values())
        if short:
            log.info("%s: %d tip-windows at episode starts padded with the earliest sample", path, short)

    @classmethod
    def for_policy(cls, path: str | os.PathLike, config, **kw) -> WindowDataset:
        """The samples a policy config (trantac.policy.PolicyConfig or alike) trains on:
        its horizons, IMU window and tare."""
        return cls(path, obs_horizon=config.obs_horizon, action_horizon=config.action_horizon,
                   imu_window=config.imu_window, imu_tare=getattr(config, "imu_tare", 0),
                   imu_motion_removal=getattr(config, "imu_motion_removal", False),
                   search_anchor=getattr(config, "search_anchor", None),
                   imu_from_anchor=getattr(config, "imu_from_anchor", False), **kw)

    def _cache(self, ep: Episode) -> _Cached:
        ft = ep.frames["t"]
        nominal = 1.0 / float(ep.meta["imu_rate_hz"]) if ep.meta.get("imu_rate_hz") else None
        imu, end, report = {}, {}, {}
        for tip in L.TIPS:
            t = ep.imu_t[tip]
            end[tip] = imu_window_ends(t, ft)
            report[tip] = tip_report(t, ft, end[tip], self.W, self.gap_factor, nominal)
            imu[tip] = ep.imu_si(tip)
            if self.imu_tare and len(imu[tip]):
                first = max(int(end[tip][0]), 1)  # samples up to the first frame (at least one)
                imu[tip] = imu[tip] - imu[tip][max(first - self.imu_tare, 0):first].mean(axis=0)
        img = ep.frames.get("image")
        if img is not None:
            img = np.ascontiguousarray(img.transpose(0, 3, 1, 2))
        pose = pose_to_vec9(ep.frames["ee_pos"], ep.frames["ee_quat"]).astype(np.float32)
        return _Cached(
            index=ep.index, frame_t=ft, imu=imu, end=end,
            pose=pose,
            wrench=ep.frames["wrench"].astype(np.float32),
            gripper=ep.frames["gripper"].astype(np.float32).reshape(-1, 1), action=ep.frames["action"].astype(np.float32),
            image=img, report=report,
            waypoint=waypoint_positions(ep.frames["ee_pos"], ep.frames["action"][:, -1]),
            hand_acc=pose_accelerations(pose) if self.imu_motion_removal else None,
            anchor=None if self.search_anchor is None else anchor_features(ep.frames["ee_pos"], self.search_anchor),
        )

    def __len__(self) -> int:
        return len(self._ep_of)

    def _imu_window(self, e: _Cached, tip: str, frames: np.ndarray) -> np.ndarray:
        """(To,) frame indices -> (To, W, 6): the W newest samples at each frame time."""
        x = e.imu[tip]
        if len(x) == 0:
            return np.zeros((len(frames), self.W, 6), np.float32)
        idx = e.end[tip][frames][:, None] + np.arange(-self.W, 0)[None, :]
        # too little history: repeat the earliest sample (a physical reading, unlike zeros)
        out = x[np.clip(idx, 0, None)]
        if e.hand_acc is not None:  # each window's frames, oldest first: (To, F, 3)
            back = np.arange(frames_per_window(self.W))[::-1]
            acc = e.hand_acc[np.clip(frames[:, None] - back[None, :], 0, None)]
            out = remove_hand_motion(out, acc, tip)
        if self.imu_from_anchor:  # the tips read nothing before the hand is over the fixture
            out = np.where(e.anchor[frames, 2][:, None, None] > 0, out, np.float32(0))
        return out

    def __getitem__(self, i: int) -> dict[str, np.ndarray]:
        if not -len(self) <= i < len(self):
            raise IndexError(f"sample {i} out of range ({len(self)})")
        e = self.episodes[self._ep_of[i]]
        k = int(self._frame_of[i])
        T = len(e.frame_t)
        frames = np.clip(np.arange(k - self.To + 1, k + 1), 0, None)
        steps = np.arange(k, k + self.Ta)
        out = {IMU_KEYS[tip]: self._imu_window(e, tip, frames) for tip in L.TIPS}
        if self.has_images:
            out[IMAGE] = e.image[frames].astype(np.float32) * np.float32(1 / 255)
        out[POSE] = e.pose[frames]
        out[WRENCH] = e.wrench[frames]
        out[GRIPPER] = e.gripper[frames]
        out[ACTION] = e.action[np.minimum(steps, T - 1)]
        out["action_is_pad"] = steps > T - 1
        out[WAYPOINT] = e.waypoint[k]
        if e.anchor is not None:
            out[ANCHOR] = e.anchor[k]
        out["episode_index"] = np.int64(e.index)
        out["frame_index"] = np.int64(k)
        return out

    def episode_ranges(self) -> list[tuple[int, int]]:
        """(first, end) sample index of each episode, in order: its samples are its frames."""
        ends = np.cumsum([len(e.frame_t) for e in self.episodes])
        return [(int(b - len(e.frame_t)), int(b)) for b, e in zip(ends, self.episodes)]

    @property
    def gripper_moves(self) -> bool:
        """Whether the demonstrations open or close the gripper (the measured opening spans
        more than 1 mm): where they do, the opening tells the task's phases apart and a
        policy should observe it (PolicyConfig.gripper_state)."""
        g = np.concatenate([e.gripper[:, 0] for e in self.episodes])
        return bool(len(g) and g.max() - g.min() > 1e-3)

    def report(self) -> dict[int, dict[str, TipReport]]:
        """Episode index -> tip -> IMU timing health."""
        return {e.index: dict(e.report) for e in self.episodes}

    def stats(self) -> dict[str, dict[str, np.ndarray]]:
        """{key: {"mean", "std", "min", "max"}} float32, over every stored frame / sample;
        shapes broadcast against the key's trailing dims: IMU (6,), image (3, 1, 1),
        ee_pose (9,), wrench (6,), gripper (1,), action (10,)."""
        cols = {
            **{IMU_KEYS[tip]: np.concatenate([e.imu[tip] for e in self.episodes]) for tip in L.TIPS},
            POSE: np.concatenate([e.pose for e in self.episodes]),
            WRENCH: np.concatenate([e.wrench for e in self.episodes]),
            GRIPPER: np.concatenate([e.gripper for e in self.episodes]),
            ACTION: np.concatenate([e.action for e in self.episodes]),
        }
        out = {k: _moments(v.astype(np.float64), axis=0) for k, v in cols.items()}
        if self.has_images:
            out[IMAGE] = _image_moments([e.image for e in self.episodes])
        return out


def _moments(x: np.ndarray, axis) -> dict[str, np.ndarray]:
    return {
        "mean": x.mean(axis=axis).astype(np.float32), "std": x.std(axis=axis).astype(np.float32),
        "min": x.min(axis=axis).astype(np.float32), "max": x.max(axis=axis).astype(np.float32),
    }


def _image_moments(images: list[np.ndarray]) -> dict[str, np.ndarray]:
    """Per channel, in [0, 1], over (T, 3, H, W) uint8 arrays without a float copy of all."""
    n = s = s2 = 0.0
    lo, hi = np.full(3, 255), np.zeros(3, int)
    for im in images:
        x = im.transpose(1, 0, 2, 3).reshape(3, -1)
        n += x.shape[1]
        s = s + x.sum(axis=1, dtype=np.float64)
        s2 = s2 + np.einsum("ij,ij->i", x.astype(np.float64), x.astype(np.float64))
        lo, hi = np.minimum(lo, x.min(axis=1)), np.maximum(hi, x.max(axis=1))
    mean = s / n
    std = np.sqrt(np.maximum(s2 / n - mean**2, 0.0))
    shape = (3, 1, 1)
    return {k: (v / 255.0).astype(np.float32).reshape(shape) for k, v in
            {"mean": mean, "std": std, "min": lo, "max": hi}.items()}
