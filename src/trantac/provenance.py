"""What produced a result: package versions and the machine, written into every results
file (evaluations, the demonstrator's figures, training logs)."""

from __future__ import annotations

import os
import platform
import time
from importlib import metadata

PACKAGES = ("trantac", "numpy", "torch", "mujoco", "gymnasium", "scipy")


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
                    "processor": platform.processor() or None, "cpu_count": os.cpu_count()},
        "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
