"""Work done in forked copies of this process, beside the work done here: the second core.

``waveabsorb run`` is mostly pure-Python layout and rasterizing (matplotlib, bound to one
core by the GIL) and a few computations that need nothing from the figures (the exact
beam's modes for the report); a second core takes half of it. Forked workers start in
milliseconds with everything imported so far already in their memory, where spawned ones
would import NumPy again; started early, they import matplotlib while this process is
still computing the loops, and draw while it goes on, so that this process never needs
matplotlib at all.

:class:`Workers` is :class:`multiprocessing.pool.Pool` (``fork`` context: tasks go to
whichever worker is free, through a queue whose feeder thread never blocks this process),
kept silent and ended with the block. Tasks are picklable: ``functools.partial`` of
module-level functions on arrays and dataclasses. Everything falls back to computing here:
one core, no ``fork``, a task that cannot be pickled, a worker that failed. A task that
raises is run here again, so that its error surfaces here as it would have without the
workers.
"""

from __future__ import annotations

import contextvars
import os
import sys
from collections.abc import Callable, Mapping
from typing import Any, TypeVar

T = TypeVar("T")

MIN_FIGURES = 3
"""Below this many figures a forked worker costs more than it saves (fork and pickle ≈ 10
ms, a figure ≈ 100 ms, and this process's half would be one figure anyway)."""

_ACTIVE: contextvars.ContextVar[Workers | None] = contextvars.ContextVar("workers", default=None)


def can_fork() -> bool:
    """Whether a worker would run beside this process (``fork`` exists, two cores or more)."""
    return hasattr(os, "fork") and (os.cpu_count() or 1) > 1


def _start(initializer: Callable[[], None] | None) -> None:
    """A worker's first step: Ctrl-C reaches the whole process group, and the parent
    decides; then the caller's preparation, whose failure only costs time (the parent
    computes what this worker cannot), never a pool that forks workers without end."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if initializer is not None:
        try:
            initializer()
        except Exception:  # the tasks will import what they need themselves
            pass


class Pending:
    """A task given to :class:`Workers`; :meth:`result` is its value."""

    _UNSET: Any = object()

    def __init__(self, task: Callable[[], Any], answer=None) -> None:
        self._task = task
        self._answer = answer  # multiprocessing.pool.AsyncResult, or None: run here
        self._value = Pending._UNSET

    def collect(self) -> None:
        """Wait for the worker's answer, if there is one to wait for."""
        if self._answer is not None:
            try:
                self._value = self._answer.get()
            except Exception:  # failed there, or could not be sent: run here when read
                pass
            self._answer = None

    def result(self):
        """The task's value: a worker's answer, or the task run here."""
        self.collect()
        if self._value is Pending._UNSET:
            self._value = self._task()
        return self._value


class Workers:
    """Forked worker processes, started at once, for the duration of a ``with`` block.

    While the block is open, :func:`render_all` hands them its figures. On leaving it
    normally every answer is collected first; on an error (an interrupt) the workers are
    terminated at once.

    Parameters
    ----------
    count
        Workers to start (none where :func:`can_fork` is false, or for 0).
    initializer
        Run first in each worker (e.g. importing matplotlib while this process computes).
    """

    def __init__(self, count: int = 2, initializer: Callable[[], None] | None = None) -> None:
        self._count = count if can_fork() else 0
        self._initializer = initializer
        self._pool = None
        self._submitted: list[Pending] = []
        self._token = None

    def __enter__(self) -> Workers:
        if self._count:
            import multiprocessing

            for stream in (sys.stdout, sys.stderr):  # the workers must not print them again
                stream.flush()
            context = multiprocessing.get_context("fork")
            self._pool = context.Pool(self._count, _start, (self._initializer,))
        self._token = _ACTIVE.set(self)
        return self

    def __exit__(self, exc_type, *exc) -> None:
        _ACTIVE.reset(self._token)
        try:
            if exc_type is None:  # every answer is in before the workers go
                for pending in self._submitted:
                    pending.collect()
        finally:
            if self._pool is not None:
                self._pool.terminate()
                self._pool.join()
                self._pool = None

    def submit(self, task: Callable[[], T]) -> Pending:
        """Queue ``task`` (picklable) for the next free worker; run here where none is."""
        answer = None if self._pool is None else self._pool.apply_async(task)
        pending = Pending(task, answer)
        self._submitted.append(pending)
        return pending


class Rendered(Mapping[str, T]):
    """Figures that :class:`Workers` are drawing: each is waited for when first read, and
    all are in when the ``with Workers`` block closes."""

    def __init__(self, pending: dict[str, Pending]) -> None:
        self._pending = pending

    def __getitem__(self, name: str) -> T:
        return self._pending[name].result()

    def __iter__(self):
        return iter(self._pending)

    def __len__(self) -> int:
        return len(self._pending)

    def __repr__(self) -> str:
        return f"Rendered({list(self._pending)})"


def render_all(
    drawings: Mapping[str, Callable[[], T]], prepare: Callable[[], None] | None = None
) -> Mapping[str, T]:
    """Call every drawing function: on the open :class:`Workers`, else half of them in a
    worker forked for the call.

    Parameters
    ----------
    drawings
        Name → a function of no arguments that draws and renders one figure, picklable (a
        ``functools.partial`` of a module-level function) for a worker to take it; one
        that is not is called here.
    prepare
        Called here before a worker is forked for the call (e.g. importing matplotlib, so
        that the worker inherits it); not called where :class:`Workers` are open (they
        prepared themselves).

    Returns
    -------
    Mapping
        Name → what its function returned, in the order of ``drawings``: equal to
        ``{name: draw() for name, draw in drawings.items()}``. On open :class:`Workers`, a
        :class:`Rendered` that returns at once (this process goes on while they draw).
    """
    names = list(drawings)
    workers = _ACTIVE.get()
    if workers is not None:
        return Rendered({name: workers.submit(drawings[name]) for name in names})
    if prepare is not None:
        prepare()
    if len(names) < MIN_FIGURES:
        return {name: drawings[name]() for name in names}
    with Workers(1) as child:
        theirs = {name: child.submit(drawings[name]) for name in names[1::2]}
        results = {name: drawings[name]() for name in names if name not in theirs}
        results |= {name: task.result() for name, task in theirs.items()}
    return {name: results[name] for name in names}
