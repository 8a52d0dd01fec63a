"""trantac.runtime: the closed loop that runs a policy on a robot (simulated or real).

ControlLoop (loop.py) assembles observations by timestamp (observation.py), schedules
inference (scheduler.py), ensembles chunks (ensemble.py), interpolates targets
(types.py), applies safety (safety.py), the tilt guard (tilt.py: the held object's tilt, felt
by the tips), the force-limited admittance (admittance.py) and the torsion limit (torsion.py).
Backends: robot/, camera/, tactile/ each have base.py, sim.py and a hardware adapter.
See docs/runtime.md.
"""

from trantac.runtime.admittance import AdmittanceConfig, AdmittanceController
from trantac.runtime.config import LoopConfig
from trantac.runtime.ensemble import EnsembleConfig, TemporalEnsembler
from trantac.runtime.loop import ControlLoop, LoopStats
from trantac.runtime.safety import SafetyConfig, SafetyFilter, Watchdog
from trantac.runtime.tilt import TiltGuard, TiltGuardConfig
from trantac.runtime.torsion import TorsionConfig, TorsionLimiter
from trantac.runtime.types import Target

__all__ = [
    "AdmittanceConfig", "AdmittanceController", "ControlLoop", "EnsembleConfig", "LoopConfig",
    "LoopStats", "SafetyConfig", "SafetyFilter", "Target", "TemporalEnsembler", "TiltGuard", "TiltGuardConfig",
    "TorsionConfig", "TorsionLimiter", "Watchdog",
]
