"""The gripper latch closes once, after consecutive closing chunks, and never on one stray call."""

import numpy as np
import pytest

from trantac.runtime import LoopConfig
from trantac.runtime.gripper_latch import GripperLatch, GripperLatchConfig

from .fakes import ConstantPolicy
from .test_loop_fake import make

OPEN = 0.06


def chunk(width, ta=16):
    c = np.zeros((ta, 10))
    c[:, 3] = c[:, 7] = 1.0
    c[:, 9] = width
    return c


def test_one_stray_close_stays_open_and_consecutive_closes_latch():
    latch = GripperLatch(GripperLatchConfig(enabled=True, calls=3))
    latch.reset(OPEN)
    asked = [OPEN, 0.0, OPEN, 0.0, 0.0, OPEN, 0.0, 0.0, 0.0, OPEN, OPEN]
    out = [latch.apply(chunk(w))[:, 9] for w in asked]
    assert all(np.all(o == OPEN) for o in out[:8])  # isolated and paired closes do not close it
    assert all(np.all(o == 0.0) for o in out[8:])  # the third in a row does, for good
    assert latch.closed_at_call == 9


def test_the_latch_reads_the_first_rows_only_and_keeps_the_positions():
    latch = GripperLatch(GripperLatchConfig(enabled=True, calls=1, rows=4))
    latch.reset(OPEN)
    c = chunk(OPEN)
    c[:, 0] = np.linspace(0, 0.01, 16)
    c[4:, 9] = 0.0  # a close planned after the rows it reads
    out = latch.apply(c)
    assert np.all(out[:, 9] == OPEN) and np.array_equal(out[:, :9], c[:, :9])
    assert not latch.closed


def test_off_leaves_the_chunk_alone_and_bad_settings_are_refused():
    latch = GripperLatch()
    latch.reset(OPEN)
    c = chunk(0.0)
    assert latch.apply(c) is c
    for bad in (dict(calls=0), dict(rows=0), dict(fraction=1.0), dict(fraction=0.0)):
        with pytest.raises(ValueError):
            GripperLatchConfig(**bad)
    with pytest.raises(ValueError):
        latch.reset(float("nan"))


class FlickerPolicy(ConstantPolicy):
    """Asks to close on every third call only, then (from call `close_from` on) always."""

    def __init__(self, close_from, **kw):
        super().__init__([0.0, 0.0, 0.08], width=OPEN, **kw)
        self.close_from = close_from

    def predict_chunk(self):
        c = super().predict_chunk()
        if self.calls % 3 == 0 or self.calls >= self.close_from:
            c[:, 9] = 0.0
        return c


@pytest.mark.parametrize("latched", [False, True])
def test_in_the_loop_a_stray_close_moves_the_fingers_only_without_the_latch(latched):
    cfg = LoopConfig(gripper_latch=GripperLatchConfig(enabled=latched))
    world, be, loop = make(FlickerPolicy(close_from=9), cfg)
    widths = []
    stats = loop.run(1.6, gripper_width=OPEN, on_tick=lambda t, lp: widths.append(world.width))
    before = np.array(widths[: int(0.6 / 1.6 * len(widths))])  # calls 1-7: the stray closes only
    if latched:
        assert np.allclose(before, OPEN) and widths[-1] < 0.1 * OPEN and stats.gripper_latch_call == 11
    else:
        assert before.min() < 0.9 * OPEN and stats.gripper_latch_call is None
