"""A run killed on its own (SIGTERM, SIGKILL: not Ctrl-C) takes its pool's workers with it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from dressing_sim._pool import SPAWN, worker_pool

# A parent that starts two workers, prints their pids, gives them long tasks and waits.
# (Two, because a forked worker inherits its elder sibling's end of the parent's pipe.)
PARENT = textwrap.dedent(
    """
    import multiprocessing, os, sys, time
    from dressing_sim._pool import worker_pool
    def pid_after(seconds):
        time.sleep(seconds)
        return os.getpid()
    if __name__ == "__main__":
        ctx = multiprocessing.get_context(sys.argv[1])
        pool = worker_pool(2, context=ctx)
        pids = {f.result() for f in [pool.submit(pid_after, 1.0) for _ in range(2)]}
        print(*sorted(pids), flush=True)
        for _ in pids:
            pool.submit(time.sleep, 120)
        time.sleep(120)
    """
)


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    return state != "Z"  # an orphan's zombie waits for a reaper that may never come


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads process states in /proc")
@pytest.mark.parametrize("start", ["spawn", "fork"])
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_workers_leave_when_the_parent_is_killed(
    tmp_path: Path, start: str, sig: signal.Signals
) -> None:
    script = tmp_path / "parent.py"
    script.write_text(PARENT)
    parent = subprocess.Popen(
        [sys.executable, str(script), start], stdout=subprocess.PIPE, text=True
    )
    workers: list[int] = []
    try:
        assert parent.stdout is not None
        workers = [int(pid) for pid in parent.stdout.readline().split()]
        assert len(workers) == 2 and all(_alive(w) for w in workers)
        parent.send_signal(sig)
        parent.wait(timeout=30)
        deadline = time.monotonic() + 30
        while any(_alive(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(_alive(w) for w in workers), "a worker outlived its parent"
    finally:
        parent.kill()
        parent.wait()
        for w in workers:
            if _alive(w):
                os.kill(w, signal.SIGKILL)


def _double(x: int) -> int:
    return 2 * x


def _remember(value: int) -> None:
    global _REMEMBERED
    _REMEMBERED = value


_REMEMBERED = 0


def _remembered() -> int:
    return _REMEMBERED


def test_a_pool_runs_its_tasks_and_initializer() -> None:
    with worker_pool(2, context=SPAWN) as pool:
        assert list(pool.map(_double, range(5))) == [0, 2, 4, 6, 8]
    with worker_pool(1, context=SPAWN, initializer=_remember, initargs=(7,)) as pool:
        assert pool.submit(_remembered).result() == 7
