"""Every `trantac` command answers bad input in one line on stderr with exit code 2, no
traceback, and leaves nothing behind where it would have written.

Each case runs `trantac.cli.main.main` in process from an empty working directory (the
fixtures live elsewhere), so a command that creates its store, figure or run directory
before it fails shows up as a new path there; one case runs the installed entry point in
a subprocess to see exactly what a user sees.
"""

import os
import pickle
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

pytest.importorskip("zarr")


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """A one-episode store, copies of it with damaged metadata or a lost chunk, a policy,
    the same policy with pickled or unreadable weights, and a port another socket holds."""
    import zmq

    from tests.runtime.test_deploy import save_tiny_policy
    from trantac.data.synthetic_episodes import SynthConfig, write_synthetic
    from trantac.data.writer import EpisodeStore

    base = tmp_path_factory.mktemp("inputs")
    store = base / "demos.zarr"
    with EpisodeStore(store) as s:
        write_synthetic(s, 1, SynthConfig(duration_s=0.5, image_hw=None))
    no_meta = base / "no_meta.zarr"
    shutil.copytree(store, no_meta)
    (no_meta / "episodes" / "ep_000000" / "zarr.json").unlink()
    lost_chunk = base / "lost_chunk.zarr"
    shutil.copytree(store, lost_chunk)
    shutil.rmtree(lost_chunk / "episodes" / "ep_000000" / "frames" / "ee_pos" / "c")
    policy = save_tiny_policy(base / "policy")
    pickled = base / "pickled"
    pickled.mkdir()
    shutil.copy(policy / "config.json", pickled / "config.json")
    (pickled / "model.safetensors").write_bytes(pickle.dumps({"weights": [1.0, 2.0]}))
    garbled = base / "garbled"
    garbled.mkdir()
    shutil.copy(policy / "config.json", garbled / "config.json")
    (garbled / "model.safetensors").write_bytes(b"\x10\x00\x00\x00\x00\x00\x00\x00not a header")
    ctx = zmq.Context.instance()
    holder = ctx.socket(zmq.PUB)
    port = holder.bind_to_random_port("tcp://127.0.0.1")
    yield {"store": str(store), "no_meta": str(no_meta), "lost_chunk": str(lost_chunk), "policy": str(policy),
           "pickled": str(pickled), "garbled": str(garbled), "busy": f"tcp://127.0.0.1:{port}"}
    holder.close(0)


# (argv with {placeholders} from `inputs`, a word the message must contain)
CASES = [
    ("data info missing.zarr", "does not exist"),
    ("data check missing.zarr", "does not exist"),
    ("data plot missing.zarr --out ep.png", "does not exist"),
    ("data contacts missing.zarr", "does not exist"),
    ("data export missing.zarr lerobot_out", "not a zarr store"),
    ("data info {no_meta}", "data check"),
    ("data plot {lost_chunk} --out ep.png", "damaged"),
    ("data plot {store} --episode 7 --out ep.png", "episode 7"),
    ("data export {store} lerobot_out --episodes 7", "not committed"),
    ("sensor replay {store} --episode 7", "episode 7"),
    ("sensor replay missing.zarr", "does not exist"),
    ("collect --object prism41 --out demos.zarr --episodes 1", "prism41"),
    ("collect --episodes 0 --out demos.zarr", "episodes"),
    ("collect --episodes 1", "--out"),
    ("collect --evaluate-demonstrator --objects prism41 --seeds 1", "prism41"),
    ("teleop --object prism41 --out teleop.zarr", "prism41"),
    ("sim probe --object prism41 --out probe.png", "prism41"),
    ("sim probe --seeds 2 --train-seeds 5 --out probe.png", "train_seeds"),
    ("sim episode --task peg --out episode.png", "peg"),
    ("train --dataset missing.zarr --out run", "missing.zarr"),
    ("train --dataset {store} --episodes 7 --out run", "not committed"),
    ("train --dataset {store} --student-head mlp --out run", "--distill"),
    ("eval exp2 --policy missing_policy --out exp2", "not a policy directory"),
    ("eval exp2 --policy {pickled} --out exp2", "pickle"),
    ("eval exp2 --policy {garbled} --out exp2", "cannot load the policy"),
    ("eval exp2 --policy {policy} --objects prism41 --out exp2", "prism41"),
    ("deploy --policy missing_policy", "not a policy directory"),
    ("deploy --policy {pickled}", "pickle"),
    ("deploy --policy {garbled}", "cannot load the policy"),
    ("demo --workers 0 --out demo", "workers"),
    ("sensor stream --emulate --endpoint {busy} --duration 0.1", "in use"),
    ("sensor stream --bus spi --spi-bus 99 --duration 0.1", "spi"),
    ("sensor receive --endpoint tcp://127.0.0.1 --duration 0.1 --record ring.npz", "endpoint"),
    ("sensor receive --curve-server server.key --duration 0.1", "secret key"),
]


@pytest.mark.parametrize("argv, says", CASES, ids=[c[0][:60] for c in CASES])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(argv, says, inputs, tmp_path, monkeypatch, capsys):
    from trantac.cli.main import main

    monkeypatch.chdir(tmp_path)
    rc = main(argv.format(**inputs).split())
    out, err = capsys.readouterr()
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2, (rc, out, err)
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith("trantac ") or lines[0].startswith("error: "), lines[0]
    assert says in lines[0], lines[0]
    assert not list(tmp_path.iterdir()), f"left behind: {sorted(p.name for p in tmp_path.iterdir())}"


def test_a_user_sees_one_line_from_the_installed_command(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    proc = subprocess.run([sys.executable, "-m", "trantac.cli.main", "data", "info", "missing.zarr"],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.splitlines() == ["trantac data info: error: missing.zarr does not exist: give a store "
                                        "written by `trantac collect`"]


def test_a_bug_keeps_its_traceback(monkeypatch):
    """Only the user's faults are turned into one line: any other exception propagates."""
    import trantac.cli.data as data_cli
    from trantac.cli.main import main

    def broken(args):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(data_cli, "_info", broken)
    with pytest.raises(ZeroDivisionError):
        main(["data", "info", "whatever.zarr"])


def test_ctrl_c_is_exit_130(monkeypatch, capsys):
    import trantac.cli.data as data_cli
    from trantac.cli.main import main

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(data_cli, "_info", interrupted)
    assert main(["data", "info", "whatever.zarr"]) == 130
    assert capsys.readouterr().err.strip() == "trantac data info: interrupted"


@pytest.mark.parametrize("command", ["collect", "train", "eval exp2", "eval exp1", "eval offline", "demo", "deploy", "sim probe",
                                     "sensor receive", "sensor stream"])
def test_every_long_command_has_quiet(command, capsys):
    from trantac.cli.main import main

    assert main([*command.split(), "--help"]) == 0
    assert "--quiet" in capsys.readouterr().out


@pytest.mark.parametrize("raised, says", [
    (SystemExit("trantac collect: --clearance must be mm values in (0, 10), got '20'"),
     "trantac data info: error: --clearance must be mm values in (0, 10), got '20'"),
    (KeyError("episodes [9] are not committed"), None),  # a KeyError of ours is a bug: traceback
    (RuntimeError("a RuntimeError of ours"), None),
])
def test_which_exceptions_are_the_users(raised, says, monkeypatch, capsys):
    """A handler's SystemExit with a message is one line like any UserError (its own
    `trantac CMD:` prefix is not repeated); other exceptions keep their traceback."""
    import trantac.cli.data as data_cli
    from trantac.cli.main import main

    def handler(args):
        raise raised

    monkeypatch.setattr(data_cli, "_info", handler)
    if says is None:
        with pytest.raises(type(raised)):
            main(["data", "info", "whatever.zarr"])
    else:
        assert main(["data", "info", "whatever.zarr"]) == 2
        assert capsys.readouterr().err.splitlines() == [says]
