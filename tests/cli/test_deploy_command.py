"""`trantac deploy`: the dry run through the CLI, bad input answered in one line with exit
code 2, the bench path up to the vendor SDK (a fake flexivrdk with its E-stop pressed),
and a real Ctrl-C to a running `trantac deploy` process."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
from tests.runtime import fake_vendors as fv  # noqa: E402
from tests.runtime.test_deploy import save_tiny_policy  # noqa: E402

pytest.importorskip("trantac.sim.world")


@pytest.fixture(scope="module")
def policy_dir(tmp_path_factory):
    return str(save_tiny_policy(tmp_path_factory.mktemp("policy")))


def run(argv, capsys):
    from trantac.cli.main import main

    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def one_clean_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def test_dry_run_prints_the_checklist_and_a_summary(policy_dir, capsys):
    rc, out, err = run(["deploy", "--policy", policy_dir, "--duration", "0.3", "--inference-steps", "2"], capsys)
    assert rc == 0, err
    assert "start-up checklist:" in out and out.count("[ok]") == 5
    assert "stopped by" in out.splitlines()[-1]


@pytest.mark.parametrize("extra, says", [
    (["--robot", "sim", "--camera", "realsense"], "one simulated world"),
    (["--workspace-center", "1,2"], "centre must be 3"),
    (["--workspace-center", "a,b,c"], "x,y,z in m"),
    (["--object", "teapot"], "unknown object"),
    (["--duration", "-1"], "duration"),
    (["--robot", "flexiv", "--camera", "realsense", "--tactile", "stream"], "--robot-serial"),
])
def test_bad_input_is_one_line_and_exit_2(policy_dir, capsys, extra, says):
    rc, out, err = run(["deploy", "--policy", policy_dir, *extra], capsys)
    assert rc == 2 and says in one_clean_line(err)


def test_missing_policy_directory(tmp_path, capsys):
    rc, _, err = run(["deploy", "--policy", str(tmp_path / "nope")], capsys)
    assert rc == 2 and "not a policy directory" in one_clean_line(err)


def test_pickled_or_damaged_weights_are_refused_in_one_line(policy_dir, tmp_path, capsys):
    import pickle
    import shutil

    bad = tmp_path / "bad"
    shutil.copytree(policy_dir, bad)
    (bad / "model.safetensors").write_bytes(pickle.dumps({"weights": [1, 2, 3]}))
    rc, _, err = run(["deploy", "--policy", str(bad)], capsys)
    assert rc == 2 and "cannot load the policy" in one_clean_line(err)


BENCH = ["--robot", "flexiv", "--robot-serial", "Rizon4s-123456", "--camera", "realsense", "--tactile", "stream",
         "--workspace-center", "0.5,0,0.2"]


def test_bench_without_the_sdk_names_the_extra(policy_dir, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "flexivrdk", None)
    rc, _, err = run(["deploy", "--policy", policy_dir, *BENCH], capsys)
    assert rc == 2 and "pip install 'trantac[flexiv]'" in one_clean_line(err)


def test_bench_with_the_e_stop_pressed_stops_before_motion(policy_dir, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "flexivrdk", fv.flexivrdk_module())
    fv.BENCH.estop_released = False
    rc, _, err = run(["deploy", "--policy", policy_dir, *BENCH], capsys)
    line = one_clean_line(err)
    assert rc == 2 and "E-stop" in line and "nothing moved" in line
    assert not any(n == "Robot.SendCartesianMotionForce" for n, _ in fv.CALLS)


def test_ctrl_c_to_a_running_deploy_holds_and_exits_130(policy_dir):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")]),
           "OMP_NUM_THREADS": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "trantac.cli.main", "deploy", "--policy", policy_dir,
                             "--duration", "120", "--inference-steps", "2", "--delta", "3"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, cwd=str(ROOT),
                            # as from a terminal: a shell that runs this suite in the background
                            # would hand every child an ignored SIGINT
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 240
        for line in proc.stdout:
            if line.startswith("running") or time.monotonic() > deadline:
                break
        # Soon after the loop starts: a dry run that inserts ends by itself (seen after 2 s of a
        # quiet machine), and a signal after the process has finished tests nothing.
        time.sleep(0.2)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert "stopped by Ctrl-C" in out and "the gripper keeps its grasp" in out
