"""A pool worker ends with its parent: killing a demo or an evaluation does not leave its
trainings and rollouts running on the cores."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

PARENT = textwrap.dedent("""
    import multiprocessing as mp, os, sys, time
    from concurrent.futures import ProcessPoolExecutor
    from trantac.evaluation.workers import die_with_parent

    def job():
        print(os.getpid(), flush=True)
        time.sleep(60)  # a long training, as far as the parent knows

    if __name__ == "__main__":
        init = None if sys.argv[1] == "bare" else die_with_parent
        pool = ProcessPoolExecutor(1, mp_context=mp.get_context("spawn"), initializer=init)
        pool.submit(job)
        time.sleep(60)
""")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def _worker_after_parent_killed(tmp_path, mode: str) -> tuple[int, bool]:
    script = tmp_path / "parent.py"
    script.write_text(PARENT)
    proc = subprocess.Popen([sys.executable, str(script), mode], stdout=subprocess.PIPE, text=True,
                            cwd=tmp_path, start_new_session=True)
    worker = int(proc.stdout.readline())
    proc.send_signal(signal.SIGKILL)  # no chance for the parent to clean up
    proc.wait()
    deadline = time.monotonic() + 5.0
    while _alive(worker) and time.monotonic() < deadline:
        time.sleep(0.1)
    return worker, _alive(worker)


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_a_worker_ends_when_its_parent_is_killed_and_a_bare_one_does_not(tmp_path):
    worker, alive = _worker_after_parent_killed(tmp_path, "watched")
    assert not alive
    worker, alive = _worker_after_parent_killed(tmp_path, "bare")  # what it guards against
    try:
        assert alive
    finally:
        if alive:
            os.kill(worker, signal.SIGKILL)
