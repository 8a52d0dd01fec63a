"""Physics checks of the Experiment 1 world (used by tests/sim/test_insertion_physics.py
and docs/sim.md ("The Experiment 1 world")): the contact transient on a hole's rim at two time steps,
the penetration under a given press, slip while holding, the load at which the grasp
lets go, the pads' contacts in off-centre held poses."""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np

from trantac import geometry as geo
from trantac.sim.insertion.config import InsertionWorldConfig
from trantac.sim.insertion.world import InsertionWorld


def rim_offset(world: InsertionWorld, beyond: float = 1e-3) -> tuple[float, float, float]:
    """A held start 3 mm above the hole, shifted along x so that the (first) prong's edge
    lands `beyond` past the opening's edge, on the rim."""
    return (world.cfg.clearance + beyond, 0.0, 0.003)


def lower_onto_rim(world: InsertionWorld, seed: int = 0, speed: float = 0.01, after: float = 0.02,
                   beyond: float = 1e-3) -> dict:
    """Held start above the rim; lower at `speed` until the object touches the board and
    `after` seconds more. Returns {"true" (n, 12) ideal IMU SI, "force" (n,), "contact"
    index}."""
    world.reset(seed, start="held", held_offset=rim_offset(world, beyond))
    p, q = world.ee_target()
    world.set_ee_target(p - [0.0, 0.0, speed * 1.0], q, duration=1.0)
    chunk, trues, forces, contact, total = 35, [], [], -1, 0
    n_after = int(round(after / world.imu_dt))
    while world.time < 1.0:
        world.advance(chunk)
        trues.append(world.last_true.copy())
        forces.append(world.last_contact_force.copy())
        if contact < 0 and np.any(forces[-1] > 0):
            contact = total + int(np.argmax(forces[-1] > 0))
        total += chunk
        if contact >= 0 and total >= contact + n_after:
            break
    if contact < 0:
        raise RuntimeError("the object never touched the board")
    return {"true": np.concatenate(trues), "force": np.concatenate(forces), "contact": contact}


def rim_transient(cfg: InsertionWorldConfig, substeps: int, seed: int = 0, window: float = 0.02) -> np.ndarray:
    """(W, 12) baseline-removed ideal IMU of both tips over `window` after the touch on the
    rim, the physics stepping `substeps` times per IMU sample."""
    world = InsertionWorld(replace(cfg, substeps=substeps))
    rec = lower_onto_rim(world, seed, after=window)
    n, c = int(round(window / world.imu_dt)), rec["contact"]
    base = rec["true"][max(0, c - 20):c].mean(axis=0)
    return rec["true"][c:c + n] - base


def board_penetration(world: InsertionWorld) -> float:
    """Deepest object-board contact penetration now (m, >= 0)."""
    m, d = world.model, world.data
    board = world._b_board
    deepest = 0.0
    for c in d.contact[:d.ncon]:
        if board in (m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]):
            deepest = max(deepest, -float(c.dist))
    return deepest


def press_on_rim(world: InsertionWorld, force: float, seed: int = 0, iterations: int = 4,
                 beyond: float = 2e-3) -> dict:
    """Lower the held object onto the rim (its edge `beyond` past the opening's: far enough
    that a light plug does not tip into its port), then servo the arm's target until the
    board pushes back with `force` (N) at rest. Returns the force reached and the
    penetration."""
    lower_onto_rim(world, seed, after=0.005, beyond=beyond)
    p, q = world.ee_target()
    # the arm's impedance in series with the tips' shear along the approach axis
    k = 1.0 / (1.0 / world.cfg.arm_k_lin + 1.0 / (2 * world.cfg.tip.k_shear))
    f = world.contact_force()
    for _ in range(iterations):
        p = p - np.array([0.0, 0.0, (force - f) / k])
        world.set_ee_target(p, q, duration=0.1)
        world.advance(int(round(0.4 / world.imu_dt)))
        f = world.contact_force()
    return {"force": f, "penetration": board_penetration(world), "pos": world.privileged()["object_bottom"]}


def hold_drift(world: InsertionWorld, seconds: float, seed: int = 0) -> float:
    """Held start 10 mm above the hole; hold still for `seconds`; how far (m) the object
    slipped relative to the pads."""
    world.reset(seed, start="held", held_offset=(0.0, 0.0, 0.01))
    world.advance(350)
    p0 = world.object_in_pads()
    world.advance(int(round(seconds / world.imu_dt)))
    return float(np.linalg.norm(world.object_in_pads() - p0))


def pull_out_load(world: InsertionWorld, seed: int = 0, rate: float = 20.0, max_load: float = 60.0) -> float:
    """Held start 10 mm above the hole; pull the object down (along the approach axis,
    in addition to its weight) with a force rising at `rate` N/s until it has slid 1 mm
    in the pads (relative to the pads: the tips' own shear deflection is not slip).
    Returns the total load (pull + weight, N) at that moment."""
    world.reset(seed, start="held", held_offset=(0.0, 0.0, 0.01))
    world.advance(350)
    m, d = world.model, world.data
    weight = float(m.body_subtreemass[world._b_obj] * -m.opt.gravity[2])
    p0 = world.object_in_pads()
    chunk = 35
    pull = 0.0
    while pull < max_load:
        pull += rate * chunk * world.imu_dt
        d.xfrc_applied[world._b_obj, 2] = -pull
        world.advance(chunk)
        if np.linalg.norm(world.object_in_pads() - p0) > 1e-3:
            d.xfrc_applied[world._b_obj] = 0.0
            return pull + weight
    d.xfrc_applied[world._b_obj] = 0.0
    return float("inf")


def _depth_in_boxes(world: InsertionWorld, points: np.ndarray) -> np.ndarray:
    """(n,) how deep (m) each world point lies inside the object's box geoms (0 outside)."""
    m, d = world.model, world.data
    depth = np.zeros(len(points))
    for g in range(m.ngeom):
        if m.geom_bodyid[g] != world._b_obj or m.geom_type[g] != mujoco.mjtGeom.mjGEOM_BOX:
            continue
        local = (points - d.geom_xpos[g]) @ d.geom_xmat[g].reshape(3, 3)
        inside = np.min(m.geom_size[g] - np.abs(local), axis=1)
        depth = np.maximum(depth, np.clip(inside, 0.0, None))
    return depth


def pad_contact_dropouts(world: InsertionWorld, offset: float, max_turn: float, samples: int = 400,
                         seed: int = 0, pressed: float = 2e-5) -> float:
    """Share of held poses in which a pad face pressed into the object over an area is
    carried by a degenerate contact set. Held start; the object is shifted by `offset`
    (m) along the gripper's x (a grasp off the part's centre: the pad overhangs an edge)
    and turned by up to `max_turn` (rad) about a random axis; no dynamics, one collision
    pass per pose. A face counts as pressed when a 7 x 7 grid of its points reaches at
    least `pressed` (m) into the object's boxes over at least half the face; its contact set is
    degenerate when the contacts span under a quarter of that area (a flat press held at
    one point: the part can spin about it). Box geoms only."""
    world.reset(seed, start="held", held_offset=(0.0, 0.0, 0.01))
    m, d = world.model, world.data
    q0, qa = d.qpos.copy(), world._q_obj
    t = world.cfg.tip
    u = np.linspace(-t.side / 2, t.side / 2, 7)
    gx, gz = (a.ravel() for a in np.meshgrid(u, u))
    rng = np.random.default_rng(seed)
    bad = 0
    for _ in range(samples):
        d.qpos[:] = q0
        axis = rng.normal(size=3)
        turn = geo.axis_angle_to_quat(axis / np.linalg.norm(axis), rng.uniform(0.0, max_turn))
        d.qpos[qa + 3:qa + 7] = geo.quat_mul(turn, q0[qa + 3:qa + 7])
        mujoco.mj_kinematics(m, d)
        d.qpos[qa:qa + 3] += d.xmat[world._b_wrist].reshape(3, 3)[:, 0] * offset
        mujoco.mj_forward(m, d)
        for s in ("left", "right"):
            r, c = d.xmat[world._b_tip[s]].reshape(3, 3), d.xpos[world._b_tip[s]]
            side = np.sign(r[:, 1] @ (d.xpos[world._b_obj] - c))  # the face towards the object
            face = np.stack([gx, np.full_like(gx, side * t.thickness / 2), gz], axis=1)
            hit = face[_depth_in_boxes(world, c + face @ r.T) >= pressed]
            area = np.ptp(hit[:, 0]) * np.ptp(hit[:, 2]) if len(hit) >= 2 else 0.0
            if area < 0.5 * t.side ** 2:
                continue
            g = world._g_pad[s]
            pts = np.array([(d.contact[i].pos - c) @ r for i in range(d.ncon) if g in (d.contact[i].geom1, d.contact[i].geom2)])
            span = np.ptp(pts[:, 0]) * np.ptp(pts[:, 2]) if len(pts) >= 2 else 0.0
            bad += span < 0.25 * area
    return bad / (2 * samples)
