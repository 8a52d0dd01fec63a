"""What every worker process of the evaluations and demo pipelines does first.

A pool's workers are separate processes: when the parent that hands them jobs is killed
(a SIGTERM from the shell, an out-of-memory kill), a worker in the middle of a training or
a rollout is not told and goes on to the end of its job, holding a core that nobody reads
the result of. `die_with_parent` ends the worker with its parent instead: the kernel's
parent-death signal on Linux, and on every system a daemon thread that checks once a second
whether the process has been handed to a new parent. Whatever a stage had written stays
(checkpoints, finished runs), so a rerun resumes from it.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time

POLL_S = 1.0  # how often the watch thread looks at the parent


def die_with_parent(poll_s: float = POLL_S) -> None:
    """End this process when the process that started it ends (see the module doc)."""
    import multiprocessing as mp

    started_by = mp.parent_process()  # a pool's worker knows its parent's pid from the start
    parent = started_by.pid if started_by is not None and started_by.pid else os.getppid()
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGTERM), 0, 0, 0)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass  # the watch thread below still ends it
    if os.getppid() != parent:  # the parent died before any of this was set up
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(poll_s)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="die-with-parent", daemon=True).start()


def one_thread_worker() -> None:
    """A pool initializer: die with the parent, and one torch thread (a worker per core)."""
    die_with_parent()
    import torch

    torch.set_num_threads(1)


__all__ = ["die_with_parent", "one_thread_worker"]
