"""A scripted demonstrator for the Experiment 1 tasks (fmb_rect, fmb_circle_square, usb,
key): it grasps the object from the table, lifts it, carries it over the hole and inserts
it with the paper's contact strategy at the hole's edge.

Stages: reach (over the object, then down to the grasp pose) -> close (the tips feel the
pads meet the object, the squeeze settles) -> lift -> carry (over the estimated hole, the
object turned to the hole's heading) -> descend (until the touch on the board is felt)
-> search (feel the edge, then step along it: lift off, move by less than the clearance,
touch down again, point by point outwards from the first touch, until at one point the
board is not felt and the object sinks into the opening; where the board gives a little, a
corner over the opening, press harder, then try that point turned by a fraction of a degree
and the points half a step around it; after the whole disc, once more on the grid shifted by
half a step) -> insert (down to the task's depth, yielding to inner walls, backing off
jams) -> hold -> done.

It sees the scene only at reset, to vision-level accuracy (scene.py: the hole 1-2 mm
off). Every later decision comes from the observation: the tips' IMU windows and the
wrist wrench (detect.py), and the measured TCP pose (how far the hand has gone down
since the touch). The touch, the drop and the jams are felt; the simulator's contact
flags and depth are never read. Vision also tells roughly how high the board is: a touch
felt while the object is still well above it is taken for the sensor's noise.

`contact_strategy=False` is the same demonstrator without its touch: it goes straight
down at its estimate and pushes (force-bounded) until it is in, or gives up after
`push_patience` without progress. It measures what the strategy is worth.

`cfg.perturb` disturbs what is executed, never what is recorded (perturb.py): `act`
returns the demonstrator's command, `executed(command)` the command the hand is sent.

Human-like variability, seeded per episode: speeds, pauses, reaction time, the side of the
touch searched first, and a 6-10 Hz tremor of a few micrometres on the target.

`act` returns the absolute target (10,): TCP position (3) + rot6d (6) + finger gap (1).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from trantac.demonstrators.detect import ContactDetector, DetectorConfig, contact_signature
from trantac.demonstrators.perturb import CommandPerturbation, PerturbConfig
from trantac.demonstrators.scene import SceneEstimate, rot_z, wrap, yaw_of
from trantac.demonstrators.scripted import draw_tremor, tremor_at
from trantac.demonstrators.touch_search import SEARCH_PATTERNS, TouchSearch, peck_points
from trantac import geometry as geo

STAGES = ("wait", "reach", "close", "lift", "carry", "descend", "react", "search", "insert", "push", "unjam",
          "hold", "done", "failed")
ARRIVED_M = 0.8e-3  # m: the hand is where it was sent (measured TCP within this of the target)
ARRIVED_RAD = 0.004  # rad: and turned as it was sent
REACH_ABOVE = 15e-3  # m: first move over the object this high above the grasp pose
TURN_SPEED = 0.5  # rad/s: how fast the hand turns about the vertical
PRESS_GAIN = 1.2e-4  # m per N per frame: the z correction of a light press
PRESS_STEP = 1.5e-4  # m per frame: the press correction's limit
SETTLED_M = 0.15e-3  # m: the hand is over the next touch point (laterally) within this
UNLOADED = 0.4  # the press has fallen below this fraction of its set point: the support gives


@dataclass(frozen=True)
class InsertionDemoConfig:
    """Ranges are (low, high) drawn uniformly per episode. SI units."""

    contact_strategy: bool = True
    hole_error: tuple[float, float] = (1.0e-3, 2.0e-3)  # m, |error| of the hole estimate
    grasp_error: tuple[float, float] = (0.0, 0.5e-3)  # m, |error| of where the object is seen
    yaw_error_std: float = 0.003  # rad, heading error by sight (a guess: ~0.2 degrees)
    reach_speed: tuple[float, float] = (25e-3, 40e-3)  # m/s
    lift_speed: tuple[float, float] = (50e-3, 70e-3)
    carry_speed: tuple[float, float] = (60e-3, 80e-3)
    accel: float = 0.3  # m/s^2: speed ramps, so that the grasped object does not ring
    descend_speed: tuple[float, float] = (4e-3, 6e-3)
    search_speed: tuple[float, float] = (4e-3, 6e-3)
    insert_speed: tuple[float, float] = (8e-3, 12e-3)
    press_force: tuple[float, float] = (1.0, 1.5)  # N, the light press while searching
    soft_force: float = 3.0  # N: inserting stops advancing at this push
    max_force: float = 4.0  # N: back off above this (the goal is <= 5 N)
    max_lead: float = 0.6e-3  # m: target at most this far ahead of the hand down the approach
    max_lateral_lead: float = 0.5e-3  # m: and sideways
    # The search touches the board point by point, lifting off between touches: sliding
    # does not move the object's bottom, which sticks to the board while the object turns
    # in the soft grasp (a 4.5 mm slide of the hand left it where it was); off the board
    # it re-centres in the fingers, so each touch is where the hand puts it.
    search_pitch: float = 0.6e-3  # m between touch points: within the clearance plus the rim's rounding
    search_radius: float = 2.6e-3  # m: touch points out to this far from the first touch
    search_lift: float = 0.4e-3  # m above the touch height while moving between points
    transfer_speed: float = 20e-3  # m/s between points, in the air
    peck_speed: float = 6e-3  # m/s down onto each point
    # N of press that says "still on the board" at a point: pressing this hard lets the
    # rim's rounding push a nearly aligned object in (0.6 N missed two-prong entries)
    felt_board: float = 1.0
    # m below the touch height that means "in the opening": a corner dipping into the
    # opening while the other side still rests on the rim sinks the hand ~0.8 mm (the rim's
    # rounding and the object tilting in the soft grasp), a true entry falls freely
    drop_depth: float = 1.5e-3
    # m below the touch height at the felt board that says "partly over the opening": a
    # corner that dips this far (the flat board gives under ~0.2 mm) gets the points half a
    # pitch around it tried next, as a hand that feels the edge give feels around it
    dip_depth: float = 0.2e-3
    dip_press: float = 2.5  # N: where it dips, the hand presses up to this before moving on
    yaw_wiggle: float = 0.005  # rad (0.3 degrees): the turns tried at a dip (about 1.5x the heading's error by sight)
    # the side of the first touch each ring of the search is walked round from: 0 draws it
    # per episode (an operator's habit varies); +1 or -1 fixes it, so that the next touch
    # point is a function of where the hand is relative to the first touch alone (what a
    # policy conditioned on that offset, PolicyConfig.search_anchor, can imitate)
    search_side: float = 0.0
    # "grid": the square grid ring by ring, then again half a pitch over; "random": each
    # point drawn afresh over the disc (touch_search.py), so the next touch is a function of
    # where the opening is seen, not of the touches before it
    search_pattern: str = "grid"
    # m, |offset| of a deliberate grasp off the part's centre along the pads' face (gripper
    # x, the direction the closing fingers do not centre), drawn per episode with a random
    # sign; the demonstrator knows it and carries the part to the hole accordingly. A
    # policy grasps a few millimetres off centre (2-4 mm, traced on usb); demonstrations
    # that all grasp within the sight error (grasp_error) show no carry of an off-centre
    # part. (0, 0): none, and nothing more is drawn.
    grasp_offset: tuple[float, float] = (0.0, 0.0)
    # a touch felt while the object is still this far above the board as seen is no touch
    # (the F/T sensor's noise can cross the threshold in free air): the descent goes on
    touch_window: float = 2.0e-3
    push_patience: float = 3.0  # s without depth progress before a push without feel gives up
    hover_height: float = 4e-3  # m: object bottom above the entrance where the descent starts
    carry_height: float = 12e-3  # m: object bottom above the entrance while carrying
    settle_frames: tuple[int, int] = (7, 9)  # frames the squeeze settles (~0.3 s)
    close_timeout: int = 24  # frames: close without a felt touch after this long
    reaction_frames: tuple[int, int] = (1, 2)
    pause_frames: tuple[int, int] = (0, 2)  # hesitation before the descent and the search
    # frames the hand waits, still and open, before it first moves (an operator taking in
    # the scene). A policy's rollout starts from a still hand; demonstrations that move from
    # their first frame show a still, open hand only where it is about to close on the part.
    start_wait_frames: tuple[int, int] = (0, 0)
    hold_frames: tuple[int, int] = (3, 6)
    extra_depth: float = 1.0e-3  # m pushed beyond the success depth
    jam_frames: int = 12  # frames without depth progress that count as a jam
    jam_lift: float = 0.8e-3  # m lifted to free a jam
    max_jams: int = 4
    tremor_amp: tuple[float, float] = (2e-6, 5e-6)  # m per axis
    tremor_hz: tuple[float, float] = (6.0, 10.0)
    max_time: float = 40.0  # s: give up (the env's time limit)
    detector: DetectorConfig = field(default_factory=DetectorConfig)
    # the disturbance of the executed command while moving in the air (perturb.py; std 0: none)
    perturb: PerturbConfig = field(default_factory=PerturbConfig)

    def __post_init__(self) -> None:
        for name in ("hole_error", "grasp_error", "reach_speed", "lift_speed", "carry_speed", "descend_speed",
                     "search_speed", "insert_speed", "press_force", "settle_frames", "reaction_frames",
                     "pause_frames", "hold_frames", "tremor_amp", "tremor_hz", "start_wait_frames", "grasp_offset"):
            lo, hi = getattr(self, name)
            if not 0 <= lo <= hi:
                raise ValueError(f"{name} must be an ordered non-negative range, got {(lo, hi)}")
        if not self.press_force[1] < self.soft_force <= self.max_force:
            raise ValueError("need press_force < soft_force <= max_force")
        if self.search_pitch <= 0 or self.search_radius < self.search_pitch or self.peck_speed <= 0:
            raise ValueError("search_pitch and peck_speed must be positive, search_radius >= pitch")
        if self.search_pattern not in SEARCH_PATTERNS:
            raise ValueError(f"search_pattern must be one of {SEARCH_PATTERNS}, got {self.search_pattern!r}")
        if self.search_side not in (0.0, 1.0, -1.0):
            raise ValueError(f"search_side must be 0 (drawn), 1 or -1, got {self.search_side}")
        if self.drop_depth <= 0 or self.search_lift <= 0 or self.transfer_speed <= 0:
            raise ValueError("drop_depth, search_lift and transfer_speed must be positive")
        if not 0 < self.dip_depth < self.drop_depth or self.touch_window <= 0:
            raise ValueError("need 0 < dip_depth < drop_depth and touch_window > 0")
        if not self.felt_board <= self.dip_press < self.max_force:
            raise ValueError("need felt_board <= dip_press < max_force")
        if self.hover_height <= 0 or self.carry_height < self.hover_height or self.accel <= 0:
            raise ValueError("need 0 < hover_height <= carry_height and accel > 0")
        if self.max_time <= 0 or self.yaw_error_std < 0:
            raise ValueError("max_time must be positive and yaw_error_std >= 0")


class InsertionDemonstrator:
    """`reset(seed, obs, priv, frame_dt, width)`, then `act(obs, priv, t)` every frame
    until `done`. `events` lists what was felt and when; `stage` is the current stage."""

    def __init__(self, cfg: InsertionDemoConfig | None = None):
        self.cfg = cfg or InsertionDemoConfig()
        self.detector = ContactDetector(self.cfg.detector)

    # ---- episode start -----------------------------------------------------------
    def reset(self, seed: int, obs: dict, priv: dict, frame_dt: float, width: float) -> None:
        c = self.cfg
        self.rng = rng = np.random.default_rng([int(seed), 0xE1])
        # the random search's own stream, so that the episode's other draws stay as they were
        self._search_rng = np.random.default_rng([int(seed), 0x5EA])
        self.scene = SceneEstimate.from_privileged(priv, rng, c.hole_error, c.grasp_error, c.yaw_error_std)
        self._draw_style(rng)
        if c.grasp_offset[1] > 0:  # drawn after every other draw, so that those stay as they were
            offset = float(rng.uniform(*c.grasp_offset) * rng.choice([-1.0, 1.0]))
            self.scene = self.scene.grasped_off_centre(offset)
        pose = np.asarray(obs["observation.state.ee_pose"], dtype=np.float64)
        self.target = pose[:3].copy()  # the hand's intended position, tremor excluded
        self.R = geo.rot6d_to_mat(pose[3:9])
        self.width = max(float(width), self.scene.open_width)
        self.speed = 0.0
        self.dt = float(frame_dt)
        self.t = 0.0
        self.events: list[dict] = []
        self.done = False
        self.contact_pos: np.ndarray | None = None
        self._wf: np.ndarray | None = None
        self._w0 = np.zeros(6)  # the wrench carried in free air (held object's weight)
        self._prev_imu = None
        self._best_drop, self._stall, self._jams = -np.inf, 0, 0
        self._search: TouchSearch | None = None
        self._phase = "move"
        self._pushed = 0
        self._to("wait", self.wait) if self.wait else self._to("reach")
        self._goal = self._reach_goal(above=True)
        self._remaining = 0.0  # m the target still has to go to its goal this frame (0: arrived, or not moving)
        self.perturbation = CommandPerturbation(c.perturb)
        self.perturbation.reset(seed, frame_dt)

    def _draw_style(self, rng: np.random.Generator) -> None:
        c = self.cfg
        u = lambda r: float(rng.uniform(*r))  # noqa: E731
        i = lambda r: int(rng.integers(r[0], r[1] + 1))  # noqa: E731
        self.v = {"reach": u(c.reach_speed), "lift": u(c.lift_speed), "carry": u(c.carry_speed),
                  "descend": u(c.descend_speed), "search": u(c.search_speed), "insert": u(c.insert_speed)}
        self.press = u(c.press_force)
        self.settle, self.reaction, self.hold = i(c.settle_frames), i(c.reaction_frames), i(c.hold_frames)
        self.pauses = [i(c.pause_frames) for _ in range(2)]
        self.tremor = draw_tremor(rng, c.tremor_amp, c.tremor_hz)
        self.search_sign = float(rng.choice([-1.0, 1.0]))  # which side of the touch it tries first
        if c.search_side:  # drawn all the same, so that the other draws do not change
            self.search_sign = float(c.search_side)
        # drawn last, and only when asked for, so that a demonstrator without it draws as before
        self.wait = i(c.start_wait_frames) if c.start_wait_frames[1] > 0 else 0

    # ---- helpers -----------------------------------------------------------------
    def _event(self, name: str, **info) -> None:
        self.events.append({"t": self.t, "name": name, "stage": self.stage, **info})

    def _to(self, stage: str, frames: int = 0) -> None:
        self.stage, self.counter = stage, frames

    @property
    def _down(self) -> np.ndarray:
        return self.R[:, 2]  # +z gripper: the approach axis

    def _reach_goal(self, above: bool) -> np.ndarray:
        s = self.scene
        return s.grasp_pos + (np.array([0.0, 0.0, REACH_ABOVE]) if above else 0.0)

    def _move_to(self, goal: np.ndarray, vmax: float) -> float:
        """Step the target towards `goal` with a speed ramp (accelerate, cruise, brake);
        returns the remaining distance (m)."""
        d = goal - self.target
        n = float(np.linalg.norm(d))
        brake = np.sqrt(2 * self.cfg.accel * n)
        self.speed = min(vmax, brake, self.speed + self.cfg.accel * self.dt)
        step = min(n, max(self.speed, 1e-4) * self.dt)
        if n > 0:
            self.target = self.target + d / n * step
        self._remaining = n - step
        return n - step

    def _turn_to(self, R_goal: np.ndarray) -> float:
        """Turn the target about the vertical towards R_goal's heading; returns the rad left."""
        err = wrap(yaw_of(R_goal) - yaw_of(self.R))
        step = float(np.clip(err, -TURN_SPEED * self.dt, TURN_SPEED * self.dt))
        self.R = rot_z(step) @ self.R
        return abs(err - step)

    def _arrived(self, pos: np.ndarray, R_meas: np.ndarray, R_goal: np.ndarray | None = None) -> bool:
        turned = R_goal is None or abs(wrap(yaw_of(R_goal) - yaw_of(R_meas))) < ARRIVED_RAD
        return float(np.linalg.norm(pos - self.target)) < ARRIVED_M and turned

    def _press_force(self, wrench: np.ndarray) -> float:
        return float(-(wrench[2] - self._w0[2]))  # the board pushes back against the approach

    def _regulate_press(self, wrench: np.ndarray) -> None:
        err = self.press - self._press_force(wrench)
        self.target = self.target + float(np.clip(PRESS_GAIN * err, -PRESS_STEP, PRESS_STEP)) * self._down

    def _limit_lead(self, pos: np.ndarray) -> None:
        """Never command the hand far ahead of where it is: against the arm's impedance this
        bounds the force a caught rim or a jam can build, as a hand that feels resistance
        stops pushing."""
        down, c = self._down, self.cfg
        d = self.target - pos
        lead = float(down @ d)
        if lead > c.max_lead:
            self.target = self.target - (lead - c.max_lead) * down
        side = d - (down @ d) * down
        n = float(np.linalg.norm(side))
        if n > c.max_lateral_lead:
            self.target = self.target - side * (1 - c.max_lateral_lead / n)

    def _lift_goal(self) -> np.ndarray:
        """Straight up until the object's bottom is `carry_height` above the entrance."""
        bottom_z = self.target[2] + float((self.R @ self.scene.object_in_grasp)[2])
        rise = self.scene.hole_pos[2] + self.cfg.carry_height - bottom_z
        return self.target + np.array([0.0, 0.0, max(rise, REACH_ABOVE)])

    def _dropped(self, pos: np.ndarray) -> float:
        """m the hand has gone down since the touch (the object's depth below the rim, by feel)."""
        return float(self._down @ (pos - self.contact_pos))

    def _action(self) -> np.ndarray:
        return np.concatenate([self.target + tremor_at(self.tremor, self.t), geo.mat_to_rot6d(self.R), [self.width]]).astype(np.float32)

    # ---- one frame ---------------------------------------------------------------
    def act(self, obs: dict, priv: dict, t: float) -> np.ndarray:
        """`priv` is accepted for the interface and never read after reset."""
        self.t = float(t)
        left = np.asarray(obs["observation.imu.left"], dtype=np.float64)
        right = np.asarray(obs["observation.imu.right"], dtype=np.float64)
        raw = np.asarray(obs["observation.state.wrench"], dtype=np.float64)
        pose = np.asarray(obs["observation.state.ee_pose"], dtype=np.float64)
        pos, R_meas = pose[:3], geo.rot6d_to_mat(pose[3:9])
        # what the hand goes by: the wrench smoothed over ~2 frames, as a person does not
        # react to the sensor's frame-to-frame noise
        self._wf = raw if self._wf is None else 0.5 * self._wf + 0.5 * raw
        learning = self.stage in ("close", "descend") and self.counter >= 0
        touched = self.detector.update(left, right, raw - self._w0, learn=learning)
        if self.t > self.cfg.max_time and self.stage not in ("hold", "done", "failed"):
            self._event("timeout")
            self._to("failed")
        self._remaining = 0.0
        stage = self.stage
        getattr(self, f"_stage_{self.stage}")(pos, R_meas, self._wf, touched, left, right)
        if self.stage in ("search", "insert", "push", "unjam", "react"):
            self._guard(self._wf)
        self._prev_imu = (left, right)
        self.perturbation.step(stage in self.cfg.perturb.stages and self.stage == stage and self._remaining > 0)
        return self._action()

    def executed(self, command: np.ndarray) -> np.ndarray:
        """The command the hand is sent for `command` (this frame's `act`): with the
        disturbance's offset on the position, the command itself without one."""
        if not self.perturbation.enabled:
            return command
        out = np.array(command, dtype=np.float32, copy=True)
        out[:3] += self.perturbation.offset.astype(np.float32)
        return out

    def _guard(self, wrench: np.ndarray) -> None:
        if np.linalg.norm(wrench[:3] - self._w0[:3]) > self.cfg.max_force:
            self.target = self.target - 2e-4 * self._down

    # ---- stages ------------------------------------------------------------------
    def _stage_wait(self, pos, R_meas, wrench, touched, left, right) -> None:
        self.counter -= 1
        if self.counter <= 0:
            self._to("reach")

    def _stage_reach(self, pos, R_meas, wrench, touched, left, right) -> None:
        left_m = self._move_to(self._goal, self.v["reach"])
        turn_left = self._turn_to(self.scene.grasp_R)
        if left_m > 0 or turn_left > 0 or not self._arrived(pos, R_meas, self.scene.grasp_R):
            return
        if self._goal[2] > self.scene.grasp_pos[2] + 1e-6:  # over the object: now down to it
            self._goal = self._reach_goal(above=False)
            self.speed = 0.0
            return
        self.detector.reset()  # learn the feel of the still hand, then close
        self._to("close", self.cfg.close_timeout)

    def _stage_close(self, pos, R_meas, wrench, touched, left, right) -> None:
        if self.width > 0 and self.counter >= 0:
            if self.detector.armed:
                self.width = 0.0  # the fingers stop on the object and squeeze at their limit
                self._event("close_command")
                # learn the feel of the fingers moving too: their start is no touch
                self.detector.reset()
            return
        if self.counter < 0:  # the pads are on: let the squeeze settle
            self.counter += 1
            if self.counter == 0:
                self._w0 = self._wf.copy()
                self._goal = self._lift_goal()
                self.speed = 0.0
                self._to("lift")
            return
        if touched:
            self._event("closing", imu_score=self.detector.score, imu_peak_sigma=self.detector.peak)
        elif self.counter > 0:
            self.counter -= 1
            return
        else:
            self._event("closing_not_felt")
        self._to("close", -self.settle)

    def _stage_lift(self, pos, R_meas, wrench, touched, left, right) -> None:
        weight = float(np.linalg.norm(wrench[:3] - self._w0[:3]))
        if not any(e["name"] == "lift_off" for e in self.events) and weight > self.cfg.detector.force_n * 0.3:
            self._event("lift_off", weight_n=weight)
        if self._move_to(self._goal, self.v["lift"]) > 0 or not self._arrived(pos, R_meas):
            return
        self._w0 = self._wf.copy()  # the held object's weight, as the hand feels it in the air
        self._R_carry = self.scene.carry_rotation(self.R)
        self._goal = self.scene.tcp_over_hole(self._R_carry, self.cfg.hover_height)
        self.speed = 0.0
        self._to("carry")

    def _stage_carry(self, pos, R_meas, wrench, touched, left, right) -> None:
        # first over the hole at the carry height, then down to the hover height
        high = self.scene.tcp_over_hole(self._R_carry, self.cfg.carry_height)
        goal = high if np.linalg.norm((high - self.target)[:2]) > 1e-6 else self._goal
        remaining = self._move_to(goal, self.v["carry"])
        turn_left = self._turn_to(self._R_carry)
        if remaining > 0 or turn_left > 0 or goal is high or not self._arrived(pos, R_meas, self._R_carry):
            return
        self._w0 = self._wf.copy()
        self.detector.reset()
        self._to("descend", self.pauses[0])

    def _stage_descend(self, pos, R_meas, wrench, touched, left, right) -> None:
        if self.counter > 0:  # a moment of hesitation over the hole
            self.counter -= 1
            self.detector.reset()
            return
        height = self._height_over_board(pos)
        if touched and height > self.cfg.touch_window:
            self._event("false_touch", height_m=height, force=self.detector.force)
            self.detector.reset()
            touched = False
        if touched:
            sig = contact_signature(left, right, *(self._prev_imu or (left, right)))
            self._event("touch", imu_score=self.detector.score, imu_peak_sigma=self.detector.peak,
                        force=self.detector.force, imu=sig)
            self.contact_pos = pos.copy()
            self._to("react", self.reaction)
        self.target = self.target + self.v["descend"] * self.dt * self._down

    def _stage_react(self, pos, R_meas, wrench, touched, left, right) -> None:
        if self.counter > 0:  # the hand keeps going until the reaction arrives
            self.target = self.target + self.v["descend"] * self.dt * self._down
            self.counter -= 1
            return
        # back to the touch height, then press lightly
        self.target = self.target - self._down * float(self._down @ (self.target - self.contact_pos))
        if not self.cfg.contact_strategy:
            self._to("push")
            return
        c = self.cfg
        # on a grid along the hole's x, y in the world's horizontal plane
        axes = self.scene.hole_R[:2, :2]
        if c.search_pattern == "random":
            self._search = TouchSearch.random(self.contact_pos[:2], axes, c.search_pitch, c.search_radius,
                                              c.yaw_wiggle, self._search_rng)
        else:
            self._search = TouchSearch(self.contact_pos[:2], axes, c.search_pitch, c.search_radius,
                                       self.search_sign, c.yaw_wiggle)
        self._phase = "move"
        self._to("search", -self.pauses[1])

    def _height_over_board(self, pos: np.ndarray) -> float:
        """m of the object's bottom above the board's top face as seen (vision's estimate)."""
        return float(pos[2] + (self.R @ self.scene.object_in_grasp)[2] - self.scene.hole_pos[2])

    def _stage_search(self, pos, R_meas, wrench, touched, left, right) -> None:
        if self.counter < 0:  # pressing on the edge, feeling it, before moving on
            self._regulate_press(wrench)
            self.counter += 1
            return
        if self._dropped(pos) > self.cfg.drop_depth:
            self._event("opening_found", searched_m=float(np.linalg.norm(pos[:2] - self.contact_pos[:2])),
                        jolt=self.detector.jolt(left, right), point=self._search.index)
            self._to("insert")
            return
        search = self._search
        if search.exhausted:
            if not search.second_pass_left:
                self._event("opening_not_found")
                self._to("failed")
                return
            self._event("search_staggered", points=len(search.points))  # the whole disc felt flat
            search.queue_staggered()  # again, half a pitch over
        getattr(self, f"_search_{self._phase}")(pos, wrench)
        self._limit_lead(pos)

    def _height(self, above: float) -> float:
        """World z of the target `above` m over the touch height (the approach is down)."""
        return float(self.contact_pos[2] + above)

    def _search_move(self, pos, wrench) -> None:
        """Off the board and over to the next point."""
        x, y, dyaw = self._search.current
        goal = np.array([x, y, self._height(self.cfg.search_lift)])
        self.R = rot_z(dyaw) @ self._R_carry  # a turn of a fraction of a degree: one frame
        self.speed = self.cfg.transfer_speed  # short hops: no ramp
        left = self._move_to(goal, self.cfg.transfer_speed)
        settled = np.linalg.norm((pos - self.target)[:2]) < SETTLED_M and pos[2] > self._height(0.0)
        if left <= 0 and settled and self._press_force(wrench) < UNLOADED * self.press:
            self._phase = "down"

    def _search_down(self, pos, wrench) -> None:
        """Down onto the point until the board is felt (next point) or it gives (the opening)."""
        c = self.cfg
        press = self._press_force(wrench)
        dipped = self._dropped(pos) > c.dip_depth
        if press > c.felt_board and not (dipped and press < c.dip_press):
            if dipped:
                index, added = self._search.index, self._search.refine_around_current()
                if added:
                    self._event("dip", point=index, added=added)
            self._search.advance()
            self._phase = "move"
            return
        self.target = self.target + self.cfg.peck_speed * self.dt * self._down

    def _stage_insert(self, pos, R_meas, wrench, touched, left, right) -> None:
        c = self.cfg
        f = float(np.linalg.norm(wrench[:3] - self._w0[:3]))
        self.target = self.target + self.v["insert"] * self.dt * max(0.0, 1.0 - f / c.soft_force) * self._down
        lateral = wrench[:2] - self._w0[:2]  # gripper frame
        if self.detector.lateral(wrench - self._w0):  # an inner wall: move off it, as a hand yields
            away = self.R @ np.array([lateral[0], lateral[1], 0.0])
            self.target = self.target + 0.2e-3 * away / max(np.linalg.norm(away), 1e-9)
        self._limit_lead(pos)
        self._check_depth(pos, f)

    def _stage_push(self, pos, R_meas, wrench, touched, left, right) -> None:
        """No contact strategy: straight down at the estimate, force-bounded, until in."""
        self.target = self.target + self.v["insert"] * self.dt * self._down
        self._limit_lead(pos)
        drop = self._dropped(pos)
        if drop >= self.scene.success_depth + self.cfg.extra_depth:
            self._event("inserted", depth_felt=drop)
            self._to("hold", self.hold)
            return
        if drop > self._best_drop + 1e-4:
            self._best_drop, self._pushed = drop, 0
        self._pushed += 1
        if self._pushed * self.dt > self.cfg.push_patience:
            self._event("gave_up_pushing", depth_felt=drop)
            self._to("failed")

    def _check_depth(self, pos: np.ndarray, force: float) -> None:
        c = self.cfg
        drop = self._dropped(pos)
        if drop >= self.scene.success_depth + c.extra_depth:
            self._event("inserted", depth_felt=drop)
            self._to("hold", self.hold)
            return
        if drop > self._best_drop + 1e-4:
            self._best_drop, self._stall = drop, 0
            return
        self._stall += 1
        if self._stall >= c.jam_frames and force > 0.5 * c.soft_force:
            self._jams += 1
            self._event("jam", depth_felt=drop, force=force)
            self._stall = 0
            self._to("failed" if self._jams > c.max_jams else "unjam", 4)
            self._resume_search = self.cfg.contact_strategy and self._jams >= 2

    def _stage_unjam(self, pos, R_meas, wrench, touched, left, right) -> None:
        if self.counter > 0:  # lift a little: the object straightens in the soft grasp
            self.target = self.target - self.cfg.jam_lift / 4 * self._down
            self.counter -= 1
            return
        self._best_drop = -np.inf
        if getattr(self, "_resume_search", False) and self._dropped(pos) < self.cfg.drop_depth:
            # wedged on the rim, not in: back to the touch height and on to the next leg
            self.target = self.target - self._down * float(self._down @ (self.target - self.contact_pos))
            self._resume_search = False
            self._event("search_resumed", point=self._search.index)
            self._phase = "move"
            self._to("search")
            return
        self._to("insert")

    def _stage_hold(self, pos, R_meas, wrench, touched, left, right) -> None:
        self.counter -= 1
        if self.counter <= 0:
            self._to("done")
            self.done = True

    def _stage_done(self, *args) -> None:
        self.done = True

    def _stage_failed(self, *args) -> None:
        self.done = True


__all__ = ["InsertionDemoConfig", "InsertionDemonstrator", "STAGES", "peck_points"]
