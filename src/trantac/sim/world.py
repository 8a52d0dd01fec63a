"""SlotWorld: the physics of the slot task, driven like a robot (a Cartesian target, a
gripper width) and read like one (two tip IMUs, a wrist F/T sensor, a wrist camera).

The arm is six servoed joints (three slides, three hinges about the TCP) whose gains are
the arm's Cartesian impedance; the gripper sits rigidly under the F/T site; the held object and
both tips form one rigid body on the tips' combined PDMS compliance (tips.py), the grasp
held by static friction and monitored (grip_state()). Each step runs in MuJoCo's C
rollout. See docs/physics.md for the derivations and docs/sim.md for frames and objects.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
# Software GL (Mesa llvmpipe, machines without a GPU) renders a 96x96 frame fastest on
# one thread: 1.5 ms against 4.7 ms with its default thread pool on 2 busy cores.
os.environ.setdefault("LP_NUM_THREADS", "1")

from dataclasses import dataclass, replace  # noqa: E402

import mujoco  # noqa: E402
import mujoco.rollout as mujoco_rollout  # noqa: E402
import numpy as np  # noqa: E402

from trantac import geometry as geo  # noqa: E402
from trantac.sensing.imu_model import IMUModel  # noqa: E402
from trantac.sim.config import WorldConfig  # noqa: E402
from trantac.sim.mjcf import FLANGE_Z, build_mjcf  # noqa: E402
from trantac.sim.objects import ObjectSpec, get_object  # noqa: E402
from trantac.sim.task import DIRECTIONS, check_request, evaluate, gripper_quat, sample_placement  # noqa: E402,F401

_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS  # time first, then qpos, qvel, ...
# per-step inputs of a rollout: the six arm servo targets first, then any applied forces
# (tests and perturbations set data.xfrc_applied) and the board's mocap pose: a rollout
# takes nothing else from `data`, so all three must travel in its control vector
_CTRL = (mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_QFRC_APPLIED | mujoco.mjtState.mjSTATE_XFRC_APPLIED
         | mujoco.mjtState.mjSTATE_MOCAP_POS | mujoco.mjtState.mjSTATE_MOCAP_QUAT)
_FLIP = np.diag([1.0, -1.0, -1.0])  # gripper frame in the wrist frame (pointing down)


@dataclass
class ImuBatch:
    """IMU samples of one advance: `t` (n,) float64 s; `left`, `right` (n, 6) int16 counts
    in each chip's own frame, channels (ax, ay, az, gx, gy, gz)."""

    t: np.ndarray
    left: np.ndarray
    right: np.ndarray

    def __len__(self) -> int:
        return int(self.t.shape[0])


class SlotWorld:
    """The simulated slot world. Call `reset` before anything else."""

    # `wrench()` is the F/T sensor's at the flange: its torque is about this point (m, TCP frame)
    ft_point_in_tcp = (0.0, 0.0, FLANGE_Z)

    def __init__(self, cfg: WorldConfig | None = None):
        self.cfg = cfg or WorldConfig()
        self._models: dict[str, mujoco.MjModel] = {}
        self._specs: dict[str, ObjectSpec] = {}
        self.model: mujoco.MjModel | None = None
        self.data: mujoco.MjData | None = None
        self._renderer = None
        self.obj: ObjectSpec | None = None

    # --- properties of the interface ---------------------------------------------------
    @property
    def physics_dt(self) -> float:
        return self.cfg.physics_dt

    @property
    def imu_dt(self) -> float:
        return self.cfg.imu_dt

    @property
    def frame_dt(self) -> float:
        return self.cfg.frame_dt

    @property
    def imu_scale(self) -> np.ndarray:
        return self.cfg.imu.scale

    @property
    def time(self) -> float:
        return float(self.data.time)

    # --- model -----------------------------------------------------------------------
    def _load(self, name: str) -> None:
        if name not in self._models:
            self._specs[name] = self._spec(name)
            self._models[name] = mujoco.MjModel.from_xml_string(build_mjcf(self.cfg, self._specs[name]))
        m = self._models[name]
        if self.model is not m:
            self.model = m
            self.data = mujoco.MjData(m)
            if self._renderer is not None:
                self._renderer.close()
                self._renderer = None
            self._index()

    def _spec(self, name: str) -> ObjectSpec:
        spec = get_object(name)
        if self.cfg.slot_clearance is not None:
            spec = replace(spec, clearance=self.cfg.slot_clearance)
        return spec

    def _index(self) -> None:
        m = self.model
        bid = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n)  # noqa: E731
        self._b_wrist, self._b_obj = bid("gripper"), bid("object")  # the gripper frame is the TCP
        self._b_tip = {s: bid(f"tip_{s}") for s in ("left", "right")}
        self._mocap_board = m.body_mocapid[bid("board")]
        jadr = lambda n: m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)]  # noqa: E731
        self._q_grasp = jadr("grasp_x")  # six consecutive joints x, y, z, rx, ry, rz
        self._q_arm = jadr("arm_x")  # six consecutive joints x, y, z, yaw, pitch, roll
        sadr = lambda n: m.sensor_adr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, n)]  # noqa: E731
        # acc_left, gyro_left, acc_right, gyro_right are consecutive: one slice per sample.
        self._s_imu = sadr("acc_left")
        assert sadr("gyro_right") == self._s_imu + 9
        self._s_ft = sadr("ft_force")
        self._s_touch = sadr("touch")  # found (1), net force (3)
        self._site_bottom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "object_bottom")
        self._state0 = np.empty(mujoco.mj_stateSize(m, _STATE))
        self._ctrl0 = np.empty(mujoco.mj_stateSize(m, _CTRL))

    # --- episode -------------------------------------------------------------------
    def reset(self, seed: int, object: str = "prism40", delta_mm: float = 1.0, direction: str = "+x") -> dict:
        """Start an episode: the object held in a slightly randomised grasp, its bottom
        `start_height` above the board, offset so that it lands `delta_mm` onto the board
        beyond the opening edge on the `direction` side (gripper frame). Returns privileged()."""
        check_request(delta_mm, direction)
        self._load(object)
        self.obj = obj = self._specs[object]
        m, d, cfg = self.model, self.data, self.cfg
        ss = np.random.SeedSequence(int(seed))
        rng = np.random.default_rng(ss.spawn(1)[0])
        seed_ft, *seeds_imu = ss.spawn(3)
        mujoco.mj_resetData(m, d)

        pl = sample_placement(rng, cfg, obj, delta_mm, direction)
        self._slot_pos, self._slot_quat = pl.slot_pos, pl.slot_quat
        d.mocap_pos[self._mocap_board] = pl.slot_pos
        d.mocap_quat[self._mocap_board] = pl.slot_quat
        p_tcp, qg = pl.ee_pos, pl.ee_quat
        self._episode = dict(object=object, delta_mm=float(delta_mm), direction=direction, seed=int(seed),
                             offset_axis=0 if direction[1] == "x" else 1, grasp_offset=pl.grasp_offset)

        d.qpos[self._q_arm:self._q_arm + 6] = d.ctrl[:6] = self._joint_targets(p_tcp[None], qg[None], 0.0)[0]
        self._release_ignored = False
        m.body_pos[self._b_obj] = pl.object_pos_in_grasp  # the grasp body's frame: the gripper's at rest
        m.body_quat[self._b_obj] = pl.object_quat_in_grasp
        mujoco.mj_forward(m, d)
        self._set_grasp_damping()
        self._grasped = True
        self._grip_target = obj.grip_width
        self.set_gripper(obj.grip_width)
        self.set_grasp_force(cfg.grasp_force)
        self._tgt_pos, self._tgt_quat = p_tcp.copy(), qg.copy()
        self._from_pos, self._from_quat = p_tcp.copy(), qg.copy()
        self._cmd_pos, self._cmd_quat = p_tcp.copy(), qg.copy()  # the interpolator's output now
        self._t_from, self._t_to = 0.0, 0.0

        n_settle = int(round(cfg.settle_time / cfg.physics_dt))
        if n_settle:
            # settle the grasp's sag with 10x its damping (its modes then at zeta ~0.5;
            # the arm is critically damped already), so the episode starts at rest
            damping = m.dof_damping.copy()
            g = slice(m.jnt_dofadr[m.joint("grasp_x").id], m.jnt_dofadr[m.joint("grasp_x").id] + 6)
            m.dof_damping[g] = 10 * damping[g]
            mujoco.mj_step(m, d, n_settle)
            m.dof_damping[:] = damping
            d.qvel[:] = 0.0
            mujoco.mj_forward(m, d)
        d.time = 0.0
        self._tare = d.sensordata[self._s_ft:self._s_ft + 6].copy()
        self._ft_rng = np.random.default_rng(seed_ft)
        self._ft_sigma = np.array([cfg.ft_noise_force] * 3 + [cfg.ft_noise_torque] * 3)
        self._imu = {"left": IMUModel(cfg.imu, np.random.default_rng(seeds_imu[0])),
                     "right": IMUModel(cfg.imu, np.random.default_rng(seeds_imu[1]))}
        return self.privileged()

    def _set_grasp_damping(self) -> None:
        """Each grasp joint's damping from its spring and its diagonal of the mass matrix
        (the inertia that joint's own mode moves): c = eta sqrt(k M_jj), so that every tip
        mode gets damping ratio eta / 2 (tips.py `damping`)."""
        m, d = self.model, self.data
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        dof0 = m.jnt_dofadr[m.joint("grasp_x").id]
        for j in range(6):
            i = dof0 + j
            m.dof_damping[i] = self.cfg.tip.damping(m.jnt_stiffness[m.dof_jntid[i]], full[i, i])

    def release(self) -> None:
        """The simulated grasp never opens (the object is part of the rigid grasp body):
        a release request is recorded as `release_ignored` in privileged()."""
        self._release_ignored = True

    # --- commands -------------------------------------------------------------------
    def set_ee_target(self, pos: np.ndarray, quat: np.ndarray, duration: float = 0.0) -> None:
        """Cartesian target of the TCP (world frame, wxyz). With `duration` > 0 the target
        moves linearly (slerp) from the current target over that time, as a robot's
        interpolator does between 24 Hz commands."""
        pos = np.asarray(pos, dtype=np.float64).reshape(3)
        quat = np.asarray(quat, dtype=np.float64).reshape(4)
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(quat))) or np.linalg.norm(quat) < 1e-6:
            raise ValueError("ee target must be finite with a non-zero quaternion")
        quat = quat / np.linalg.norm(quat)
        self._from_pos, self._from_quat = self._cmd_pos.copy(), self._cmd_quat.copy()
        self._tgt_pos, self._tgt_quat = pos, quat
        self._t_from, self._t_to = self.time, self.time + max(duration, 0.0)
        if duration <= 0:
            self._cmd_pos, self._cmd_quat = pos.copy(), quat.copy()
            self.data.ctrl[:6] = self._joint_targets(pos[None], quat[None], self.data.ctrl[3])[0]

    def _joint_targets(self, pos: np.ndarray, quat: np.ndarray, yaw_prev: float) -> np.ndarray:
        """(n, 3) TCP positions + (n, 4) gripper quaternions -> (n, 6) arm joint targets:
        x, y, z and the intrinsic z-x-y angles of the wrist (gripper = wrist x flip); yaw
        unwrapped to stay continuous from `yaw_prev`."""
        r = geo.quat_to_mat(quat) @ _FLIP  # wrist rotation (flip is its own inverse)
        pitch = np.arcsin(np.clip(r[:, 2, 1], -1.0, 1.0))
        yaw = np.arctan2(-r[:, 0, 1], r[:, 1, 1])
        roll = np.arctan2(-r[:, 2, 0], r[:, 2, 2])
        yaw = np.unwrap(np.concatenate([[yaw_prev], yaw]))[1:]
        return np.concatenate([pos, yaw[:, None], pitch[:, None], roll[:, None]], axis=1)

    def set_gripper(self, width_m: float) -> None:
        """Gripper width command (m). A width at or below the object's grip width keeps
        squeezing at the grasp force; a wider one asks for a release (see release())."""
        width_m = float(width_m)
        if not np.isfinite(width_m):
            raise ValueError("gripper width must be finite")
        if width_m > self.obj.grip_width + 1e-3:
            self.release()
        self._grip_target = float(np.clip(width_m, 0.0, 0.1))

    def set_grasp_force(self, force_n: float) -> None:
        """Squeeze (N) of each pad on the object: sets the pads' friction capacity that
        grip_state() checks the loads against, and the measured width."""
        if force_n <= 0:
            raise ValueError("grasp force must be positive")
        self._grasp_force = float(force_n)

    # --- stepping -------------------------------------------------------------------
    def advance(self, n: int) -> ImuBatch:
        """Step the physics by n IMU samples (n * substeps physics steps) and return the
        n samples of both tips, each stamped with the time of the state it describes.

        The steps run inside MuJoCo's C rollout (no Python per step); the target's
        interpolation is precomputed as the servo targets of every step."""
        n = int(n)
        if n < 0:
            raise ValueError("n must be >= 0")
        if n == 0:
            e = np.empty((0, 6), np.int16)
            self.last_true, self.last_contact_force = np.empty((0, 12)), np.empty(0)
            self.last_sensors = np.empty((0, self.model.nsensordata))
            return ImuBatch(np.empty(0), e, e.copy())
        m, d, k = self.model, self.data, self.cfg.substeps
        nstep = n * k
        mujoco.mj_getState(m, d, self._state0, _STATE)
        mujoco.mj_getState(m, d, self._ctrl0, _CTRL)
        ctrl = np.repeat(self._ctrl0[None], nstep, axis=0)
        if self._t_to > self.time:
            ts = self.time + self.physics_dt * np.arange(nstep)
            a = np.clip((ts - self._t_from) / (self._t_to - self._t_from), 0.0, 1.0)[:, None]
            q1 = self._tgt_quat if np.dot(self._tgt_quat, self._from_quat) >= 0 else -self._tgt_quat
            quat = self._from_quat + a * (q1 - self._from_quat)  # nlerp: each step turns little
            quat /= np.linalg.norm(quat, axis=1, keepdims=True)
            pos = self._from_pos + a * (self._tgt_pos - self._from_pos)
            ctrl[:, :6] = self._joint_targets(pos, quat, d.ctrl[3])
            self._cmd_pos, self._cmd_quat = pos[-1].copy(), quat[-1].copy()
        self._per_step_inputs(ctrl)
        state, sens = mujoco_rollout.rollout(
            m, d, self._state0[None], ctrl[None], control_spec=_CTRL,
            initial_warmstart=d.qacc_warmstart[None].copy(),
        )
        mujoco.mj_setState(m, d, state[0, -1], _STATE)
        mujoco.mj_setState(m, d, ctrl[-1], _CTRL)
        # sensors, contacts and derived quantities at the new state; its qacc warm-starts
        # the next advance, as mj_step's own warm start would
        mujoco.mj_forward(m, d)
        d.qacc_warmstart[:] = d.qacc
        # Sensors of a step describe the state at its start, so the first substep of each
        # sample reads the state at exactly t_i = i * imu_dt, whatever `substeps` is.
        first = slice(0, nstep, k)
        raw = sens[0, first, self._s_imu:self._s_imu + 12]
        t = state[0, first, 0] - self.physics_dt
        left = self._imu["left"].measure(raw[:, 0:3], raw[:, 3:6])
        right = self._imu["right"].measure(raw[:, 6:9], raw[:, 9:12])
        self.last_true = raw  # (n, 12) ideal accel+gyro of left then right, chip frames, SI
        # (n,) privileged object-board contact force (N) of each sample
        self.last_contact_force = np.linalg.norm(sens[0, first, self._s_touch + 1:self._s_touch + 4], axis=1)
        self.last_sensors = sens[0, first]  # (n, nsensordata) every sensor of each sample
        return ImuBatch(t, left, right)

    def _per_step_inputs(self, ctrl: np.ndarray) -> None:
        """Fill per-step inputs beyond the arm's (ctrl: (nstep, control-state size), the
        arm's six servo targets in its first columns). The slot world has none; a world
        with actuated fingers ramps their targets here."""

    # --- readings -------------------------------------------------------------------
    def ee_pose(self) -> tuple[np.ndarray, np.ndarray]:
        d = self.data
        return d.xpos[self._b_wrist].copy(), d.xquat[self._b_wrist].copy()

    def ee_target(self) -> tuple[np.ndarray, np.ndarray]:
        return self._tgt_pos.copy(), self._tgt_quat.copy()

    def gripper_width(self) -> float:
        """Measured width between the pad faces (m)."""
        # the fingers close by the pads' squeeze (F / k_n each); the grasp's own normal
        # deflection moves both pads together and leaves the width unchanged
        return float(self.obj.grip_width - 2 * self._grasp_force / self.cfg.tip.k_normal)

    def gripper_command(self) -> float:
        return float(self._grip_target)

    def wrench(self, noisy: bool = True) -> np.ndarray:
        """(6,) external force (N) and torque (N m, about the flange) that the world applies
        to the tool below the F/T sensor, gripper frame, tared at grasp (so the held
        object's weight reads zero). `noisy` adds the sensor's white noise (seeded per
        episode; WorldConfig.ft_noise_*); noisy=False is the true value."""
        s = self.data.sensordata[self._s_ft:self._s_ft + 6]
        w = -(s - self._tare)
        if noisy:
            w = w + self._ft_rng.normal(size=6) * self._ft_sigma
        return w

    def in_contact(self) -> bool:
        """Whether the object touches the board (the only collision pair in the scene)."""
        return self.data.ncon > 0

    def contact_force(self) -> float:
        """Magnitude (N) of the net object-board contact force (the privileged contact
        sensor, at the current state)."""
        return float(np.linalg.norm(self.data.sensordata[self._s_touch + 1:self._s_touch + 4]))

    def grip_state(self) -> dict:
        """Per-tip pad loads against the pads' friction capacity: a load needing more
        tangential force than mu x normal force would slip in reality ("slipping").
        From the grasp deflection (u, theta): tip i is displaced by u + theta x c_i, so its
        springs carry K_t (u + theta x c_i) on top of the squeeze."""
        q = self.data.qpos[self._q_grasp:self._q_grasp + 6]
        u, th = q[:3], q[3:]
        t = self.cfg.tip
        kt = np.array([t.k_shear, t.k_normal, t.k_shear])
        c = self.obj.grip_width / 2 + t.thickness / 2
        out, margin = {}, np.inf
        for side, sg in (("left", 1.0), ("right", -1.0)):
            f = kt * (u + sg * c * np.array([-th[2], 0.0, th[0]]))  # u + theta x (0, +-c, 0)
            fn = self._grasp_force + sg * f[1]  # the grasp displaced towards +y loads the left pad
            ft = float(np.hypot(f[0], f[2]))
            out[side] = {"normal": float(fn), "tangential": ft}
            margin = min(margin, self.cfg.grip_mu * fn - ft)
        out["margin"] = float(margin)
        out["slipping"] = bool(margin < 0)
        return out

    def grasp_deflection(self) -> np.ndarray:
        """(6,) the grasp's deflection on the tips' springs: translation (m) and rotation
        (rad) of object + tips relative to the fingers, gripper axes, about the TCP."""
        return self.data.qpos[self._q_grasp:self._q_grasp + 6].copy()

    def privileged(self) -> dict:
        """True state for demonstrators, recorders and tests (never for the policy)."""
        d = self.data
        bottom = d.site_xpos[self._site_bottom].copy()
        p_tcp, q_tcp = self.ee_pose()
        grip = self.grip_state()
        return {
            **{k: v for k, v in self._episode.items() if k != "grasp_offset"},
            "grasp_offset": self._episode["grasp_offset"].copy(),
            "slot_pos": self._slot_pos.copy(),
            "slot_quat": self._slot_quat.copy(),
            "slot_opening": np.array(self.obj.opening),
            "object_pos": d.xpos[self._b_obj].copy(),
            "object_quat": d.xquat[self._b_obj].copy(),
            "object_bottom": bottom,
            **evaluate(self.obj, self._slot_pos, self._slot_quat, bottom, p_tcp, q_tcp),
            "contact": self.in_contact(),
            "contact_force": self.contact_force(),
            "wrench_true": self.wrench(noisy=False),  # the F/T reading without its noise
            "grip_margin": grip["margin"],  # N: mu x normal - tangential, worst pad
            "slipping": grip["slipping"],  # a real grasp would slip under this load
            "grasped": bool(self._grasped),
            "release_ignored": bool(self._release_ignored),
        }

    # --- camera ---------------------------------------------------------------------
    def render(self) -> np.ndarray:
        """(H, W, 3) uint8 image of the wrist camera."""
        if self._renderer is None:
            try:
                self._renderer = mujoco.Renderer(self.model, self.cfg.image_height, self.cfg.image_width)
            except Exception as exc:  # mujoco picked its GL backend when first imported
                raise RuntimeError(
                    f"cannot create the wrist camera's GL context (MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}): "
                    "on a headless machine set MUJOCO_GL=egl (or osmesa) before anything imports mujoco, "
                    "or import trantac.sim first; or run with render disabled (WorldConfig(render=False))"
                ) from exc
        self._renderer.update_scene(self.data, camera="wrist")
        return self._renderer.render()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
