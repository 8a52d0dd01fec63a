"""Open-loop check of a policy on recorded demonstrations: `trantac eval offline`.

Each episode's recorded observations go through the policy frame by frame, as the
runtime feeds them (every 24 Hz frame observed, the runner's queues and tare reset at the
episode start), and every frame's chunk is compared with what the demonstration did next.
No simulation runs, so it takes seconds per episode; it tells whether the network has
learned the demonstrations at all before a closed-loop evaluation is spent on it.

What it reports, per episode and over all of them:
- `position_error_mm`: the chunk's first target against the demonstration's (median, p90);
- `chunk_end_error_mm`: its last target (Ta frames ahead, 2/3 s at the cpu preset) against
  where the demonstration was sent then: whether it plans the way the demonstration went;
- `rotation_error_deg`: the angle between the chunk's first orientation and the
  demonstration's (a hand turned against a held part loads it in torsion);
- `early_close`: the share of frames more than `lead` frames before the demonstration
  closes the gripper on which the policy's chunk would close it (the mean commanded
  opening of its first `lead` rows below half the demonstration's open width: what
  the ensembling mixes). A policy that closes early in closed loop does it here first;
- `early_open`: the same for opening while the demonstration holds.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class OfflineEpisode:
    index: int
    position_error_mm: np.ndarray  # (T,) chunk row 0 against the demonstrated target
    chunk_end_error_mm: np.ndarray  # (T,) the chunk's last row against the demonstrated target then
    rotation_error_deg: np.ndarray  # (T,) chunk row 0's orientation against the demonstrated one
    gripper_demo: np.ndarray  # (T,) m, the demonstrated command
    gripper_policy: np.ndarray  # (T,) m, the mean of the chunk's first `lead` rows
    z_demo: np.ndarray  # (T,) m
    z_policy: np.ndarray  # (T,) m, chunk row 0
    early_close: tuple[int, int]  # (frames closing early, frames eligible)
    early_open: tuple[int, int]

    @property
    def frames(self) -> int:
        return len(self.position_error_mm)


def _early(commanded: np.ndarray, demo: np.ndarray, lead: int, closing: bool) -> tuple[int, int]:
    """Frames whose demonstration keeps the gripper as it is for the next `lead` frames
    (open while `closing` is checked, closed otherwise) on which the policy's command
    crosses half the open width."""
    open_w = float(demo.max())
    if open_w - float(demo.min()) < 1e-3:  # the gripper never moves: nothing to check
        return 0, 0
    half = 0.5 * (open_w + float(demo.min()))
    is_open = demo > half
    n = len(demo)
    steady = np.array([bool(np.all(is_open[k:k + lead + 1] == closing)) for k in range(n - lead)]
                      + [False] * min(lead, n))
    wrong = (commanded < half) if closing else (commanded > half)
    return int(np.sum(steady & wrong)), int(np.sum(steady))


def _angle_deg(a6: np.ndarray, b6: np.ndarray) -> float:
    """The angle (deg) between two orientations given as 6D rotations."""
    from trantac.geometry import rot6d_to_mat

    r = rot6d_to_mat(np.asarray(a6, dtype=np.float64)).T @ rot6d_to_mat(np.asarray(b6, dtype=np.float64))
    return float(np.degrees(np.arccos(np.clip(0.5 * (np.trace(r) - 1.0), -1.0, 1.0))))


def replay_episodes(runner, dataset, lead: int = 8, progress: bool = False) -> list[OfflineEpisode]:
    """runner: a trantac.policy.PolicyRunner; dataset: a WindowDataset built for its config."""
    from tqdm import tqdm

    if not 1 <= lead <= runner.config.action_horizon:
        raise ValueError(f"lead must be in [1, {runner.config.action_horizon}], got {lead}")
    out = []
    for lo, hi in tqdm(dataset.episode_ranges(), desc="offline", unit="ep", disable=not progress):
        runner.reset()
        err, end, rot, gd, gp, zd, zp = [], [], [], [], [], [], []
        index = None
        for i in range(lo, hi):
            s = dataset[i]
            index = int(s["episode_index"]) if index is None else index
            runner.observe({k: s[k][-1] for k in runner.keys})
            chunk = runner.predict_chunk()
            err.append(1e3 * float(np.linalg.norm(chunk[0, :3] - s["action"][0, :3])))
            end.append(1e3 * float(np.linalg.norm(chunk[-1, :3] - s["action"][-1, :3])))
            rot.append(_angle_deg(chunk[0, 3:9], s["action"][0, 3:9]))
            gd.append(float(s["action"][0, 9]))
            gp.append(float(chunk[:lead, 9].mean()))
            zd.append(float(s["action"][0, 2]))
            zp.append(float(chunk[0, 2]))
        gd_a, gp_a = np.array(gd), np.array(gp)
        out.append(OfflineEpisode(index, np.array(err), np.array(end), np.array(rot), gd_a, gp_a, np.array(zd),
                                  np.array(zp),
                                  _early(gp_a, gd_a, lead, True), _early(gp_a, gd_a, lead, False)))
    return out


def summarize(episodes: list[OfflineEpisode]) -> dict:
    err = np.concatenate([e.position_error_mm for e in episodes])
    end = np.concatenate([e.chunk_end_error_mm for e in episodes])
    rot = np.concatenate([e.rotation_error_deg for e in episodes])
    close = np.sum([e.early_close for e in episodes], axis=0)
    open_ = np.sum([e.early_open for e in episodes], axis=0)
    share = lambda k: None if k[1] == 0 else round(float(k[0] / k[1]), 4)  # noqa: E731
    return {"episodes": len(episodes), "frames": int(len(err)),
            "position_error_mm": {"median": round(float(np.median(err)), 3),
                                  "p90": round(float(np.percentile(err, 90)), 3)},
            "chunk_end_error_mm": {"median": round(float(np.median(end)), 3),
                                   "p90": round(float(np.percentile(end, 90)), 3)},
            "rotation_error_deg": {"median": round(float(np.median(rot)), 3),
                                   "p90": round(float(np.percentile(rot, 90)), 3),
                                   "max": round(float(np.max(rot)), 3)},
            "early_close": {"frames": int(close[0]), "of": int(close[1]), "share": share(close)},
            "early_open": {"frames": int(open_[0]), "of": int(open_[1]), "share": share(open_)}}


def plot_episode(ep: OfflineEpisode, path: str | Path, frame_hz: float = 24.0) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.arange(ep.frames) / frame_hz
    fig, ax = plt.subplots(3, 1, figsize=(8, 6.5), sharex=True)
    ax[0].plot(t, 1e3 * ep.z_demo, label="demonstration")
    ax[0].plot(t, 1e3 * ep.z_policy, label="policy, chunk row 0", alpha=0.8)
    ax[0].set_ylabel("target z (mm)")
    ax[0].legend(loc="best", fontsize=8)
    ax[1].plot(t, 1e3 * ep.gripper_demo, label="demonstration")
    ax[1].plot(t, 1e3 * ep.gripper_policy, label="policy, mean of the first rows", alpha=0.8)
    ax[1].set_ylabel("gripper (mm)")
    ax[1].legend(loc="best", fontsize=8)
    ax[2].plot(t, ep.position_error_mm, label="chunk row 0")
    ax[2].plot(t, ep.chunk_end_error_mm, label="chunk end", alpha=0.7)
    ax[2].set_ylabel("|policy - demo| (mm)")
    ax[2].legend(loc="best", fontsize=8)
    ax[2].set_xlabel("time (s)")
    fig.suptitle(f"episode {ep.index}: the policy on the recorded observations (open loop)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
