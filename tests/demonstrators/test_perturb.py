"""The disturbed demonstrations (demonstrators/perturb.py): the hand is sent the
demonstrator's command plus a wandering offset while it moves in the air, the recorded
command stays the demonstrator's own, the offset is gone before the fingers close, and the
demonstration still succeeds. In the kinematic stand-in world the hand goes exactly where
it is sent, so its measured position shows the executed command."""

from __future__ import annotations

import numpy as np
import pytest

from tests.demonstrators.test_insertion import StandInWorld
from trantac.demonstrators.episode import run_with_options
from trantac.demonstrators.insertion import InsertionDemoConfig, InsertionDemonstrator
from trantac.demonstrators.perturb import CommandPerturbation, PerturbConfig


def test_the_offset_has_its_spread_lifts_only_and_decays_when_idle():
    p = CommandPerturbation(PerturbConfig(std=4e-3, tau=0.6))
    p.reset(seed=1, dt=1 / 24)
    xs = np.array([p.step(True).copy() for _ in range(24 * 400)])
    assert np.std(xs[:, 0]) == pytest.approx(4e-3, rel=0.15)
    assert np.std(xs[:, 1]) == pytest.approx(4e-3, rel=0.15)
    assert xs[:, 2].min() >= 0.0 and xs[:, 2].max() > 2e-3  # the hand is only ever lifted
    # smooth at the frame rate: a frame's step is a small part of the spread
    assert np.abs(np.diff(xs[:, :2], axis=0)).max() < 0.3 * 4e-3
    assert np.abs(np.diff(xs[:, :2], n=2, axis=0)).max() * 24 ** 2 < 0.4  # m/s^2
    for _ in range(24):  # a second idle
        last = p.step(False)
    assert np.linalg.norm(last) < 1e-5
    off = CommandPerturbation(PerturbConfig())
    off.reset(seed=1, dt=1 / 24)
    assert not off.enabled and not np.any(off.step(True))


def test_bad_settings_are_refused():
    for kw in ({"std": -1e-3}, {"std": 0.05}, {"tau": 0.0}, {"settle_tau": -1.0}, {"vertical": -0.5}):
        with pytest.raises(ValueError):
            PerturbConfig(**kw)


def _run(std: float, seed: int):
    env = StandInWorld()
    agent = InsertionDemonstrator(InsertionDemoConfig(perturb=PerturbConfig(std=std)))
    rows = []

    def on_frame(f):
        rows.append((agent.stage, np.asarray(f.action[:3], np.float64).copy(),
                     np.asarray(agent.executed(f.action)[:3], np.float64).copy(), np.asarray(f.ee_pos).copy()))

    out = run_with_options(env, agent, seed, None, on_frame)
    return out, agent, rows


@pytest.mark.parametrize("seed", range(3))
def test_the_hand_is_disturbed_in_the_air_and_the_record_keeps_the_demonstrators_command(seed):
    out, agent, rows = _run(4e-3, seed)
    assert out.success, (agent.stage, [e["name"] for e in agent.events])
    stages = [r[0] for r in rows]
    off = np.array([np.linalg.norm(r[2] - r[1]) for r in rows])
    air = np.array([s in ("reach", "lift", "carry") for s in stages])
    assert off[air].max() > 2e-3  # states well beside the planned path
    # the env was sent the executed command (the stand-in's hand goes exactly there), while
    # the recorded command is the demonstrator's
    sent = np.array([r[2] for r in rows[:-1]])
    reached = np.array([r[3] for r in rows[1:]])
    free = air[:-1] & air[1:] & (np.array(stages[:-1]) == "reach")
    np.testing.assert_allclose(reached[free], sent[free], atol=1e-6)
    assert np.linalg.norm(reached[free] - np.array([r[1] for r in rows[:-1]])[free], axis=1).max() > 2e-3
    contact = np.array([s in ("close", "descend", "search", "insert", "hold") for s in stages])
    # the hand has converged onto the command before the fingers close and the descent
    first_close = stages.index("close")
    assert off[first_close] < 0.8e-3 and off[contact].max() < 0.8e-3
    # in contact nothing new is drawn: the offset left from the air only decays
    both = contact[:-1] & contact[1:]
    assert np.all(off[1:][both] <= off[:-1][both] + 1e-9)

    # the same seed undisturbed: the same style (speeds, pauses, tremor), other states
    plain = InsertionDemonstrator(InsertionDemoConfig())
    env = StandInWorld()
    run_with_options(env, plain, seed, None)
    assert plain.v == agent.v and plain.settle == agent.settle and plain.pauses == agent.pauses
