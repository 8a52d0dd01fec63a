"""Crash-safe episode writer: a zarr v3 store of demonstrations, one group per episode.

On-disk layout (format "trantac.episodes", version 1)::

    STORE/                            zarr v3 root group, attrs {"format", "format_version"}
      .lock                           flock'ed by the one writer that has the store open
      .staging/ep_000007.<pid>/       the episode being written (invisible to readers)
      episodes/                       zarr group
        ep_000000/                    one committed episode (a zarr group), attrs:
          episode:   {task, object, delta_mm, direction, seed, success, software_version,
                      imu_scale: {left: [6], right: [6]} (SI per count), imu_rate_hz,
                      frame_rate_hz, source, ...}
          events:    [{t, name, ...}]   e.g. contact detected, edge left, inner wall
          lengths:   {array path: rows}
          checksums: {array path: crc32 of the rows' C-order bytes}
          imu/left/t_ns       (N,)   int64 ns, one per sample (never implied by index)
          imu/left/counts     (N, 6) int16 raw chip counts (ax, ay, az, gx, gy, gz)
          imu/right/t_ns, imu/right/counts    the same for the right tip (own length M)
          frames/t            (T,)   float64 s, the 24 Hz frame times
          frames/image        (T, H, W, 3) uint8 wrist camera (optional)
          frames/ee_pos       (T, 3) float64 m, measured, world frame
          frames/ee_quat      (T, 4) float64 (w, x, y, z)
          frames/wrench       (T, 6) float32 N, N m, gripper frame
          frames/gripper      (T,)   float32 m, measured width
          frames/action       (T, 10) float32 target pos (3) + rot6d (6) + width (1),
                                     commanded right after observing frame k
          frames/action_t     (T,)   float64 s, when that target was commanded

All times are on one monotonic clock per recording.

Crash safety: an episode is built in `.staging/` and becomes visible by one atomic
`rename(2)` into `episodes/` after its data, attributes and checksums are written (and,
by default, fsync'ed). A process killed at any moment therefore leaves every earlier
episode intact and at most one staging directory, which the next writer deletes before
appending after the committed episodes. Chunks are written once, when full (or at
commit), so a long episode never rewrites data and never needs to fit in memory.

IMU sample times are stored as integer nanoseconds (the API takes and returns float64
seconds; 1 ns is far below the 0.28 ms sample period), delta-encoded, so a 3500 Hz time
column costs ~0.7 KB/s instead of 28 KB/s. IMU counts: zstd level 3 after a transpose to
channel-major order (measured in docs/data.md against blosc shuffle and bit-shuffle).
"""

from __future__ import annotations

import errno
import fcntl
import os
import shutil
import subprocess
import warnings
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from trantac.data import layout as L


def software_version() -> str:
    """trantac's version plus the git commit of the source tree, when there is one."""
    from trantac import __version__

    try:
        rev = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            cwd=Path(__file__).parent, capture_output=True, text=True, timeout=5,
        )
        sha = rev.stdout.strip() if rev.returncode == 0 else ""
    except (OSError, subprocess.SubprocessError):
        sha = ""
    return f"{__version__}+g{sha}" if sha else __version__


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    return x


def _codecs(key: str, ndim: int, level: int) -> dict:
    from zarr.codecs import TransposeCodec, ZstdCodec
    from zarr.codecs.numcodecs import Delta

    filters: list = []
    if key.endswith("/t_ns"):
        with warnings.catch_warnings():  # numcodecs' delta: zarr-python reads it (layout.py)
            warnings.simplefilter("ignore")
            filters = [Delta(dtype="<i8")]
    elif ndim == 2:
        filters = [TransposeCodec(order=(1, 0))]
    return {"filters": filters, "compressors": [ZstdCodec(level=level)]}


def _fsync_tree(root: Path) -> None:
    for dirpath, _dirs, files in os.walk(root):
        for name in files:
            fd = os.open(os.path.join(dirpath, name), os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        fsync_dir(Path(dirpath))


def fsync_dir(path: Path) -> None:
    """Make a rename or a new entry in `path` durable (the directory's own fsync)."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class StoreLockedError(RuntimeError):
    """Another process has the store open for writing."""


@dataclass
class _Column:
    """Buffered appends to one zarr array, flushed in whole chunks."""

    array: Any
    spec: L.ArraySpec
    blocks: list = field(default_factory=list)
    buffered: int = 0
    written: int = 0
    crc: int = 0

    def add(self, rows: np.ndarray) -> None:
        rows = np.ascontiguousarray(rows, dtype=self.spec.dtype)
        self.crc = zlib.crc32(rows.tobytes(), self.crc)
        self.blocks.append(rows)
        self.buffered += len(rows)
        if self.buffered >= self.spec.chunk_rows:
            self.flush(whole_chunks_only=True)

    def flush(self, whole_chunks_only: bool = False) -> None:
        if not self.buffered:
            return
        data = np.concatenate(self.blocks) if len(self.blocks) > 1 else self.blocks[0]
        n = (len(data) // self.spec.chunk_rows) * self.spec.chunk_rows if whole_chunks_only else len(data)
        if n:
            self.array.append(data[:n])
            self.written += n
        rest = data[n:]
        self.blocks = [rest] if len(rest) else []
        self.buffered = len(rest)

    @property
    def rows(self) -> int:
        return self.written + self.buffered


class EpisodeStore:
    """A store opened for appending episodes; exactly one writer at a time (flock).

    >>> with EpisodeStore("demos.zarr") as store:
    ...     with store.episode(meta) as ep:   # committed on clean exit, dropped on error
    ...         ep.add_imu("left", t, counts); ep.add_frame(t_frame, ...)
    ...         ep.meta["success"] = True
    """

    def __init__(self, path: str | os.PathLike, *, fsync: bool = True, zstd_level: int = 3):
        import zarr

        self.path = Path(path)
        self.fsync = fsync
        self.zstd_level = zstd_level
        self.path.mkdir(parents=True, exist_ok=True)
        self._lock_fd = os.open(self.path / L.LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self._lock_fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            os.close(self._lock_fd)
            if exc.errno in (errno.EAGAIN, errno.EACCES):
                raise StoreLockedError(f"{self.path} is open for writing by another process") from exc
            raise
        root = zarr.open_group(self.path, mode="a")
        fmt = root.attrs.get("format")
        if fmt is None:
            root.attrs.update({"format": L.FORMAT, "format_version": L.FORMAT_VERSION})
        elif fmt != L.FORMAT:
            self.close()
            raise ValueError(f"{self.path} is not a trantac episode store (format={fmt!r})")
        if L.EPISODES_DIR not in root:
            root.create_group(L.EPISODES_DIR)
        # Whatever is in staging belonged to a writer that died: it was never committed.
        staging = self.path / L.STAGING_DIR
        self.discarded = sorted(p.name for p in staging.iterdir()) if staging.exists() else []
        shutil.rmtree(staging, ignore_errors=True)
        staging.mkdir()
        self._open_episode: EpisodeWriter | None = None

    def committed(self) -> list[int]:
        """Indices of the committed episodes, ascending."""
        out = []
        for p in (self.path / L.EPISODES_DIR).iterdir():
            m = L.EPISODE_RE.match(p.name)
            if m and p.is_dir():
                out.append(int(m.group(1)))
        return sorted(out)

    def episode(self, meta: dict, image_shape: tuple[int, int] | None = None) -> "EpisodeWriter":
        """Start the next episode. `meta` needs `imu_scale` ({tip: (6,)} or one (6,))
        and the rest of layout.REQUIRED_META by commit time; `image_shape` (H, W) if
        frames carry images."""
        if self._open_episode is not None and not self._open_episode.closed:
            raise RuntimeError("an episode is already being written; commit or abort it first")
        ids = self.committed()
        self._open_episode = EpisodeWriter(self, ids[-1] + 1 if ids else 0, meta, image_shape)
        return self._open_episode

    def close(self) -> None:
        if self._open_episode is not None and not self._open_episode.closed:
            self._open_episode.abort()
        if self._lock_fd >= 0:
            fcntl.flock(self._lock_fd, fcntl.LOCK_UN)
            os.close(self._lock_fd)
            self._lock_fd = -1

    def __enter__(self) -> "EpisodeStore":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class EpisodeWriter:
    """One episode being recorded into the store's staging area (see module docstring)."""

    def __init__(self, store: EpisodeStore, index: int, meta: dict, image_shape: tuple[int, int] | None):
        import zarr

        self.store = store
        self.index = index
        self.meta = dict(meta)
        scale = self.meta.get("imu_scale")
        if scale is None:
            raise ValueError("meta['imu_scale'] is required: the SI value of one count per channel")
        if not isinstance(scale, dict):
            scale = {tip: scale for tip in L.TIPS}
        for tip in L.TIPS:
            if np.asarray(scale[tip], dtype=float).shape != (6,):
                raise ValueError(f"imu_scale[{tip!r}] must have 6 entries")
        self.meta["imu_scale"] = {tip: np.asarray(scale[tip], dtype=float).tolist() for tip in L.TIPS}
        self.meta.setdefault("software_version", software_version())
        self.events: list[dict] = []
        self.closed = False
        self.dir = store.path / L.STAGING_DIR / f"{L.episode_name(index)}.{os.getpid()}"
        self.group = zarr.open_group(self.dir, mode="w")
        specs = dict(L.ARRAYS)
        if image_shape is not None:
            specs[L.IMAGE_KEY] = L.image_spec(*image_shape)
        self.columns: dict[str, _Column] = {}
        for key, spec in specs.items():
            arr = self.group.create_array(
                key, shape=(0, *spec.row), dtype=spec.dtype, chunks=(spec.chunk_rows, *spec.row),
                **_codecs(key, 1 + len(spec.row), store.zstd_level),
            )
            self.columns[key] = _Column(arr, spec)
        self._last_t = {tip: np.iinfo(np.int64).min for tip in L.TIPS}
        self._last_frame_t = -np.inf

    # ---- recording -------------------------------------------------------------------
    def add_imu(self, tip: str, t: np.ndarray, counts: np.ndarray) -> None:
        """Append samples of one tip: t (n,) float64 s strictly increasing (stored at 1 ns
        resolution), counts (n, 6) int16."""
        if tip not in L.TIPS:
            raise ValueError(f"tip must be one of {L.TIPS}, got {tip!r}")
        t = np.rint(np.asarray(t, dtype=np.float64).reshape(-1) * 1e9).astype(np.int64)
        counts = np.asarray(counts)
        if counts.dtype != np.int16 or counts.shape != (len(t), 6):
            raise ValueError(f"counts must be ({len(t)}, 6) int16, got {counts.shape} {counts.dtype}")
        if len(t) == 0:
            return
        if t[0] <= self._last_t[tip] or np.any(np.diff(t) <= 0):
            raise ValueError(f"IMU timestamps of the {tip} tip must be strictly increasing")
        self._last_t[tip] = t[-1]
        self.columns[f"imu/{tip}/t_ns"].add(t)
        self.columns[f"imu/{tip}/counts"].add(counts)

    def add_imu_batch(self, batch: Any) -> None:
        """A simulator ImuBatch (t, left, right): both tips share the sample times."""
        self.add_imu("left", batch.t, batch.left)
        self.add_imu("right", batch.t, batch.right)

    def add_frame(self, t: float, *, ee_pos, ee_quat, wrench, gripper: float, action,
                  action_t: float | None = None, image: np.ndarray | None = None) -> None:
        """One 24 Hz frame with the action commanded right after observing it."""
        t = float(t)
        if not t > self._last_frame_t:
            raise ValueError(f"frame times must be strictly increasing ({t} after {self._last_frame_t})")
        has_image = L.IMAGE_KEY in self.columns
        if has_image != (image is not None):
            raise ValueError("image given for a store episode opened without image_shape, or missing")
        row = {
            "frames/t": t, "frames/ee_pos": ee_pos, "frames/ee_quat": ee_quat, "frames/wrench": wrench,
            "frames/gripper": gripper, "frames/action": action,
            "frames/action_t": t if action_t is None else float(action_t),
        }
        if has_image:
            row[L.IMAGE_KEY] = image
        checked = {}
        for key, value in row.items():
            spec = self.columns[key].spec
            v = np.asarray(value, dtype=spec.dtype)
            if v.shape != spec.row:
                raise ValueError(f"{key} must have shape {spec.row}, got {v.shape}")
            checked[key] = v[None]
        self._last_frame_t = t
        for key, v in checked.items():
            self.columns[key].add(v)

    def add_event(self, t: float, name: str, **info: Any) -> None:
        """A named moment (contact detected, edge left, ...), shown by `trantac data plot`."""
        self.events.append(_jsonable({"t": float(t), "name": name, **info}))

    def add_events(self, events) -> None:
        """Each {"t": s, "name": str, ...} of an agent's event list (`add_event` each)."""
        for e in events:
            e = dict(e)
            self.add_event(e.pop("t"), e.pop("name"), **e)

    @property
    def n_frames(self) -> int:
        return self.columns["frames/t"].rows

    # ---- ending ----------------------------------------------------------------------
    def commit(self, **meta: Any) -> int:
        """Flush, write attributes and checksums, then make the episode visible atomically."""
        if self.closed:
            raise RuntimeError("episode already closed")
        self.meta.update(meta)
        missing = [k for k in L.REQUIRED_META if k not in self.meta]
        if missing:
            raise ValueError(f"episode metadata lacks {missing}")
        if self.n_frames == 0:
            raise ValueError("an episode needs at least one frame")
        for col in self.columns.values():
            col.flush()
        self.group.attrs.update({
            "episode": _jsonable(self.meta),
            "events": self.events,
            "lengths": {k: c.rows for k, c in self.columns.items()},
            "checksums": {k: c.crc for k, c in self.columns.items()},
        })
        final = self.store.path / L.EPISODES_DIR / L.episode_name(self.index)
        if self.store.fsync:
            _fsync_tree(self.dir)
        os.rename(self.dir, final)  # the commit point
        if self.store.fsync:
            fsync_dir(final.parent)
        self.closed = True
        return self.index

    def abort(self) -> None:
        if not self.closed:
            shutil.rmtree(self.dir, ignore_errors=True)
            self.closed = True

    def __enter__(self) -> "EpisodeWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None:
            self.abort()
        elif not self.closed:
            self.commit()

