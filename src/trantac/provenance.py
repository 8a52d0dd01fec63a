"""What produced a result: package versions and the machine, written into every results
file (evaluations, the demonstrator's figures, training logs)."""

from __future__ import annotations

import os
import platform
import time
from importlib import metadata

PACKAGES = ("trantac", "numpy", "torch", "onnxruntime", "mujoco", "gymnasium", "scipy")


def provenance() -> dict:
    """Versions of the packages a rollout depends on, the Python and the machine (CPU
    count, architecture, OS), and the UTC date."""
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return {
        "packages": versions,
        "python": platform.python_version(),
        "machine": {"platform": platform.platform(), "architecture": platform.machine(),
                    "processor": _cpu_model() or platform.processor() or None, "cpu_count": os.cpu_count()},
        "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }


def _cpu_model() -> str | None:
    """The CPU's model name on Linux (platform.processor() is often empty there): with
    measured inference latency charged to the simulated clock, results depend on it."""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return None
