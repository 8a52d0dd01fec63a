"""`trantac data info`: what a store holds and what it costs on disk."""

from __future__ import annotations

import os
from collections import Counter, defaultdict
from pathlib import Path

from trantac.data import layout as L
from trantac.data.reader import EpisodeReader

RAW_IMU_BYTES_PER_SAMPLE = 12  # 6 channels x int16: the paper's 42 KB/s per tip at 3500 Hz


def dir_bytes(path: Path) -> int:
    total = 0
    for dirpath, _d, files in os.walk(path):
        total += sum(os.path.getsize(os.path.join(dirpath, f)) for f in files)
    return total


def summarise(path: str | os.PathLike) -> dict:
    """Counts, durations, success and bytes per second of demonstration (from attributes
    and file sizes only: no array is decoded)."""
    reader = EpisodeReader(path)
    ep_root = Path(path) / L.EPISODES_DIR
    duration = 0.0
    frames = 0
    imu_samples = Counter()
    by_key: dict[tuple, list[bool]] = defaultdict(list)
    bytes_by = Counter()
    images = 0
    for i in reader.indices:
        a = reader.attrs(i)
        m, lengths = a["episode"], a["lengths"]
        n = lengths.get("frames/t", 0)
        frames += n
        fr = float(m.get("frame_rate_hz", 24.0))
        duration += n / fr
        for tip in L.TIPS:
            imu_samples[tip] += lengths.get(f"imu/{tip}/t_ns", 0)
        images += int(L.IMAGE_KEY in lengths)
        by_key[(m.get("object"), m.get("direction"), _delta_key(m))].append(bool(m.get("success")))
        d = ep_root / L.episode_name(i)
        for tip in L.TIPS:
            bytes_by[f"imu/{tip}/counts"] += dir_bytes(d / "imu" / tip / "counts")
            bytes_by[f"imu/{tip}/t_ns"] += dir_bytes(d / "imu" / tip / "t_ns")
        bytes_by["frames/image"] += dir_bytes(d / "frames" / "image")
    total = dir_bytes(Path(path))
    bytes_by["other"] = total - sum(bytes_by.values())
    per_s = {k: v / duration if duration else 0.0 for k, v in bytes_by.items()}
    raw_counts = {tip: imu_samples[tip] * RAW_IMU_BYTES_PER_SAMPLE for tip in L.TIPS}
    return {
        "path": str(path), "episodes": len(reader), "frames": frames, "duration_s": duration,
        "episodes_with_images": images, "imu_samples": dict(imu_samples),
        "success": {k: (sum(v), len(v)) for k, v in sorted(by_key.items(), key=str)},
        "bytes_total": total, "bytes_per_s": total / duration if duration else 0.0,
        "bytes_per_s_by_array": per_s,
        "imu_counts_compression": {
            tip: raw_counts[tip] / bytes_by[f"imu/{tip}/counts"] if bytes_by[f"imu/{tip}/counts"] else 0.0
            for tip in L.TIPS
        },
    }


def _delta_key(meta: dict):
    """The slot world's deltas are a few set values; an Experiment 1 episode's (its
    demonstrator's hole-estimate error, direction "none") is drawn per episode, so those
    are grouped in 0.5 mm bins."""
    delta = meta.get("delta_mm")
    if meta.get("direction") != "none" or delta is None:
        return delta
    lo = 0.5 * int(float(delta) // 0.5)
    return f"{lo:.1f}-{lo + 0.5:.1f}"


def format_summary(s: dict) -> str:
    lines = [
        f"store        {s['path']}",
        f"episodes     {s['episodes']} ({s['episodes_with_images']} with images), "
        f"{s['frames']} frames, {s['duration_s']:.1f} s of demonstration",
        f"IMU samples  " + ", ".join(f"{t} {n}" for t, n in s["imu_samples"].items()),
        f"on disk      {s['bytes_total'] / 1e6:.2f} MB = {s['bytes_per_s'] / 1e3:.1f} KB per second of demonstration",
    ]
    for k, v in s["bytes_per_s_by_array"].items():
        lines.append(f"  {k:18s} {v / 1e3:8.2f} KB/s")
    lines.append("  IMU counts compression vs raw int16 (42 KB/s per tip at 3500 Hz): "
                 + ", ".join(f"{t} {r:.2f}x" for t, r in s["imu_counts_compression"].items()))
    lines.append("success by (object, direction, delta_mm):")
    for (obj, d, delta), (ok, n) in s["success"].items():
        lines.append(f"  {obj!s:12s} {d!s:4s} {delta!s:>7s} mm  {ok}/{n}")
    return "\n".join(lines)
