"""Several figures rendered at once: half of them in a forked copy of this process.

Rendering is matplotlib's pure-Python layout and Agg's rasterizer, bound to one core by the
GIL; the main job's and the report's figures are most of ``waveabsorb run``'s time, and a
second core halves it. A forked child needs nothing pickled but its results (the drawing
closures and their arrays are already in its memory), and starts in milliseconds, where a
spawned worker would import NumPy and matplotlib again (about half a second). The standard
library's :mod:`multiprocessing` with the ``fork`` context does that; the few lines here
only split the work, keep the child silent and bring it down with the parent.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Mapping
from typing import TypeVar

T = TypeVar("T")

MIN_FIGURES = 3
"""Below this many figures a child costs more than it saves (fork and pickle ≈ 10 ms, a
figure ≈ 100 ms, and the parent's half would be one figure anyway)."""


def _child(connection, drawings: Mapping[str, Callable[[], object]], names: list[str]) -> None:
    """The child's work: draw ``names``, send the results, exit without a word."""
    import signal

    # Ctrl-C reaches the whole process group: the parent decides, and ends the child.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        connection.send({name: drawings[name]() for name in names})
    except BaseException:  # any failure: the parent draws these itself
        os._exit(1)
    finally:
        connection.close()


def render_all(drawings: Mapping[str, Callable[[], T]]) -> dict[str, T]:
    """Call every drawing function, on two cores where there are two.

    Parameters
    ----------
    drawings
        Name → a function of no arguments that draws and renders one figure. What they
        import is best imported before the call: the child inherits it.

    Returns
    -------
    dict
        Name → what its function returned, in the order of ``drawings``. Equal to
        ``{name: draw() for name, draw in drawings.items()}``: a child that fails or is
        unavailable (one core, no ``fork``) leaves its share to this process.
    """
    names = list(drawings)
    theirs_names = names[1::2]
    results: dict[str, T] = {}
    process = None
    if len(names) >= MIN_FIGURES and hasattr(os, "fork") and (os.cpu_count() or 1) > 1:
        import multiprocessing

        context = multiprocessing.get_context("fork")
        receiver, sender = context.Pipe(duplex=False)
        for stream in (sys.stdout, sys.stderr):  # the child must not print them again
            stream.flush()
        process = context.Process(target=_child, args=(sender, drawings, theirs_names))
        process.daemon = True
        process.start()
        sender.close()
    try:
        mine = [name for name in names if process is None or name not in theirs_names]
        results.update({name: drawings[name]() for name in mine})
        if process is not None:
            try:
                results.update(receiver.recv())
            except EOFError:  # the child failed: its share is drawn here
                pass
    finally:
        if process is not None:
            receiver.close()
            if process.is_alive():
                process.terminate()
            process.join()
    missing = [name for name in names if name not in results]
    results.update({name: drawings[name]() for name in missing})
    return {name: results[name] for name in names}
