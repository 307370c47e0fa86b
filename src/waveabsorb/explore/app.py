"""The explorer's web app: one page, its script, Plotly.js, and three JSON/file endpoints.

Why Starlette on uvicorn: a small, mainstream ASGI stack (two pure-Python dependencies
besides what uvicorn needs), no template engine or session machinery to maintain, and the
numerics stay in plain library calls run in a worker thread. Plotly.js is served from the
installed ``plotly`` package, so the page works offline.

Safety of a local server:

* it listens on 127.0.0.1 only (:mod:`waveabsorb.explore.server`);
* every request's ``Host`` must be ``127.0.0.1:PORT`` or ``localhost:PORT``: a web page on
  another site that rebinds its DNS name to 127.0.0.1 sends its own name and is refused;
* bad parameters get a 400 with one JSON message (the library's), never a traceback;
* an export carries the loop's verdict (:data:`LOOP_STABLE_HEADER`): the page warns, in
  the page, when it exported an unstable loop's controller;
* updates are computed one at a time, latest first: a request that finds a newer one
  queued behind it answers 409 ("superseded") at once, so a burst of slider events costs
  one computation per settled position and the last settings are always computed fresh.
"""

from __future__ import annotations

import asyncio
import importlib.resources
from collections import OrderedDict
from dataclasses import replace
from typing import TYPE_CHECKING

from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, Response
from starlette.routing import Route

from waveabsorb.explore.params import parse_request
from waveabsorb.report.serialize_explore import explore_document

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam

SWEEP_CACHE = 16
"""Trade-off curves kept (one per design apart from its gain): a slider moves the gain only."""
STATIC = importlib.resources.files("waveabsorb.explore") / "static"


def _plotly_js() -> str:
    return str(importlib.resources.files("plotly") / "package_data" / "plotly.min.js")


LOOP_STABLE_HEADER = "X-Waveabsorb-Loop-Stable"
"""The export's header: ``true`` or ``false``, the nominal closed loop's verdict (the
designed controller, before quantization), for the page to warn on an unstable one."""
STORED_STABLE_HEADER = "X-Waveabsorb-Loop-Stable-Stored"
"""The export's header: the closed loop's verdict with the controller as stored."""


def stability_headers(report) -> dict[str, str]:
    """The export response's verdict headers, from its quantization report.

    The export still happens for an unstable loop (the page's user asked for it); the page
    reads :data:`LOOP_STABLE_HEADER` and says so beside the button.
    """
    return {
        LOOP_STABLE_HEADER: "true" if report.loop_stable_design else "false",
        STORED_STABLE_HEADER: "true" if report.loop_stable else "false",
    }


def _error(message: str, status: int = 400) -> JSONResponse:
    return JSONResponse({"error": message}, status_code=status)


class LocalHostOnly:
    """ASGI middleware: refuse (403) any HTTP request whose Host is not this server's."""

    def __init__(self, app, port: int) -> None:
        self.app = app
        self.allowed = {f"127.0.0.1:{port}".encode(), f"localhost:{port}".encode()}

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] == "http":
            host = dict(scope["headers"]).get(b"host", b"").lower()
            if host not in self.allowed:
                response = _error(
                    f"Host {host.decode('latin-1')!r} refused: this server answers only "
                    "127.0.0.1 and localhost (DNS-rebinding protection)",
                    403,
                )
                await response(scope, receive, send)
                return
        await self.app(scope, receive, _closing_tolerant(send))


def _closing_tolerant(send):
    """``send`` that drops a response the server can no longer deliver: when a request's
    body is malformed (a bad chunk), uvicorn answers 400 itself and closes the connection
    while the app's own answer is on its way; h11 then refuses the second response, and
    uvicorn would log it as an exception in the app, with a traceback."""
    from h11 import LocalProtocolError

    async def guarded(message) -> None:
        try:
            await send(message)
        except LocalProtocolError:
            return

    return guarded


class _Explorer:
    """The app's state: the beam, its modal model, the latest ticket and the sweep cache."""

    def __init__(self, beam: Beam) -> None:
        from waveabsorb.beam.fe import assemble
        from waveabsorb.beam.modal import modal_analysis

        self.beam = beam
        self.modal = modal_analysis(assemble(beam))
        self.latest = 0
        self.lock = asyncio.Lock()
        self.sweeps: OrderedDict = OrderedDict()

    def compute(self, request) -> dict:
        from waveabsorb.simulate.explore import explore_update, trade_off

        key = replace(request.settings, gain=1.0)
        sweep = self.sweeps.get(key)
        if sweep is None:
            sweep = trade_off(self.beam, request.settings, self.modal)
            self.sweeps[key] = sweep
            while len(self.sweeps) > SWEEP_CACHE:
                self.sweeps.popitem(last=False)
        self.sweeps.move_to_end(key)
        update = explore_update(
            self.beam,
            request.settings,
            disturbance_hz=request.disturbance_hz,
            requirements=request.requirements,
            modal=self.modal,
            sweep=sweep,
        )
        return explore_document(update)


def create_app(beam: Beam, port: int) -> LocalHostOnly:
    """The explorer for ``beam``, answering only Host ``127.0.0.1:port`` / ``localhost:port``."""
    explorer = _Explorer(beam)

    def parsed(request: Request):
        names = [name for name, _ in request.query_params.multi_items()]
        twice = next((name for name in names if names.count(name) > 1), None)
        if twice is not None:  # a dict keeps the last in silence: ?gain=1&gain=2 was gain 2
            raise ValueError(f"{twice} is given twice: give each parameter once")
        return parse_request(dict(request.query_params))

    async def page(request: Request) -> Response:
        return FileResponse(str(STATIC / "explore.html"), media_type="text/html")

    async def script(request: Request) -> Response:
        name = request.path_params["name"]
        if name == "plotly.min.js":
            return FileResponse(_plotly_js(), media_type="text/javascript")
        if name == "explore.js":
            return FileResponse(str(STATIC / "explore.js"), media_type="text/javascript")
        return _error(f"no such file {name!r}", 404)

    async def update(request: Request) -> Response:
        try:
            asked = parsed(request)
        except ValueError as exc:
            return _error(str(exc))
        explorer.latest += 1
        ticket = explorer.latest
        async with explorer.lock:
            if ticket != explorer.latest:
                return _error("superseded by a newer update", 409)
            try:
                document = await run_in_threadpool(explorer.compute, asked)
            except ValueError as exc:
                return _error(str(exc))
        return JSONResponse(document)

    async def export(request: Request) -> Response:
        from waveabsorb.export.targets import export_controller

        try:
            asked = parsed(request)
            exported = await run_in_threadpool(
                export_controller, beam, asked.settings, target="json"
            )
        except ValueError as exc:
            return _error(str(exc))
        (name, text), *_ = exported.files.items()
        return Response(
            text,
            media_type="application/json",
            headers={"Content-Disposition": f'attachment; filename="{name}"'}
            | stability_headers(exported.report),
        )

    async def report(request: Request) -> Response:
        from waveabsorb.report.full_report import build_report
        from waveabsorb.report.html import report_html

        try:
            asked = parsed(request)
            built = await run_in_threadpool(
                build_report, beam, asked.settings, disturbance_hz=asked.disturbance_hz
            )
        except ValueError as exc:
            return _error(str(exc))
        return Response(
            report_html(built),
            media_type="text/html",
            headers={"Content-Disposition": f'attachment; filename="{beam.name}-report.html"'},
        )

    routes = [
        Route("/", page),
        Route("/static/{name}", script),
        Route("/api/update", update),
        Route("/api/export", export),
        Route("/api/report", report),
    ]
    return LocalHostOnly(Starlette(routes=routes), port)
