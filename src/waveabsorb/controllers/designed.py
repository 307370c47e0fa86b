"""A designed controller read back from its file (``waveabsorb design --out DIR``).

The file (``controller.json``, written by :mod:`waveabsorb.report.serialize_design`) holds
the implemented continuous controller ``C(s)`` (N·m/rad, ``M = −C θ``) in zero-pole-gain
form, the sensor filter included: every loop command realizes it as the law ``designed``
(by matched pole–zero for a sampled loop, as every other law), at gain factor 1 as designed.
Its state-space form, design record and predictions are for the reader; only ``controller``
is read.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from waveabsorb.controllers.zpk import Zpk

FORMAT = "waveabsorb-controller"
VERSION = 1
MAX_CONTROLLER_BYTES = 1 << 20
"""A controller file is small (a few roots): larger input is refused unread."""
MAX_CONTROLLER_ROOTS = 64


@dataclass(frozen=True)
class DesignedController:
    """The controller of a controller file.

    Attributes
    ----------
    zpk
        The continuous controller C(s) (N·m/rad), filter included.
    source
        Where it was read from (for messages).
    """

    zpk: Zpk
    source: str = ""

    @property
    def zeros_rad_s(self) -> tuple[complex, ...]:
        return tuple(complex(z) for z in self.zpk.zeros)

    @property
    def poles_rad_s(self) -> tuple[complex, ...]:
        return tuple(complex(p) for p in self.zpk.poles)

    @property
    def gain(self) -> float:
        return self.zpk.gain


def roots_to_json(roots: np.ndarray) -> list[list[float]]:
    """Roots as ``[[re, im], …]`` (JSON has no complex numbers)."""
    return [[float(r.real), float(r.imag)] for r in np.asarray(roots, dtype=complex)]


def _roots(value, name: str, where: str) -> list[complex]:
    if not isinstance(value, list) or len(value) > MAX_CONTROLLER_ROOTS:
        raise ValueError(
            f"{where}: controller.{name} must be a list of at most {MAX_CONTROLLER_ROOTS} "
            "[re, im] pairs"
        )
    out = []
    for item in value:
        if (
            not isinstance(item, list)
            or len(item) != 2
            or not all(isinstance(x, int | float) and not isinstance(x, bool) for x in item)
            or not all(math.isfinite(x) for x in item)
        ):
            raise ValueError(f"{where}: controller.{name} entry {item!r} is not a finite [re, im]")
        out.append(complex(item[0], item[1]))
    return out


def controller_from_document(document: dict, source: str = "controller file") -> DesignedController:
    """Read the ``controller`` block of a controller document (checked)."""
    if not isinstance(document, dict) or document.get("format") != FORMAT:
        raise ValueError(f"{source}: not a waveabsorb controller file (format {FORMAT!r})")
    if document.get("version") != VERSION:
        raise ValueError(f"{source}: version {document.get('version')!r} (expected {VERSION})")
    block = document.get("controller")
    if not isinstance(block, dict):
        raise ValueError(f"{source}: no 'controller' block")
    gain = block.get("gain")
    if isinstance(gain, bool) or not isinstance(gain, int | float) or not math.isfinite(gain):
        raise ValueError(f"{source}: controller.gain must be a finite number (got {gain!r})")
    zeros = _roots(block.get("zeros_rad_s"), "zeros_rad_s", source)
    poles = _roots(block.get("poles_rad_s"), "poles_rad_s", source)
    if not poles:
        raise ValueError(f"{source}: controller.poles_rad_s is empty")
    if any(p.real >= 0 for p in poles):
        raise ValueError(f"{source}: controller has a pole in the closed right half-plane")
    try:
        zpk = Zpk(zeros, poles, float(gain), name="designed")
    except ValueError as exc:
        raise ValueError(f"{source}: {exc}") from None
    return DesignedController(zpk, source)


def load_controller(path) -> DesignedController:
    """Read and check a controller file (``-`` for standard input)."""
    from waveabsorb._checks import read_input_text

    text, source = read_input_text(path, MAX_CONTROLLER_BYTES, "controller file")
    try:
        document = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{source}: not JSON ({exc.msg}, line {exc.lineno})") from None
    return controller_from_document(document, source)
