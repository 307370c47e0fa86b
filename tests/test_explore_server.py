"""The explorer's server: 127.0.0.1 only, local Host headers only, clear 4xx for bad
parameters, and a burst of 500 updates answered without growing memory or stale results."""

from __future__ import annotations

import asyncio
import socket
import warnings

import httpx
import numpy as np
import pytest

import waveabsorb as wa
from waveabsorb.explore.app import LOOP_STABLE_HEADER, STORED_STABLE_HEADER, create_app
from waveabsorb.explore.params import parse_request
from waveabsorb.explore.server import BackgroundServer
from waveabsorb.simulate.explore import Requirements, explore_update

with warnings.catch_warnings():  # Starlette 1.x prefers httpx2 for its test client; httpx works
    warnings.simplefilter("ignore")
    from starlette.testclient import TestClient

PORT = 8765
HANG_GUARD_S = 900
"""Not a limit on the work: a guard that turns a server that never answers into a failed
test (a burst of 500 updates takes seconds; a busy machine may take several times that)."""


@pytest.fixture(scope="module")
def client():
    return TestClient(create_app(wa.fss(), PORT), base_url=f"http://127.0.0.1:{PORT}")


def test_update_matches_the_library(client):
    response = client.get("/api/update", params={"gain": "2", "ts_s": "0.005"})
    assert response.status_code == 200
    document = response.json()
    direct = explore_update(wa.fss(), wa.LoopSettings(gain=2.0, dt=0.005))
    assert [m["damping_ratio"] for m in document["modes"]] == [
        m.damping_ratio for m in direct.analysis.modes
    ]
    assert document["stable"] is True and document["settings"]["ts_s"] == 0.005
    assert len(document["bode"]["omega_rad_s"]) == 400
    assert document["forced"]["time_s"][-1] == pytest.approx(20.0)


@pytest.mark.parametrize(
    ("params", "fragment"),
    [
        ({"gain": "abc"}, "gain must be a number"),
        ({"gain": "-1"}, "gain must be a number in [0"),
        ({"gain": "nan"}, "gain must be finite"),
        ({"ts_s": "0"}, "dt (sampling period)"),
        ({"ts_s": "0.02", "cutoff_rad_s": "200"}, "cutoff_rad_s"),
        ({"law": "magic"}, "law must be one of"),
        ({"modes": "2.5"}, "modes must be a whole number"),
        ({"modes": "99"}, "modes"),
        ({"order": "0"}, "order"),
        ({"disturbance_hz": "80"}, "not below the Nyquist"),
        ({"min_mode1_damping": "2"}, "min_mode1_damping must be in [0, 1]"),
        ({"evil": "1"}, "unknown parameter 'evil'"),
        ({"law": "x" * 100}, "too long"),
    ],
)
def test_bad_parameters_are_a_400_with_a_message(client, params, fragment):
    response = client.get("/api/update", params=params)
    assert response.status_code == 400
    assert response.headers["content-type"] == "application/json"
    assert fragment in response.json()["error"]


@pytest.mark.parametrize("host", ["evil.example:8765", "127.0.0.1:9999", "localhost", ""])
def test_foreign_host_headers_are_refused(client, host):
    response = client.get("/api/update", headers={"Host": host})
    assert response.status_code == 403
    assert "DNS-rebinding" in response.json()["error"]
    assert client.get("/", headers={"Host": f"localhost:{PORT}"}).status_code == 200


def test_scripts_are_served_from_the_installed_packages(client):
    page = client.get("/").text
    assert "/static/plotly.min.js" in page and "http" not in page
    plotly = client.get("/static/plotly.min.js")
    assert plotly.status_code == 200 and len(plotly.content) > 1_000_000
    assert client.get("/static/explore.js").status_code == 200
    assert client.get("/static/other.js").status_code == 404


def test_export_downloads_the_json_controller(client):
    response = client.get("/api/export", params={"gain": "2"})
    assert response.status_code == 200
    assert 'filename="fss.json"' in response.headers["content-disposition"]
    exported = wa.export_controller(wa.fss(), wa.LoopSettings(gain=2.0), target="json")
    assert response.text == exported.files["fss.json"]
    assert response.headers[LOOP_STABLE_HEADER] == "true"
    assert response.headers[STORED_STABLE_HEADER] == "true"


def test_export_of_an_unstable_loop_says_so(client):
    # Gain 100 is far past the √s+filter loop's stability limit (about 10.9, as the
    # browser test's slider finds): the file is still exported, and the response says the
    # nominal loop is unstable, for the page to warn in the page.
    assert not wa.analyse(*_plant_and_controller(100.0)).stable
    response = client.get("/api/export", params={"gain": "100"})
    assert response.status_code == 200
    assert response.headers[LOOP_STABLE_HEADER] == "false"
    exported = wa.export_controller(wa.fss(), wa.LoopSettings(gain=100.0), target="json")
    assert not exported.report.loop_stable_design
    assert response.text == exported.files["fss.json"]
    page = client.get("/").text
    script = client.get("/static/explore.js").text
    assert 'id="export-status"' in page
    assert LOOP_STABLE_HEADER in script and "UNSTABLE loop" in script


def _plant_and_controller(gain: float):
    setup = wa.build_loop(wa.fss(), wa.LoopSettings(gain=gain))
    return setup.plant, setup.controller


def test_requirements_are_judged():
    update = explore_update(
        wa.fss(), wa.LoopSettings(gain=2.0), requirements=Requirements(0.5, 6.0)
    )
    assert not update.damping_met and update.margin_met
    assert update.mode1_damping < 0.5 and update.margins.gain_margin_db >= 6.0
    unstable = explore_update(wa.fss(), wa.LoopSettings(gain=12.0))
    assert not unstable.damping_met and not unstable.margin_met  # an unstable loop meets none
    with pytest.raises(ValueError, match="min_gain_margin_db"):
        Requirements(0.0, -1.0)


def _rss_bytes() -> int:
    with open("/proc/self/statm", encoding="ascii") as stream:
        return int(stream.read().split()[1]) * 4096


def _outward_address() -> str | None:
    """This machine's address on its default route (no packet is sent), if it has one."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.connect(("10.255.255.255", 1))
            address = probe.getsockname()[0]
        except OSError:
            return None
    return None if address.startswith("127.") else address


def test_server_binds_loopback_and_survives_a_burst_of_500_updates():
    beam = wa.fss()
    with BackgroundServer(beam) as url:
        port = int(url.rsplit(":", 1)[1])
        address = _outward_address()
        if address is not None:  # the server is not reachable from another interface
            with pytest.raises(OSError):
                socket.create_connection((address, port), timeout=2).close()
        gains = np.geomspace(0.5, 20.0, 500)

        async def burst():
            async with httpx.AsyncClient(base_url=url, timeout=HANG_GUARD_S) as http:
                await http.get("/api/update", params={"gain": "1"})  # warm: caches filled
                before = _rss_bytes()
                replies = await asyncio.gather(
                    *(http.get("/api/update", params={"gain": repr(float(g))}) for g in gains)
                )
                after = _rss_bytes()
                final = await http.get("/api/update", params={"gain": repr(float(gains[-1]))})
                return replies, final, after - before

        replies, final, growth = asyncio.run(burst())
    statuses = [r.status_code for r in replies]
    assert set(statuses) <= {200, 409}
    assert 200 in statuses and 409 in statuses  # the latest was computed, stale ones skipped
    for gain, reply in zip(gains, replies, strict=True):
        if reply.status_code == 200:  # a computed answer is for its own settings
            assert reply.json()["settings"]["gain"] == gain
    assert growth < 100e6, f"RSS grew by {growth / 1e6:.0f} MB over the burst"
    direct = explore_update(beam, wa.LoopSettings(gain=float(gains[-1])))
    assert final.status_code == 200
    document = final.json()
    assert document["stable"] == direct.analysis.stable
    assert [m["damping_ratio"] for m in document["modes"]] == [
        m.damping_ratio for m in direct.analysis.modes
    ]


def test_parse_request_defaults_are_the_command_lines():
    request = parse_request({})
    assert request.settings == wa.LoopSettings()
    assert request.disturbance_hz == 1.0


def test_explore_command_refuses_a_bad_or_taken_port(run_cli):
    status, _, err = run_cli("explore", "--port", "70000", "--no-browser")
    assert status == 2 and "--port must be in 0..65535" in err and err.count("\n") == 1
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = str(taken.getsockname()[1])
        status, _, err = run_cli("explore", "--port", port, "--no-browser")
    assert status == 2 and err.count("\n") == 1


def test_explore_command_serves_until_interrupted():
    import json
    import signal
    import subprocess
    import sys

    process = subprocess.Popen(
        [sys.executable, "-m", "waveabsorb", "explore", "--port", "0", "--no-browser", "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        text = ""
        while not text.endswith("}\n"):  # the one document, indented over several lines
            line = process.stdout.readline()
            assert line, process.stderr.read()
            text += line
        announced = json.loads(text)
        assert announced["host"] == "127.0.0.1" and announced["url"].startswith("http://127.0.0.1:")
        page = httpx.get(announced["url"], timeout=HANG_GUARD_S)
        assert page.status_code == 200 and "waveabsorb explore" in page.text
    finally:
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=HANG_GUARD_S)
    assert process.returncode == 130 and err.strip().endswith("interrupted"), err


def test_a_malformed_chunked_body_is_refused_without_a_traceback():
    # uvicorn answers 400 itself and closes while the app's 405 is on its way: that second
    # response used to be logged as an exception in the app, with a traceback.
    import json
    import signal
    import subprocess
    import sys

    process = subprocess.Popen(
        [sys.executable, "-m", "waveabsorb", "explore", "--port", "0", "--no-browser", "--json"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        text = ""
        while not text.endswith("}\n"):
            line = process.stdout.readline()
            assert line, process.stderr.read()
            text += line
        port = json.loads(text)["port"]
        raw = (f"POST /api/update HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nTransfer-Encoding: "
               "chunked\r\nConnection: close\r\n\r\nzz\r\n").encode()  # fmt: skip
        for _ in range(3):
            with socket.create_connection(("127.0.0.1", port), timeout=HANG_GUARD_S) as s:
                s.sendall(raw)
                assert s.recv(64).startswith(b"HTTP/1.1 400")
        assert httpx.get(f"http://127.0.0.1:{port}/", timeout=HANG_GUARD_S).status_code == 200
    finally:
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=HANG_GUARD_S)
    assert "Traceback" not in err and "LocalProtocolError" not in err, err
