"""The forked workers that draw run's figures give exactly what drawing them here gives, and
fail the way drawing them here fails."""

from __future__ import annotations

import os
from functools import partial

import numpy as np
import pytest

from waveabsorb.report import figures, parallel


def _square(x: float) -> tuple[int, float]:
    return os.getpid(), x * x


def _fails(x: float) -> float:
    raise ValueError(f"x must be small (got {x:g})")


def _drawings():
    t = np.linspace(0.0, 1.0, 200)
    return {
        f"f{k}": partial(figures.time_response_figure, t, [("a", np.sin(k * t))],
                         title=f"figure {k}", ylabel="θ (rad)", fmt="svg")
        for k in range(4)
    }  # fmt: skip


def test_workers_draw_what_this_process_draws():
    serial = {name: draw() for name, draw in _drawings().items()}
    with parallel.Workers(2, initializer=figures.load_matplotlib):
        rendered = parallel.render_all(_drawings())
        assert isinstance(rendered, parallel.Rendered)
    assert dict(rendered) == serial  # byte for byte (the SVG hash salt is fixed)
    assert parallel.render_all(_drawings()) == serial  # one worker forked for the call


@pytest.mark.skipif(not parallel.can_fork(), reason="no second core or no fork here")
def test_tasks_run_in_other_processes_and_in_order_of_submission():
    with parallel.Workers(2) as workers:
        pending = [workers.submit(partial(_square, float(k))) for k in range(6)]
        answers = [p.result() for p in pending]
    assert [value for _, value in answers] == [k * k for k in range(6)]
    assert os.getpid() not in {pid for pid, _ in answers}


def test_a_failing_task_raises_its_own_error_here():
    with parallel.Workers(2) as workers:
        pending = workers.submit(partial(_fails, 3.0))
        with pytest.raises(ValueError, match=r"x must be small \(got 3\)"):
            pending.result()


def test_a_task_that_cannot_be_pickled_runs_here():
    with parallel.Workers(1) as workers:
        pending = workers.submit(lambda: (os.getpid(), 7))
        assert pending.result() == (os.getpid(), 7)


def test_without_fork_everything_runs_here(monkeypatch):
    monkeypatch.setattr(parallel, "can_fork", lambda: False)
    with parallel.Workers(2) as workers:
        assert workers.submit(partial(_square, 2.0)).result() == (os.getpid(), 4.0)
    serial = {name: draw() for name, draw in _drawings().items()}
    assert parallel.render_all(_drawings()) == serial
