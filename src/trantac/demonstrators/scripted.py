"""A scripted demonstrator that inserts the way the paper's teleoperators did.

The paper's four stages (Sec. IV): (1) move straight down until contact is felt;
(2) localise the contact and slide along the opening, pressing lightly, until the tips
feel the object leave the edge; (3) go down into the opening until the inner wall is
felt, and move off it; (4) resume the downward movement to full depth.

Every transition is triggered by what the robot senses (tip IMU windows, wrist wrench,
measured end-effector pose; see detect.py), never by the simulator's contact flags, so
what it does after a touch is caused by the touch. It may know where the opening is
(the privileged slot pose: a person sees the slot), which decides the slide direction;
that direction is the one the touched edge implies, so the contact transient and the
correction are consistently paired in the data a policy learns from.

Human-like variability, seeded per episode: approach/slide/insert speeds, reaction
time, pauses, and a physiological tremor (6-10 Hz, a few micrometres) on the target.

Works at the 24 Hz frame rate on the env's observation dict (contract keys, no batch or
time dims); `act` returns the absolute target (10,): pos (3) + rot6d (6) + width (1).
Each stage is one method (`_approach`, `_react`, ...); its docstring says what ends it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from trantac.demonstrators.detect import ContactDetector, DetectorConfig, contact_signature

STAGES = ("approach", "react", "localise", "slide", "retry", "enter", "insert", "unjam", "hold", "done", "failed")
FINAL_STAGES = ("done", "failed", "hold")  # stages the time limit no longer interrupts
PRESSING_STAGES = ("slide", "localise", "retry")  # stages on the board: back off above max_force
SEED_SALT = 0x7A11  # the demonstrator's stream of the episode seed, apart from the env's

# The hand's fixed habits (SI units; "frame" is one 24 Hz step).
WRENCH_SMOOTHING = 0.5  # weight of the newest wrist reading: ~2 frames, as a person ignores frame noise
PRESS_STEP_MAX = 1.5e-4  # m per frame: the largest z correction of the light press
FORCE_BACKOFF = 2e-4  # m per frame withdrawn while the wrist force exceeds max_force
LIFT_FRAMES = 4  # frames over which a retry's or an unjam's lift is spread
SLIDE_OVERSHOOT = 2e-3  # m slid past the seen offset before the edge counts as not felt
EASE_LIFT = 5e-5  # m per frame lifted while the object is seen tilting in the grasp
EASE_MAX_FRAMES = 8  # frames of easing off before the slide resumes anyway
EASE_RELEASE = 0.5  # the slide resumes once the tilt is below this fraction of max_tilt
UNLOADED_FRACTION = 0.4  # press below this fraction of the intended press: the support gives way
UNLOADED_FRAMES = 2  # frames the support must stay gone
RINGING_DROP = 0.5  # x depart_drop: with the tips ringing, a drop this big is off the edge
UNLOADED_DROP = 1.5  # x depart_drop: with the support gone, a drop this big is off the edge
BIG_DROP = 2.5  # x depart_drop: a drop this big alone is off the edge (not just tilt)
OVER_OPENING = 0.3e-3  # m of seen offset below which a retry goes in
ENTERED_DEPTH = 0.5  # x success depth: the object is in the opening (enter -> insert)
DEPTH_PROGRESS = 1e-4  # m of new depth that counts as progress against a jam
UNJAM_CENTRED = 0.1e-3  # m of seen offset at which a freed object goes in again
UNJAM_MAX_FRAMES = 8  # frames of re-centring after which it goes in again anyway
CENTRE_MIN_STEP = 1e-6  # m: a smaller seen offset is not corrected
DEFAULT_SUCCESS_DEPTH = 8e-3  # m, when the env does not say


@dataclass(frozen=True)
class DemonstratorConfig:
    """Ranges are (low, high) drawn uniformly per episode. SI units."""

    approach_speed: tuple[float, float] = (3e-3, 6e-3)  # m/s: slow near the board, as people are
    slide_speed: tuple[float, float] = (3e-3, 6e-3)  # m/s
    insert_speed: tuple[float, float] = (6e-3, 10e-3)  # m/s
    reaction_frames: tuple[int, int] = (1, 1)  # 42 ms at 24 Hz before the hand reacts
    # Hesitation before sliding / inserting. Short on purpose: a policy decides from what
    # is in its observation window, and with pauses of up to 4 frames (plus 2 of reaction)
    # the touch that says which way to slide had left the window before the slide began,
    # so the recorded direction did not follow from the recorded observations.
    pause_frames: tuple[int, int] = (0, 1)
    # m, per axis, at the robot: a teleoperated arm low-passes a hand's tens of um to a
    # few. Measured: at 10-40 um the tremor's velocity at touch-down (up to 2.5 mm/s,
    # like the approach itself) scrambled the contact transient (direction decodable in
    # 63 % of touches, vs 95 % at 2-5 um and 97 % without tremor)
    tremor_amp: tuple[float, float] = (2e-6, 5e-6)
    tremor_hz: tuple[float, float] = (6.0, 10.0)  # physiological tremor band
    press_force: tuple[float, float] = (0.6, 1.0)  # N, light press while sliding (less friction, less tilt in the soft grasp)
    max_force: float = 3.0  # N, back off above this (the runtime's limit is 5 N)
    press_gain: float = 1.2e-4  # m per N per frame: the z correction of the light press
    depart_drop: float = 0.4e-3  # m below the contact height that means "off the edge"
    depart_jolt: float = 8.0  # m/s^2 tip ringing that means "off the edge" (detect.py jolt)
    wall_backoff: float = 0.3e-3  # m moved away from an inner wall once felt
    extra_depth: float = 2e-3  # m inserted beyond the success depth
    hold_frames: tuple[int, int] = (3, 6)  # stay still at the end, as a person checks
    soft_force: float = 2.0  # N, wrist force at which inserting stops advancing
    max_lead: float = 0.5e-3  # m, target at most this far ahead of the hand along the approach
    max_lateral_lead: float = 0.35e-3  # m, and sideways (x 4 N/mm arm stiffness ~ 1.4 N)
    jam_frames: int = 12  # frames without depth progress that count as a jam
    jam_lift: float = 1.0e-3  # m lifted to free a jam
    retry_lift: float = 1.5e-3  # m lifted before a second try when no edge was felt
    max_tilt: float = 0.025  # rad of object tilt in the grasp at which the slide pauses
    seen_clearance: float = 0.4e-3  # m: centred this well, the object is seen to be over the opening
    retries: int = 1
    max_time: float = 8.0  # s: give up (a failure that the evaluation counts)
    detector: DetectorConfig = field(default_factory=DetectorConfig)

    def __post_init__(self) -> None:
        for name in ("approach_speed", "slide_speed", "insert_speed", "tremor_amp", "tremor_hz",
                     "press_force", "reaction_frames", "pause_frames", "hold_frames"):
            lo, hi = getattr(self, name)
            if not 0 <= lo <= hi:
                raise ValueError(f"{name} must be an ordered non-negative range, got {(lo, hi)}")
        if self.press_force[1] >= self.max_force:
            raise ValueError("press_force must stay below max_force")
        if self.max_time <= 0 or self.depart_drop <= 0:
            raise ValueError("max_time and depart_drop must be positive")


def _frame(d6: np.ndarray) -> np.ndarray:
    """rot6d (6,) -> (3, 3) rotation (columns: gripper x, y, z in the world)."""
    a, b = np.asarray(d6[:3], float), np.asarray(d6[3:6], float)
    x = a / np.linalg.norm(a)
    y = b - x * (x @ b)
    y /= np.linalg.norm(y)
    return np.stack([x, y, np.cross(x, y)], axis=1)


@dataclass(frozen=True)
class Senses:
    """What the hand goes by in one frame."""

    obs: dict
    priv: dict
    left: np.ndarray  # (W, 6) left tip's IMU window, SI
    right: np.ndarray  # (W, 6)
    wrench: np.ndarray  # (6,) wrist wrench, smoothed over ~2 frames (N, N m)
    pos: np.ndarray  # (3,) measured end-effector position (m)
    touched: bool  # the detector felt a touch this frame

    def correction(self) -> np.ndarray:
        """(2,) m: the opening's offset in the gripper's x-y plane, as a person sees it."""
        return np.asarray(self.priv["correction_gripper"], dtype=np.float64)[:2]


def draw_tremor(rng: np.random.Generator, amp: tuple[float, float], hz: tuple[float, float]) -> list:
    """A hand's physiological tremor for one episode: two sinusoids, each with an amplitude
    (m per axis) and a frequency drawn from the ranges and a random phase per axis."""
    return [(float(rng.uniform(*amp)), float(rng.uniform(*hz)), rng.uniform(0, 2 * np.pi, 3)) for _ in range(2)]


def tremor_at(tremor: list, t: float) -> np.ndarray:
    """(3,) m: the tremor's offset of the hand at time t."""
    out = np.zeros(3)
    for amp, hz, ph in tremor:
        out += amp * np.sin(2 * np.pi * hz * t + ph)
    return out


class ScriptedDemonstrator:
    """`reset(seed, obs, priv, frame_dt, width)`, then `act(obs, priv, t)` every frame
    until `done`. `events` lists what was felt and when; `stage` is the current stage."""

    def __init__(self, cfg: DemonstratorConfig | None = None):
        self.cfg = cfg or DemonstratorConfig()
        self.detector = ContactDetector(self.cfg.detector)
        self._stages = {name: getattr(self, f"_{name}") for name in STAGES}

    # ---- episode start -----------------------------------------------------------
    def reset(self, seed: int, obs: dict, priv: dict, frame_dt: float, width: float) -> None:
        self._draw_variability(seed)
        self.dt = float(frame_dt)
        pose = np.asarray(obs["observation.state.ee_pose"], dtype=np.float64)
        self.rot6d = pose[3:9].copy()
        self.R = _frame(self.rot6d)
        self.target = pose[:3].copy()  # the hand's intended position, tremor excluded
        self.width = float(width)
        self.detector.reset()
        self.stage = "approach"
        self.counter = 0  # frames left in the current stage's wait
        self.events: list[dict] = []
        self.t = 0.0
        self.done = False
        self.success_depth = float(priv.get("success_depth", DEFAULT_SUCCESS_DEPTH))
        self._prev_imu = None
        self._wrench_smooth = None
        self.contact_pos = None
        self.slide_dir = np.zeros(3)
        self.slide_max = 0.0
        self.slid = 0.0
        self.retries_left = self.cfg.retries
        self._best_depth, self._stall = -np.inf, 0
        self._unloaded = 0
        self._easing = False
        self._eased = 0
        self._grasp_tilt = None

    def _draw_variability(self, seed: int) -> None:
        """This episode's speeds, press, reaction, pauses and tremor (the draw order is
        part of the recorded episodes: append new draws at the end)."""
        c = self.cfg
        rng = np.random.default_rng([int(seed), SEED_SALT])
        u = lambda r: float(rng.uniform(*r))  # noqa: E731
        self.v_approach, self.v_slide, self.v_insert = u(c.approach_speed), u(c.slide_speed), u(c.insert_speed)
        self.press = u(c.press_force)
        self.reaction = int(rng.integers(c.reaction_frames[0], c.reaction_frames[1] + 1))
        self.pauses = [int(rng.integers(c.pause_frames[0], c.pause_frames[1] + 1)) for _ in range(2)]
        self.hold = int(rng.integers(c.hold_frames[0], c.hold_frames[1] + 1))
        self.tremor = draw_tremor(rng, c.tremor_amp, c.tremor_hz)

    # ---- one frame ---------------------------------------------------------------
    def act(self, obs: dict, priv: dict, t: float) -> np.ndarray:
        self.t = float(t)
        senses = self._sense(obs, priv)
        stage = self.stage
        if self.t > self.cfg.max_time and stage not in FINAL_STAGES:
            self._event("timeout")
            self._to("failed")
            stage = "failed"
        self._stages[stage](senses)
        if self.stage in PRESSING_STAGES:
            self._guard(senses.wrench)
        self._prev_imu = (senses.left, senses.right)
        return self._action()

    def _sense(self, obs: dict, priv: dict) -> Senses:
        left = np.asarray(obs["observation.imu.left"])
        right = np.asarray(obs["observation.imu.right"])
        raw = np.asarray(obs["observation.state.wrench"], dtype=np.float64)
        pos = np.asarray(obs["observation.state.ee_pose"][:3], dtype=np.float64)
        # the free-motion feel is learnt only while approaching through the air
        touched = self.detector.update(left, right, raw, learn=self.stage == "approach")
        prev = self._wrench_smooth
        self._wrench_smooth = raw if prev is None else (1 - WRENCH_SMOOTHING) * prev + WRENCH_SMOOTHING * raw
        return Senses(obs, priv, left, right, self._wrench_smooth, pos, touched)

    # ---- stages ------------------------------------------------------------------
    def _approach(self, s: Senses) -> None:
        """Straight down at the approach speed. Ends when the detector feels a touch."""
        if s.touched:
            sig = contact_signature(s.left, s.right, *(self._prev_imu or (s.left, s.right)))
            self._event("contact", imu_score=self.detector.score, imu_peak_sigma=self.detector.peak,
                        force=self.detector.force, imu=sig)
            self.contact_pos = s.pos.copy()
            self._to("react", self.reaction)
        self.target += self.v_approach * self.dt * self._approach_axis()  # already on its way

    def _react(self, s: Senses) -> None:
        """The hand keeps going down until the reaction time has passed; then it stops,
        back at the height where the touch was felt. Ends after `reaction` frames."""
        down = self._approach_axis()
        if self.counter > 0:
            self.target += self.v_approach * self.dt * down
            self.counter -= 1
        else:
            self.target -= down * (down @ (self.target - self.contact_pos))
            self._to("localise", self.pauses[0])

    def _localise(self, s: Senses) -> None:
        """Press lightly on the edge for the first pause, then choose the slide: along
        the hand axis of the larger seen offset, towards the opening. Ends after the pause."""
        self._regulate_press(s.wrench)
        if self.counter > 0:
            self.counter -= 1
            return
        corr = s.correction()
        axis = int(np.argmax(np.abs(corr)))
        d = np.zeros(3)
        d[axis] = np.sign(corr[axis])
        self.slide_max = abs(corr[axis]) + SLIDE_OVERSHOOT
        self._event("slide", direction_gripper=d.tolist())
        self.slide_dir = self.R @ d
        self._to("slide")

    def _slide(self, s: Senses) -> None:
        """Slide along the edge, pressing lightly, easing off while the object is seen
        tilting in the grasp. Ends when the object is felt (or seen) off the edge, or
        when it has slid `slide_max` without that (then retry, or fail)."""
        if self._ease_tilt(s):
            self.target -= EASE_LIFT * self._approach_axis()
        else:
            self._regulate_press(s.wrench)
            step = self.v_slide * self.dt
            self.target += step * self.slide_dir
            self.slid += step
        self._limit_lead(s.pos)
        cue, dropped, jolt = self._edge_cue(s)
        if cue is not None:
            self._event("edge_left", slid_m=self.slid, drop_m=dropped, jolt=jolt, cue=cue)
            self._to("enter", self.pauses[1])
        elif self.slid > self.slide_max:
            # a person who slid too far without feeling the drop lifts and tries again
            self._event("edge_not_felt", slid_m=self.slid)
            self._to("retry" if self.retries_left > 0 else "failed", LIFT_FRAMES)
            self.retries_left -= 1

    def _retry(self, s: Senses) -> None:
        """Lift clear of the board, then move over the opening by sight. Ends when the
        seen offset is under OVER_OPENING."""
        if self.counter > 0:
            self.target -= self.cfg.retry_lift / LIFT_FRAMES * self._approach_axis()
            self.counter -= 1
        elif self._centre(s, min_step=0.0) < OVER_OPENING:
            self._event("over_opening")
            self._to("enter")

    def _enter(self, s: Senses) -> None:
        """A moment of hesitation over the opening (the second pause), then down into it
        carefully at the approach speed, pressing lightly until lined up. Ends when the
        object is half the success depth in, or at an inner wall, a jam, or full depth."""
        if self.counter > 0:
            self.counter -= 1
        else:
            self._descend(s, entering=True)

    def _insert(self, s: Senses) -> None:
        """Down to full depth at the insert speed. Ends at success depth + extra_depth
        (hold) or at a jam (unjam)."""
        self._descend(s, entering=False)

    def _unjam(self, s: Senses) -> None:
        """Lift by jam_lift, then re-centre by sight. Ends when centred within
        UNJAM_CENTRED, or after UNJAM_MAX_FRAMES frames of re-centring (insert again)."""
        self._limit_lead(s.pos)
        if self.counter > 0:
            self.target -= self.cfg.jam_lift / LIFT_FRAMES * self._approach_axis()
            self.counter -= 1
            return
        self._centre(s)
        if np.linalg.norm(s.correction()) < UNJAM_CENTRED or self._stall > UNJAM_MAX_FRAMES:
            self._best_depth, self._stall = -np.inf, 0
            self._to("insert")
        self._stall += 1

    def _hold(self, s: Senses) -> None:
        """Stay still, as a person checks. Ends after `hold` frames (done)."""
        self.counter -= 1
        if self.counter <= 0:
            self._to("done")
            self.done = True

    def _done(self, s: Senses) -> None:
        """Inserted and checked; the target stays. Final."""

    def _failed(self, s: Senses) -> None:
        """Gave up (time limit, or no edge felt after the retries). Final."""
        self.done = True

    # ---- what the stages share ---------------------------------------------------
    def _descend(self, s: Senses, entering: bool) -> None:
        """One frame of going into the opening: centre by sight, go down the slower the
        harder it pushes back (not at all past soft_force), yield to an inner wall, and
        watch the depth for success and jams."""
        self._centre(s)
        force = float(np.linalg.norm(s.wrench[:3]))
        if entering and float(np.max(np.abs(s.correction()))) > self.cfg.seen_clearance:
            # felt the drop but not yet lined up: keep pressing lightly while sliding over
            self._regulate_press(s.wrench)
        else:
            v = self.v_approach if entering else self.v_insert  # careful until it is in
            self.target += v * self.dt * max(0.0, 1.0 - force / self.cfg.soft_force) * self._approach_axis()
        if self.detector.lateral(s.wrench):
            self._yield_to_wall(s.wrench)
        depth = float(s.priv["depth"])
        if entering and depth > ENTERED_DEPTH * self.success_depth:
            self._to("insert")
        if depth >= self.success_depth + self.cfg.extra_depth:
            self._event("inserted", depth=depth)
            self._to("hold", self.hold)
        if force > self.cfg.soft_force:
            self._event("jam", depth=depth, force=force)  # pushing hard yet not going in
            self._to("unjam", LIFT_FRAMES)
        else:
            self._jam_check(depth)
        self._limit_lead(s.pos)

    def _yield_to_wall(self, wrench: np.ndarray) -> None:
        """An inner wall pushes sideways: move off it by wall_backoff, as a hand yields."""
        away = self.R @ np.array([wrench[0], wrench[1], 0.0])
        self.target += self.cfg.wall_backoff * away / np.linalg.norm(away)
        if not any(e["name"] == "inner_wall" for e in self.events):
            self._event("inner_wall", lateral_force=float(np.linalg.norm(wrench[:2])))
        self._to("insert")

    def _ease_tilt(self, s: Senses) -> bool:
        """True while the object is seen tilting in the fingers beyond max_tilt (relative
        to the grasp's own tilt before the slide): ease off, let it slip, for at most
        EASE_MAX_FRAMES frames, until the tilt is under EASE_RELEASE x max_tilt."""
        if self._grasp_tilt is None:
            self._grasp_tilt = self._tilt(s)
        tilt = abs(self._tilt(s) - self._grasp_tilt)
        if tilt > self.cfg.max_tilt and self._eased < EASE_MAX_FRAMES:
            self._easing = True
        elif tilt < EASE_RELEASE * self.cfg.max_tilt or self._eased >= EASE_MAX_FRAMES:
            self._easing = False
        self._eased = self._eased + 1 if self._easing else 0
        return self._easing

    def _edge_cue(self, s: Senses) -> tuple[str | None, float, float]:
        """-> (cue, drop m, jolt m/s^2): how the object was found off the edge, or None.
        Felt: the support gives way (force low for UNLOADED_FRAMES) as the hand drops, or
        the tips ring as it drops; a drop alone can be the object tilting in the soft
        grasp, unless it is a big one. Seen: the object's edge has cleared the opening's."""
        c = self.cfg
        dropped = float(self._approach_axis() @ (s.pos - self.contact_pos))
        unloaded = self._press_force(s.wrench) < UNLOADED_FRACTION * self.press
        self._unloaded = self._unloaded + 1 if unloaded else 0
        jolt = self.detector.jolt(s.left, s.right)
        rang = jolt > c.depart_jolt and dropped > RINGING_DROP * c.depart_drop
        felt = (rang
                or (dropped > UNLOADED_DROP * c.depart_drop and self._unloaded >= UNLOADED_FRAMES)
                or dropped > BIG_DROP * c.depart_drop)
        seen = float(np.max(np.abs(s.correction()))) < float(s.priv.get("clearance", c.seen_clearance))
        if felt:
            return ("felt-imu" if rang else "felt-drop"), dropped, jolt
        return ("seen" if seen else None), dropped, jolt

    def _event(self, name: str, **info) -> None:
        self.events.append({"t": self.t, "name": name, "stage": self.stage, **info})

    def _to(self, stage: str, frames: int = 0) -> None:
        self.stage, self.counter = stage, frames

    def _approach_axis(self) -> np.ndarray:
        return self.R[:, 2]  # +z gripper: towards the fingertips, down onto the board

    def _press_force(self, wrench: np.ndarray) -> float:
        return float(-wrench[2])  # the board pushes back against the approach axis

    def _regulate_press(self, wrench: np.ndarray) -> None:
        """Keep a light press on the board: the z correction a hand makes by feel."""
        err = self.press - self._press_force(wrench)
        step = float(np.clip(self.cfg.press_gain * err, -PRESS_STEP_MAX, PRESS_STEP_MAX))
        self.target += step * self._approach_axis()

    def _guard(self, wrench: np.ndarray) -> None:
        if np.linalg.norm(wrench[:3]) > self.cfg.max_force:
            self.target -= FORCE_BACKOFF * self._approach_axis()

    def _tilt(self, s: Senses) -> float:
        """rad between the held object's axis and the gripper's approach axis: what a
        person sees when the object pivots in the soft grasp (privileged object pose)."""
        q = s.priv.get("object_quat")
        if q is None:
            return 0.0
        w, x, y, z = np.asarray(q, float) / np.linalg.norm(q)
        obj_z = np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])
        grip_z = _frame(np.asarray(s.obs["observation.state.ee_pose"], float)[3:9])[:, 2]
        return float(np.arccos(np.clip(abs(obj_z @ grip_z), 0.0, 1.0)))

    def _centre(self, s: Senses, min_step: float = CENTRE_MIN_STEP) -> float:
        """Move over the opening's centre by sight (the privileged slot pose), no faster
        than the sliding speed; returns the seen offset (m) before the move."""
        corr = self.R @ np.array([*s.correction(), 0.0])
        n = np.linalg.norm(corr)
        if n > min_step:
            self.target += corr / n * min(n, self.v_slide * self.dt)
        return float(n)

    def _limit_lead(self, pos: np.ndarray) -> None:
        """Never command the hand far ahead of where it is (max_lead down the approach,
        max_lateral_lead sideways): against the arm's impedance this bounds the force a
        jam or a caught rim can build, as a hand that feels resistance stops pushing."""
        down = self._approach_axis()
        d = self.target - pos
        lead = float(down @ d)
        if lead > self.cfg.max_lead:
            self.target -= (lead - self.cfg.max_lead) * down
        side = d - (down @ d) * down
        n = float(np.linalg.norm(side))
        if n > self.cfg.max_lateral_lead:
            self.target -= side * (1 - self.cfg.max_lateral_lead / n)

    def _jam_check(self, depth: float) -> None:
        """No progress for jam_frames: the object is wedged, tilted in the soft grasp.
        Lift until it comes free (the tips straighten it), re-centre by sight, go again."""
        if depth > self._best_depth + DEPTH_PROGRESS:
            self._best_depth, self._stall = depth, 0
            return
        self._stall += 1
        if self._stall >= self.cfg.jam_frames:
            self._event("jam", depth=depth)
            self._stall = 0
            self._to("unjam", LIFT_FRAMES)

    def _action(self) -> np.ndarray:
        return np.concatenate([self.target + tremor_at(self.tremor, self.t), self.rot6d, [self.width]]).astype(np.float32)
