"""`runtime.deploy`: the dry run (the eval loop on the simulated backends, end to end), the
start-up checklist, and the safe stop on stale data, a fault and a real SIGINT."""

import os
import signal
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _tiny_policy import tiny_policy  # noqa: E402

from trantac.runtime.deploy import ChecklistFailed, DeployConfig, run_deploy  # noqa: E402


def save_tiny_policy(directory: Path, variant: str = "tactile") -> Path:
    from trantac.policy import DiffusionPolicy, save_pretrained
    from trantac.training.synthetic_windows import SyntheticWindowDataset

    pol = DiffusionPolicy(tiny_policy(variant), load_pretrained=False)
    pol.normalizer.fit(SyntheticWindowDataset(8, image_shape=(3, 32, 32)).stats())
    return save_pretrained(pol, directory)


@pytest.fixture(scope="module")
def policy_dir(tmp_path_factory):
    return save_tiny_policy(tmp_path_factory.mktemp("policy"))


@pytest.fixture
def policy(policy_dir):
    from trantac.policy.runner import PolicyRunner

    return PolicyRunner.from_pretrained(policy_dir, num_inference_steps=2)


class Lines(list):
    def __call__(self, line: str) -> None:
        self.append(line)


def test_dry_run_runs_the_eval_loop_and_keeps_the_grasp(policy):
    out = Lines()
    grips = []
    res = run_deploy(DeployConfig(duration_s=0.4), policy, out=out,
                     on_tick=lambda t, loop: grips.append(loop.last_command.gripper))
    assert res.stopped_by in ("duration", "success") and res.clean and res.safe_stop_error is None
    assert [c.name for c in res.checks] == ["robot ready", "tactile stream", "camera frames", "F/T tared",
                                            "workspace box"]
    assert all(c.ok for c in res.checks) and out[0] == "start-up checklist:"
    assert res.stats.policy_calls >= 3 and res.stats.ticks >= 90
    assert np.ptp(grips) < 1e-5  # the policy's gripper channel is pinned to the grasp


def _pause_tactile_after(t_pause):
    def hook(t, loop):
        if t - loop.t0 > t_pause:
            loop.assembler.tactile.paused = True
    return hook


def test_stale_imu_stops_the_run_and_holds(policy):
    res = run_deploy(DeployConfig(duration_s=3.0, stale_stop_s=0.3), policy, out=Lines(),
                     on_tick=_pause_tactile_after(0.2))
    assert res.stopped_by.startswith("stale") and not res.clean
    # the loop held from the moment the data went stale until the stop, 0.3 s later
    assert res.stats.stale_ticks >= 0.25 * 250 and res.stats.duration_s < 1.2


def test_a_robot_fault_stops_the_run(policy):
    def hook(t, loop):
        if t - loop.t0 > 0.2:
            loop.robot.fault = lambda: "joint 3 over torque"
    res = run_deploy(DeployConfig(duration_s=3.0), policy, out=Lines(), on_tick=hook)
    assert res.stopped_by == "fault: joint 3 over torque"
    assert res.stats.duration_s < 0.5


@pytest.fixture
def ctrl_c_handler():
    """Python's own Ctrl-C handler, as in a terminal: a suite that a shell runs in the
    background starts with SIGINT ignored."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_sigint_ends_in_a_safe_stop(policy, ctrl_c_handler):
    held = []

    def hook(t, loop):
        if t - loop.t0 > 0.2 and not held:
            held.append(loop.robot)
            robot_hold = loop.robot.hold
            loop.robot.hold = lambda: (held.append("hold"), robot_hold())
            os.kill(os.getpid(), signal.SIGINT)  # a real Ctrl-C, delivered to this (main) thread
    res = run_deploy(DeployConfig(duration_s=5.0), policy, out=Lines(), on_tick=hook)
    assert res.stopped_by == "Ctrl-C" and "hold" in held
    assert res.stats is not None and res.stats.policy_calls > 0  # what ran before the stop


def test_checklist_stops_before_motion_with_what_to_do(policy):
    out = Lines()
    with pytest.raises(ChecklistFailed, match="workspace box.*outside.*jog the arm") as exc:
        run_deploy(DeployConfig(duration_s=1.0, workspace_center=(1.0, 1.0, 1.0)), policy, out=out)
    assert exc.value.check.name == "workspace box"
    assert not any(line.startswith("running") for line in out)


def test_config_refuses_mixed_and_incomplete_backends():
    with pytest.raises(ValueError, match="one simulated world"):
        DeployConfig(robot="sim", camera="realsense")
    with pytest.raises(ValueError, match="robot-serial"):
        DeployConfig(robot="flexiv", camera="realsense", tactile="stream")
    with pytest.raises(ValueError, match="robot must be"):
        DeployConfig(robot="ur5")


def test_dry_run_of_a_seeing_policy_checks_and_feeds_the_wrist_camera(tmp_path):
    from trantac.policy.runner import PolicyRunner

    policy = PolicyRunner.from_pretrained(save_tiny_policy(tmp_path / "p", "trantac"), num_inference_steps=2)
    seen = []

    def hook(t, loop):
        frame = loop.assembler.camera.latest(t)
        seen.append(None if frame is None else frame.image.shape)
    out = Lines()
    res = run_deploy(DeployConfig(duration_s=0.25), policy, out=out, on_tick=hook)
    assert res.clean and any("camera frames: 32x32" in line for line in out)
    assert seen and all(s == (32, 32, 3) for s in seen)  # rendered at the policy's input size


def test_bench_path_end_to_end_on_faked_vendors_and_an_emulated_imu_stream(tmp_path, monkeypatch):
    """--robot flexiv --camera realsense --tactile stream: the vendor SDKs faked from their
    signatures, the tips' stream real (emulated chips -> ZeroMQ on loopback -> receiver)."""
    import threading

    from tests.runtime import fake_vendors as fv
    from trantac.policy.runner import PolicyRunner
    from trantac.transport.service import emulated_streamers, run_stream
    from trantac.transport.zmq_link import ZmqPublisher

    monkeypatch.setitem(sys.modules, "flexivrdk", fv.flexivrdk_module())
    rs = fv.pyrealsense2_module()
    monkeypatch.setitem(sys.modules, "pyrealsense2", rs)
    pub = ZmqPublisher("tcp://127.0.0.1:0")
    stop = threading.Event()
    streamer = threading.Thread(target=run_stream, args=(emulated_streamers(2), pub.send), kwargs={"stop": stop},
                                daemon=True)
    streamer.start()
    policy = PolicyRunner.from_pretrained(save_tiny_policy(tmp_path / "p", "trantac"), num_inference_steps=2)
    cfg = DeployConfig(robot="flexiv", camera="realsense", tactile="stream", robot_serial="Rizon4s-123456",
                       endpoint=pub.endpoint, workspace_center=(0.5, 0.0, 0.2), duration_s=1.5,
                       startup_wait_s=10.0, stale_stop_s=5.0)  # the wiring, not the watchdog: a loaded
    # machine (the suite runs two tests at once) may starve the emulated stream for 0.5 s
    out = Lines()
    try:
        res = run_deploy(cfg, policy, out=out)
    finally:
        stop.set()
        streamer.join(timeout=5)
        pub.close()
    assert all(c.ok for c in res.checks), out
    assert any("camera frames: 32x32" in line for line in out)
    sends = np.array([t for n, t in fv.CALLS if n == "Robot.SendCartesianMotionForce"])
    # a loaded machine runs far fewer ticks than 250 Hz, but never sends more targets than
    # Flexiv's NRT 1-100 Hz
    assert res.stats.ticks >= 5 and len(sends) >= 2 and np.diff(sends).min() >= 0.99 / 100.0
    assert not any(n == "Gripper.Move" for n, _ in fv.CALLS)  # the grasp was never touched
    names = [n for n, _ in fv.CALLS]
    assert names[-1] in ("Robot.Stop", "pipeline.stop") and "Robot.Stop" in names and "pipeline.stop" in names
    assert res.safe_stop_error is None and res.stopped_by == "duration", res.stopped_by


def test_the_tare_check_refuses_a_torsion_the_limit_would_act_on():
    from types import SimpleNamespace

    from trantac.runtime import LoopConfig
    from trantac.runtime.deploy_checks import tare_check

    class _Robot:
        tared = True
        wrench_point_in_tcp = (0.0, 0.0, -0.12)

        def __init__(self, w):
            self.w = w

        def wrench(self):
            return np.asarray(self.w, float)

    loop_cfg = LoopConfig()
    bench = lambda w: SimpleNamespace(backend=SimpleNamespace(robot=_Robot(w)))  # noqa: E731
    assert tare_check(bench([0.1, 0.0, 0.0, 0.0, 0.0, 0.01]), DeployConfig(), loop_cfg).ok
    bad = tare_check(bench([0.0, 0.0, 0.0, 0.0, 0.0, 0.1]), DeployConfig(), loop_cfg)
    assert not bad.ok and "torsion" in bad.detail
