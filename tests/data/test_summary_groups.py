"""`trantac data info` groups success by object, direction and delta: the slot world's
set deltas as they are, an Experiment 1 episode's per-episode estimate error in 0.5 mm bins."""

from trantac.data.summary import _delta_key


def test_slot_deltas_are_kept_as_set():
    assert _delta_key({"direction": "+x", "delta_mm": 1.0}) == 1.0


def test_experiment1_estimate_errors_are_binned():
    keys = {_delta_key({"direction": "none", "delta_mm": d}) for d in (1.0055, 1.49, 1.5, 1.9909)}
    assert keys == {"1.0-1.5", "1.5-2.0"}
    assert _delta_key({"direction": "none", "delta_mm": None}) is None
