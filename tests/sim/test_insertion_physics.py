"""Physical truths of the Experiment 1 world: the touch on a hole's rim converges in the
time step, penetrates at most 0.1 mm at 5 N; a grasped object does not slip while held
and does slip once the load exceeds the pads' friction; the square prong cannot enter the
round hole. Figures of each run are printed (pytest -s) and quoted in docs/sim.md ("The Experiment 1 world")."""

from __future__ import annotations

import numpy as np
import pytest

from trantac.sensing.imu_model import IMUSpec
from trantac.sim.insertion import checks
from trantac.sim.insertion.config import InsertionWorldConfig
from trantac.sim.insertion.world import InsertionWorld

TASKS = ("fmb_rect", "fmb_circle_square", "usb", "key")
IDEAL = IMUSpec(noise=False)


def _world(task: str, **kw) -> InsertionWorld:
    return InsertionWorld(InsertionWorldConfig(task=task, render=False, imu=IDEAL, **kw))


@pytest.mark.parametrize("task", TASKS)
def test_rim_touch_transient_agrees_at_half_time_step(task):
    cfg = InsertionWorldConfig(task=task, render=False, imu=IDEAL)
    a = checks.rim_transient(cfg, substeps=1)
    b = checks.rim_transient(cfg, substeps=2)
    corr = float(np.corrcoef(a.ravel(), b.ravel())[0, 1])
    print(f"{task}: rim touch, dt vs dt/2 correlation {corr:.4f}, peak |acc| {np.abs(a[:, :3]).max():.2f} m/s^2")
    assert a.shape == b.shape == (70, 12)
    assert np.abs(a[:, :3]).max() > 0.5  # a real transient, not silence
    assert corr > 0.98


@pytest.mark.parametrize("task", TASKS)
def test_penetration_at_5_newton_on_the_rim(task):
    r = checks.press_on_rim(_world(task), 5.0)
    print(f"{task}: {r['force']:.2f} N on the rim, penetration {r['penetration'] * 1e6:.1f} um")
    assert r["force"] == pytest.approx(5.0, abs=0.25)
    assert 0 < r["penetration"] <= 1e-4


@pytest.mark.parametrize("task", ["fmb_rect", "key"])  # the heaviest object and the thinnest grip
def test_held_object_does_not_slip(task):
    seconds = 20.0
    drift = checks.hold_drift(_world(task), seconds)
    print(f"{task}: {drift * 1e6:.2f} um of slip in {seconds:g} s of holding")
    assert drift < 1e-4 * seconds / 60.0  # the 60 s bound, pro rata (slow test: the full 60 s)


@pytest.mark.slow
@pytest.mark.parametrize("task", TASKS)
def test_held_object_slips_less_than_0_1_mm_in_60_s(task):
    drift = checks.hold_drift(_world(task), 60.0)
    print(f"{task}: {drift * 1e6:.2f} um of slip in 60 s")
    assert drift < 1e-4


@pytest.mark.parametrize("task", ["fmb_rect", "key"])
def test_grasp_lets_go_when_the_load_exceeds_friction(task):
    w = _world(task)
    capacity = 2 * w.cfg.grip_mu * w.cfg.grasp_force  # two pads, each mu x squeeze
    load = checks.pull_out_load(w)
    print(f"{task}: slips at {load:.1f} N (friction capacity {capacity:.1f} N)")
    assert 0.75 * capacity < load < 1.1 * capacity


def test_square_prong_cannot_enter_the_round_hole():
    """Turned by 180 degrees the round prong fits the square hole but the square prong
    stands on the round hole's rim: pressed with 10 N the peg goes no deeper."""
    w = _world("fmb_circle_square")
    w.reset(0, start="held", held_offset=(0.0, 0.0, 0.003), held_yaw=np.pi)
    p, q = w.ee_target()
    w.set_ee_target(p - [0, 0, 0.006], q, duration=0.6)  # 6 mm down: ~10 N against the arm
    w.advance(int(1.2 * 3500))
    pr = w.privileged()
    square = [b for b, prong in zip(pr["prong_bottoms"], w.task.prongs) if prong.name == "square"][0]
    print(f"turned peg: contact force {pr['contact_force']:.1f} N, square prong bottom at z = {square[2] * 1e3:.2f} mm")
    assert pr["contact_force"] > 5.0
    assert square[2] > -2e-4 and not pr["success"]


def test_pad_contacts_carry_a_pressed_face_in_off_centre_grasps():
    """A grasp 5 mm off the plug's centre (the pad overhangs the overmould's edge), the part
    turned by up to 8 mrad: every pad face pressed over at least half its area keeps a
    contact set that spans it. MuJoCo's box-box primitive collapses such a face to one
    or two points in some poses (the same check on the box pad shows it); in a rollout the
    plug then spun in the pads and was thrown out at 3 m/s with a 26 N squeeze."""
    mesh = checks.pad_contact_dropouts(_world("usb"), offset=0.005, max_turn=0.008)
    box = checks.pad_contact_dropouts(_world("usb", pad_collider="box"), offset=0.005, max_turn=0.008)
    print(f"usb, 5 mm off centre: degenerate pad contact sets, mesh pad {mesh:.3f}, box pad {box:.3f}")
    assert box > 0.02  # the check sees the fault it guards against
    assert mesh == 0.0


def test_pad_collider_and_contact_are_validated():
    with pytest.raises(ValueError, match="pad_collider"):
        InsertionWorldConfig(pad_collider="spheres")
    with pytest.raises(ValueError, match="pad_solimp"):
        InsertionWorldConfig(pad_solimp=(0.95, 0.9, 2e-4))
