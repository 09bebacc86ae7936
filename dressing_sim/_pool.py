"""Process pools whose workers leave with the run that started them.

Ctrl-C reaches a run's whole process group, but a SIGTERM or SIGKILL sent to the run alone
kills only the parent, and a plain pool's workers would go on computing trials whose records
nobody writes. Each worker here watches its parent's sentinel and exits once it closes.
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.connection
import os
import threading
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from multiprocessing.context import BaseContext
from typing import Any

#: Trials run in fresh interpreters: forking a process that already runs threads (BLAS,
#: rerun, a test runner) can deadlock the children.
SPAWN = multiprocessing.get_context("spawn")

#: A worker's exit code when it leaves because its parent has gone.
ORPHANED = 3


def _exit_with_parent() -> None:
    parent = multiprocessing.parent_process()
    if parent is None:  # not started by multiprocessing: nothing to watch
        return

    def watch() -> None:
        multiprocessing.connection.wait([parent.sentinel])
        os._exit(ORPHANED)  # no cleanup: the parent that would read the results is gone

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def _start_worker(initializer: Callable[..., object] | None, initargs: tuple[Any, ...]) -> None:
    _exit_with_parent()
    if initializer is not None:
        initializer(*initargs)


def worker_pool(
    workers: int,
    *,
    context: BaseContext = SPAWN,
    initializer: Callable[..., object] | None = None,
    initargs: tuple[Any, ...] = (),
) -> ProcessPoolExecutor:
    """A :class:`ProcessPoolExecutor` of ``workers`` processes that exit when the parent does."""
    return ProcessPoolExecutor(
        max_workers=workers,
        mp_context=context,
        initializer=_start_worker,
        initargs=(initializer, initargs),
    )
