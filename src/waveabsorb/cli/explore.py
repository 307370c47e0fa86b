"""``waveabsorb explore``: the interactive design explorer in the browser (127.0.0.1 only)."""

from __future__ import annotations

import click

from waveabsorb.cli.common import config_argument, echo, json_option, print_json
from waveabsorb.explore.server import DEFAULT_PORT, HOST

_KEYS_HELP = """\b
JSON keys (one document, printed once the port is bound, before serving): url, host, port.
"""


@click.command(epilog=_KEYS_HELP)
@config_argument
@click.option(
    "--port",
    type=int,
    default=DEFAULT_PORT,
    show_default=True,
    help="Port on 127.0.0.1 (0: any free port).",
)
@click.option("--no-browser", is_flag=True, help="Do not open a browser tab.")
@json_option
def explore(config, port, no_browser, as_json) -> None:
    """Serve the design explorer on http://127.0.0.1:PORT/ until Ctrl-C: law, gain, filter,
    modes, sampling, approximation and disturbance, with live Bode, z-plane, damping,
    forced response and gain trade-off, design requirements, controller export and report."""
    from waveabsorb.config import load_study
    from waveabsorb.explore.server import serve

    def announce(url: str) -> None:
        if as_json:
            print_json({"url": url, "host": HOST, "port": int(url.rsplit(":", 1)[1].strip("/"))})
        else:
            echo(f"waveabsorb explore: {url} (Ctrl-C to stop)")

    beam = load_study(config).beam
    serve(beam, port, open_browser=not no_browser, announce=announce)
