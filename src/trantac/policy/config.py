"""Typed, self-validating configuration of the TranTac diffusion policy.

Axis letters used across trantac.policy: B batch, To observation steps, Ta action steps
(the chunk), W IMU window (samples), C channels, H, W image height and width (the image
W is never confused with the IMU W: images are always written (C, H, W)).

Two presets, built by `make_config(variant, preset)`:
- `cpu` (the defaults of PolicyConfig): the paper's structure shrunk to train in minutes
  on two cores and to infer an action chunk in well under 10 ms with DDIM.
- `paper`: the paper's network: ResNet-18 (GroupNorm) with 512-d features, fusion and
  conditioning at 512, U-Net down_dims 256/512/1024 (PAPER_CHANGES: what differs).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, fields
from typing import Any

from trantac.sensing.timing import IMU_WINDOW

# Which observation keys each variant reads. `proprio` (end-effector pose only) is the
# "policy trained without tactile input" control of Experiment 2; every variant also
# conditions on the end-effector pose, as in the paper.
IMU_KEYS = ("observation.imu.left", "observation.imu.right")
IMAGE_KEY = "observation.image.wrist"
POSE_KEY = "observation.state.ee_pose"
WRENCH_KEY = "observation.state.wrench"
GRIPPER_KEY = "observation.state.gripper"
ACTION_KEY = "action"
WAYPOINT_KEY = "target.waypoint_pos"  # a training label, never observed at run time
# PolicyConfig.search_anchor: computed from the pose history (trantac.sensing.anchor), by
# the dataset in training and by the runner at run time, never read from a sensor
ANCHOR_KEY = "observation.state.search_anchor"

VARIANTS = {
    "trantac": {"vision": True, "imu": True, "force": False},
    "vision": {"vision": True, "imu": False, "force": False},
    "vision_force": {"vision": True, "imu": False, "force": True},
    "tactile": {"vision": False, "imu": True, "force": False},
    "proprio": {"vision": False, "imu": False, "force": False},
}
PRESETS = ("paper", "cpu")
SAMPLERS = ("ddpm", "ddim", "consistency")
DENOISERS = ("unet", "mlp")


@dataclass
class PolicyConfig:
    """Everything that fixes the network's shape and its diffusion process.

    The defaults are the `cpu` preset's network for the `trantac` variant; `make_config`
    builds the presets. Stored as config.json beside model.safetensors;
    `from_dict(to_dict())` round-trips.
    """

    variant: str = "trantac"
    preset: str = "cpu"
    # Horizons and shapes (contract of DESIGN.md).
    obs_horizon: int = 2  # To
    action_horizon: int = 16  # Ta
    action_dim: int = 10  # pos (3) + rot6d (6) + gripper width (1)
    pose_dim: int = 9  # pos (3) + rot6d (6)
    wrench_dim: int = 6
    # W: IMU samples per window. The cpu preset's window reaches 5 frames (208 ms) back:
    # with one frame the touch that decides the slide direction had left the window by
    # the time the slide began (3-4 frames later), and 40 demonstrations could not teach
    # the network to remember it through the pose alone.
    imu_window: int = 5 * IMU_WINDOW
    imu_channels: int = 6
    # Learn action positions relative to the latest observed end-effector position. The
    # absolute targets span the workspace (centimetres) while corrections are fractions
    # of a millimetre; relative targets give the diffusion head that precision. The
    # runner still returns absolute targets. Rotation and gripper stay absolute.
    relative_position: bool = True
    # Express those relative positions (the action targets, and the conditioning xyz of
    # every observation step) in the latest end-effector frame instead of the world frame.
    # The slot's yaw is drawn at random (+-0.6 rad) and the gripper is aligned with it, so
    # in the world frame the correction a touch calls for turns with the yaw; in the
    # gripper frame, which the IMUs are fixed to, it does not, and 40 demonstrations need
    # not learn the rotation.
    ee_frame: bool = True
    # Model each chunk row's position as the step from the row before (row 0: from the
    # latest observed position) instead of the offset from the latest position. All rows
    # then share one small scale (a frame's motion, ~0.2 mm) so the rows that are executed
    # first are modelled with the finest resolution; offsets grow along the chunk to
    # several mm, and a normaliser shared by the rows left the first ones biased.
    incremental_position: bool = True
    # Model the action's height (world z) as the absolute target instead of a step (world
    # frame only: needs ee_frame=False). The action normaliser maps the demonstrations'
    # range to [-1, 1] and the sampler clips there, so a target below every demonstrated
    # height cannot be sampled: a grasping policy whose relative steps carried the hand on
    # down through the grasp height (the same 1 mm step is in the data at every height)
    # can only ask for heights the demonstrations went to. The lateral position stays
    # relative and incremental (the part's and the port's place is the camera's to find).
    absolute_height: bool = False
    # Clamp every absolute target's height (world z) from below at the lowest action
    # height of the training data (a floor the trainer fits with the normaliser and the
    # checkpoint keeps). Relative steps keep their resolution, but a policy that comes
    # down through the grasp height cannot go on past any height the demonstrations went
    # to. Modelling the height absolutely (above) bounds it as well, at the price of the
    # step's resolution: on usb such a policy hovered 2-12 mm above the grasp.
    height_floor: bool = False
    # The same from above: clamp every target's height at the highest action height of
    # the training data. Relative steps with a small upward bias add up: usb vision
    # policies crept 6-10 mm above the demonstrated carry height near the port, where the
    # wrist camera sees the port from further than in any demonstration, and hovered there.
    height_ceiling: bool = False
    # Condition on the latest step's world x, y too (world frame only: needs
    # ee_frame=False). Where the slot is placed at random (Experiment 2) absolute xy says
    # nothing about the task (docs/findings.md, "Training recipe").
    # Where the board sits in a fixture of the robot's base frame, as in the paper's
    # Experiment 1 (the insertion world draws it +-3 mm about a fixed place, the part
    # +-1.5 mm about its place beside the board), the hand's xy says how far the carry to
    # the port has come to a few millimetres, which a camera whose view the part blocks
    # cannot: without it usb policies stopped 23 mm short of the port or carried the plug
    # 70-139 mm past it.
    absolute_xy: bool = False
    # Condition on the hand's world x, y offset from where it first came down over the
    # fixture: (x, y, z, radius) in the base frame, or None (off). The anchor is the hand's
    # x, y at the first frame where its TCP is below z within radius of (x, y) laterally;
    # from then on the policy sees its offset from it (trantac.sensing.anchor). A touch
    # search laid out around the first touch (the Experiment 1 demonstrator's grid) picks
    # its next point by that offset, which neither the camera nor the latest world xy
    # gives once the board's place is drawn: without it the search's next point depended
    # on history the policy never saw, and usb policies wandered 12 mm on the board. It
    # reads the pose alone, so every variant may have it.
    search_anchor: tuple[float, float, float, float] | None = None
    # Read the tips only once the search anchor is set (needs search_anchor; IMU variants):
    # before it, every IMU window is zeros, in training and at run time alike, as in the
    # no-touch control. The tips are there for the touch on the board; in the grasp and
    # the carry their readings are the hand's own motion and the part's swing, from which
    # a usb TranTac policy read where the carry was and planned moves of 11-13 mm towards
    # the port before it had grasped (the demonstrations move at most 1.8 mm there).
    imu_from_anchor: bool = False
    # Model the action's rotation relative to the latest observed end-effector rotation
    # (R_latest^T R_target, as rot6d) instead of absolute. The slot's yaw, and so the
    # absolute rotation, differs per episode (+-0.6 rad) while the demonstrations never
    # turn the hand: absolute rot6d under a normaliser spanning that range came out a few
    # degrees off at every call, and since each call starts from where the last one left
    # the hand, the errors added up (20 degrees of roll in an 8 s rollout). Relative to
    # the latest rotation "hold it" is the identity, which the head reproduces exactly.
    relative_rotation: bool = True
    # Show the policy the lateral (gripper x, y with ee_frame; world x, y otherwise) motion
    # of its observation steps. Hiding it (False) removes a shortcut: with the motion in
    # view, "keep doing what the last frames did" predicts most training actions, so the
    # network learns to continue any motion, its own drift included, instead of reading the
    # touch (the copycat problem of behaviour cloning with proprioceptive history). The
    # motion along the approach axis (descending or stopped by the board) stays visible.
    lateral_history: bool = False
    # Show the policy the height (the approach axis's coordinate) of its earlier
    # observation steps, i.e. how fast it is descending. False leaves the latest height
    # only, a test of whether a grasping policy that comes down through the grasp height
    # in closed loop copies its own descent: on usb it came down the same way without it
    # (docs/findings.md, "Experiment 1 policies"), so it stays on.
    height_history: bool = True
    # Condition on the measured gripper opening (m) of each observation step too. Off for
    # Experiment 2, whose demonstrations hold the object throughout; on where they grasp
    # (GRASPING_CHANGES).
    gripper_state: bool = False
    image_shape: tuple[int, int, int] = (3, 96, 96)  # (C, H, W)
    # IMU encoder: a per-sample (or per-patch) linear map to imu_dim, then a transformer
    # over the window. imu_patch=1 is the paper's per-sample projection; a patch of p
    # samples is one token (W/p tokens), the cpu preset's 40 a cheaper option for its long
    # window on CPU.
    imu_dim: int = 64
    imu_layers: int = 2
    imu_heads: int = 4
    imu_ff: int = 128
    imu_patch: int = 40
    # Zero the IMUs at the start of each episode, as one tares a force sensor (0: off):
    # every window minus the mean of the `imu_tare` newest samples of the episode's first
    # observation, taken while the robot stands still (PolicyRunner does it at run time,
    # WindowDataset(imu_tare=...) in training). Each chip reads gravity plus a turn-on
    # bias of ~0.1 m/s^2 (drawn anew per episode in simulation), as large as the change
    # the pads' tilt against a slot edge makes (~0.05 m/s^2 pressing, ~0.2 sliding, in
    # the chip x axis on an x touch); after the tare that change, which lasts as long as
    # the press, is what is left. Unlike subtracting each window's own start it survives
    # once the touch has left the window, and unlike bias augmentation it does not teach
    # the network to ignore constant offsets, which is what a tilt looks like within one
    # window. Both presets tare over one frame's samples.
    imu_tare: int = IMU_WINDOW
    # Normalised IMU values pass through asinh so that a contact transient many standard
    # deviations above the sensor noise keeps its sign and shape without saturating.
    imu_asinh: bool = True
    # Take the hand's own acceleration, estimated from the end-effector poses, off the
    # tips' accelerometer channels before the policy sees them (trantac.sensing.motion;
    # WindowDataset in training, PolicyRunner at run time). In free air the tips read the
    # hand's acceleration as plainly as a touch's tilt, a copy of the lateral motion that
    # lateral_history hides from the pose conditioning.
    imu_motion_removal: bool = False
    # Auxiliary touch loss (0: off): a small head on the IMU encoder's tokens alone
    # classifies which way the demonstration moves sideways over the action chunk (none,
    # +x, -x, +y, -y in the end-effector frame; "none" below `touch_aux_threshold` m), and
    # its cross-entropy, times this weight, joins the diffusion loss. The diffusion loss
    # alone gives the IMU encoder a weak, noisy gradient: the touch decides the action on
    # a few frames per episode, and the policy learned to slide in the demonstrated
    # direction on only ~42 % of the touch frames of new episodes, where a logistic
    # regression on the contact transient finds it in 87.5 %. The label comes from the
    # demonstrated actions, so it needs nothing beyond the dataset's samples.
    touch_aux_weight: float = 1.0
    touch_aux_threshold: float = 0.5e-3
    # Auxiliary waypoint loss (0: off; camera variants): a small head on the latest
    # camera frame's features regresses where the demonstration's hand is at its next
    # waypoint (the grasp; after it, the insertion's end: trantac.data.windows.
    # waypoint_positions) relative to the latest position, in the latest end-effector
    # frame, as a Huber loss in units of `waypoint_aux_scale` m. Where the task starts
    # with a reach, the diffusion loss alone barely trains the camera to find the part:
    # the reach is ~2 s of a ~25 s demonstration, and a usb vision policy's planned
    # sideways move at a still start pointed the same way whatever the scene. The
    # label is dense (every frame has one) and comes from the demonstrations.
    waypoint_aux_weight: float = 0.0
    waypoint_aux_scale: float = 0.01
    # The waypoint head's estimate (detached, in units of waypoint_aux_scale) appended to
    # the U-Net's condition (needs the head). The head finds the part (a few mm in closed
    # loop on usb), yet the action head trained beside it descends without moving towards
    # it (12-16 mm off at the grasp height): given the estimate as an input, "where the grasp
    # is from here" is one linear read away instead of buried in the fused features.
    # Detached, so that the diffusion loss cannot trade the estimate's accuracy for its own.
    waypoint_condition: bool = False
    # Vision encoder: "resnet18" (GroupNorm, loads torchvision weights) or "small".
    vision_backbone: str = "small"
    vision_dim: int = 64  # per-frame feature (paper: 512)
    vision_width: int = 32  # channel width of the small backbone
    # The small backbone's stride-2 layers of its four (the rest stride 1) and its spatial-
    # softmax keypoints: 4 and 16 leave a 6 x 6 map of a 96 x 96 image, 3 a 12 x 12 one.
    vision_downsample: int = 4
    vision_keypoints: int = 16
    vision_pretrained: str = ""  # path to a torchvision resnet18 state dict (no download)
    force_dim: int = 64  # paper: MLP to 512
    # Fusion transformer over the modality tokens of all To steps.
    fusion_dim: int = 64
    fusion_layers: int = 1
    fusion_heads: int = 4
    obs_feature_dim: int = 128  # fused tokens -> this (paper: 512), then + ee pose
    # A fused variant (tips or wrist beside the camera) also conditions on the camera's
    # per-frame features directly, as the vision-only variant does, beside the fusion
    # transformer's output: the fused policies grasped less often than the vision-only one
    # (docs/findings.md, "Experiment 1 policies").
    vision_skip: bool = False
    dropout: float = 0.0
    # Conditional 1D U-Net.
    down_dims: tuple[int, ...] = (48, 96)
    kernel_size: int = 5
    n_groups: int = 8
    step_embed_dim: int = 64
    # Diffusion (diffusers schedulers).
    num_train_timesteps: int = 100
    beta_schedule: str = "squaredcos_cap_v2"
    clip_sample: bool = True
    sampler: str = "ddim"  # default sampler for inference
    num_inference_steps: int = 8
    # A consistency student (trantac.training.distill) when > 0: the N of the teacher's
    # DDIM-N trajectories it was distilled along; it samples with the "consistency"
    # sampler in 1..N steps (trantac.policy.consistency). 0: a diffusion policy.
    distill_solver_steps: int = 0
    # The network that predicts the chunk: "unet" (the diffusion policy's) or, for a
    # student only, "mlp" (trantac.policy.mlp_head: a few wide layers, so that a one- or
    # two-step chunk costs a few dozen operations instead of the U-Net's hundreds).
    denoiser: str = "unet"
    mlp_width: int = 512
    mlp_layers: int = 3

    def __post_init__(self) -> None:
        self.image_shape = tuple(int(v) for v in self.image_shape)
        self.down_dims = tuple(int(v) for v in self.down_dims)
        if self.variant not in VARIANTS:
            raise ValueError(f"variant must be one of {sorted(VARIANTS)}, got {self.variant!r}")
        if self.preset not in PRESETS:
            raise ValueError(f"preset must be one of {PRESETS}, got {self.preset!r}")
        if self.sampler not in SAMPLERS:
            raise ValueError(f"sampler must be one of {SAMPLERS}, got {self.sampler!r}")
        if self.vision_backbone not in ("resnet18", "small"):
            raise ValueError(f"vision_backbone must be 'resnet18' or 'small', got {self.vision_backbone!r}")
        if not 1 <= self.vision_downsample <= 4:
            raise ValueError(f"vision_downsample must be in 1..4, got {self.vision_downsample}")
        for name in ("obs_horizon", "action_horizon", "action_dim", "imu_window", "imu_dim", "vision_keypoints",
                     "imu_patch", "fusion_dim", "obs_feature_dim", "num_train_timesteps",
                     "num_inference_steps", "kernel_size", "n_groups", "step_embed_dim"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if len(self.image_shape) != 3 or self.image_shape[0] != 3:
            raise ValueError(f"image_shape must be (3, H, W), got {self.image_shape}")
        if not self.down_dims:
            raise ValueError("down_dims must name at least one level")
        # Each level but the last halves the chunk; it has to come back to Ta exactly.
        factor = 2 ** (len(self.down_dims) - 1)
        if self.action_horizon % factor:
            raise ValueError(f"action_horizon {self.action_horizon} must be divisible by "
                             f"2**(len(down_dims)-1) = {factor}")
        for d in self.down_dims:
            if d % self.n_groups:
                raise ValueError(f"down_dims {self.down_dims} must be divisible by n_groups {self.n_groups}")
        if self.kernel_size % 2 == 0:
            raise ValueError(f"kernel_size must be odd (same padding), got {self.kernel_size}")
        if self.imu_dim % self.imu_heads or self.fusion_dim % self.fusion_heads:
            raise ValueError("imu_dim and fusion_dim must be divisible by their head counts")
        if not 0 <= self.imu_tare <= self.imu_window:
            raise ValueError(f"imu_tare must be in [0, imu_window], got {self.imu_tare}")
        if self.imu_patch > self.imu_window:
            raise ValueError(f"imu_patch {self.imu_patch} exceeds imu_window {self.imu_window}")
        if self.num_inference_steps > self.num_train_timesteps:
            raise ValueError("num_inference_steps cannot exceed num_train_timesteps")
        if self.distill_solver_steps < 0 or self.distill_solver_steps > self.num_train_timesteps:
            raise ValueError(f"distill_solver_steps must be in [0, num_train_timesteps], got {self.distill_solver_steps}")
        if (self.sampler == "consistency") != self.is_student:
            raise ValueError("the consistency sampler is a distilled student's (distill_solver_steps > 0), "
                             "and a student samples with it only")
        if self.is_student and self.num_inference_steps > self.distill_solver_steps:
            raise ValueError(f"a student distilled over {self.distill_solver_steps} solver steps samples in at most "
                             f"that many, got num_inference_steps={self.num_inference_steps}")
        if self.denoiser not in DENOISERS:
            raise ValueError(f"denoiser must be one of {DENOISERS}, got {self.denoiser!r}")
        if self.denoiser == "mlp" and not self.is_student:
            raise ValueError("the mlp denoiser is a distilled student's head (trantac train --distill TEACHER "
                             "--student-head mlp); a diffusion policy trains the U-Net")
        if self.mlp_width < 1 or self.mlp_layers < 1:
            raise ValueError(f"mlp_width and mlp_layers must be >= 1, got {self.mlp_width}, {self.mlp_layers}")
        if self.touch_aux_weight < 0 or self.touch_aux_threshold <= 0:
            raise ValueError("touch_aux_weight must be >= 0 and touch_aux_threshold > 0")
        if self.waypoint_aux_weight < 0 or self.waypoint_aux_scale <= 0:
            raise ValueError("waypoint_aux_weight must be >= 0 and waypoint_aux_scale > 0")
        if self.absolute_height and (self.ee_frame or not self.relative_position):
            raise ValueError("absolute_height is the world z of relative world-frame positions: "
                             "it needs ee_frame=False and relative_position=True")
        if self.vision_skip and not (self.uses_vision and (self.uses_imu or self.uses_force)):
            raise ValueError("vision_skip passes the camera's features around the fusion: it needs a variant "
                             "with the camera and the tips or the wrist")
        if self.absolute_xy and self.ee_frame:
            raise ValueError("absolute_xy is the latest step's world x, y: it needs ee_frame=False")
        if self.search_anchor is not None:
            from trantac.sensing.anchor import check_spec

            self.search_anchor = check_spec(self.search_anchor)
        if self.imu_from_anchor and (self.search_anchor is None or not self.uses_imu):
            raise ValueError("imu_from_anchor zeroes the tips until the search anchor is set: it needs an IMU "
                             "variant with search_anchor")
        if self.waypoint_condition and not self.has_waypoint_head:
            raise ValueError("waypoint_condition needs the waypoint head: a camera variant with waypoint_aux_weight > 0")
        if not 0.0 <= self.dropout < 1.0:
            raise ValueError(f"dropout must be in [0, 1), got {self.dropout}")

    @property
    def is_student(self) -> bool:
        """A consistency student distilled from a diffusion policy (see distill_solver_steps)."""
        return self.distill_solver_steps > 0

    # Which inputs the variant uses.
    @property
    def uses_vision(self) -> bool:
        return VARIANTS[self.variant]["vision"]

    @property
    def uses_imu(self) -> bool:
        return VARIANTS[self.variant]["imu"]

    @property
    def uses_force(self) -> bool:
        return VARIANTS[self.variant]["force"]

    @property
    def has_waypoint_head(self) -> bool:
        """Whether the policy trains the auxiliary waypoint head (a camera variant with
        waypoint_aux_weight > 0); its samples then need WAYPOINT_KEY."""
        return self.uses_vision and self.waypoint_aux_weight > 0

    @property
    def observation_keys(self) -> tuple[str, ...]:
        keys = [POSE_KEY]
        if self.uses_vision:
            keys.append(IMAGE_KEY)
        if self.uses_imu:
            keys.extend(IMU_KEYS)
        if self.uses_force:
            keys.append(WRENCH_KEY)
        if self.gripper_state:
            keys.append(GRIPPER_KEY)
        return tuple(keys)

    @property
    def imu_tokens(self) -> int:
        """Tokens per IMU window (the window is left-padded to a whole number of patches)."""
        return -(-self.imu_window // self.imu_patch)

    def to_dict(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        out["image_shape"] = list(self.image_shape)
        out["down_dims"] = list(self.down_dims)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> PolicyConfig:
        """The config stored in a config.json. Fields of options that trantac no longer
        has (REMOVED_FIELDS) are dropped when they hold what the code now always does;
        a checkpoint trained with one of them on is refused, since it would run wrongly."""
        data = dict(data)
        for name, kept in REMOVED_FIELDS.items():
            stored = data.pop(name, kept)
            if stored != kept:
                raise ValueError(f"this policy was trained with {name}={stored!r}, an option trantac no "
                                 f"longer has (it always runs as {name}={kept!r}); retrain the policy")
        unknown = set(data) - {f.name for f in fields(cls)}
        if unknown:
            raise ValueError(f"unknown PolicyConfig fields: {sorted(unknown)}")
        return cls(**data)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, sort_keys=True)

    def replace(self, **changes: Any) -> PolicyConfig:
        return dataclasses.replace(self, **changes)


# Options that were removed, with the value that is now always in force: the pose
# conditioning relative to the latest step (relative_pose_xy), each tip's six channels as
# one token per tip (imu_view "tips"), no per-window baseline subtraction (imu_baseline).
REMOVED_FIELDS: dict[str, Any] = {"relative_pose_xy": True, "imu_view": "tips", "imu_baseline": 0}

# The paper preset: what differs from the defaults (the cpu preset). It takes the cpu
# preset's action frames and touch handling (tare, auxiliary touch loss) by the same
# argument, unmeasured at this size; its one-frame IMU window is read sample by sample.
PAPER_CHANGES: dict[str, Any] = dict(
    imu_window=IMU_WINDOW, imu_layers=4, imu_ff=256, imu_patch=1,
    vision_backbone="resnet18", vision_dim=512, force_dim=512,
    fusion_dim=512, fusion_layers=2, fusion_heads=8, obs_feature_dim=512, dropout=0.1,
    down_dims=(256, 512, 1024), step_embed_dim=128, num_inference_steps=16, mlp_width=1024, mlp_layers=4,
)
_PRESET_CHANGES = {"cpu": {}, "paper": PAPER_CHANGES}

# Where the demonstrations pick the object up from a table fixed in the robot's base frame
# (Experiment 1: 1-2 s of open approach, then ~20 s holding), the phases differ in what
# the Experiment 2 conditioning hides: the hand's height above the table and the gripper.
# In the gripper frame the conditioning holds the motion alone, and the approach stops
# twice, over the part and at it: the usb vision policy read "slowing, open" as "close"
# and sampled a close on 15 % of the approach frames of its own training episodes
# (`trantac eval offline`), 2.6 % with the world frame's absolute height, and in closed
# loop it closed 20-35 mm above the part. The start yaw is within +-0.1 rad of the
# part's and the board's, so the world frame costs the search little.
GRASPING_CHANGES: dict[str, Any] = dict(ee_frame=False, gripper_state=True)


def make_config(variant: str, preset: str = "cpu", grasping: bool = False, **overrides: Any) -> PolicyConfig:
    """A preset's config for one variant (with GRASPING_CHANGES for demonstrations that
    grasp), with any field overridden."""
    if preset not in PRESETS:
        raise ValueError(f"preset must be one of {PRESETS}, got {preset!r}")
    changes = {**_PRESET_CHANGES[preset], **(GRASPING_CHANGES if grasping else {}), **overrides}
    return PolicyConfig(variant=variant, preset=preset, **changes)


__all__ = ["PolicyConfig", "make_config", "GRASPING_CHANGES", "VARIANTS", "PRESETS", "SAMPLERS", "IMU_KEYS",
           "IMAGE_KEY", "POSE_KEY", "WRENCH_KEY", "GRIPPER_KEY", "ACTION_KEY", "WAYPOINT_KEY"]
