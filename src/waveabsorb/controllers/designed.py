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
import re
import sys
from dataclasses import dataclass

import numpy as np

from waveabsorb._checks import shown
from waveabsorb.controllers.zpk import Zpk

FORMAT = "waveabsorb-controller"
VERSION = 1
MAX_CONTROLLER_BYTES = 1 << 20
"""A controller file is small (a few roots): larger input is refused unread."""
MAX_CONTROLLER_ROOTS = 64
"""Zeros, and poles, of a controller at most: as ``--zeros`` and ``--poles`` take."""
MAX_ROOT_RAD_S = 1e10
"""Largest |root| (rad/s), as ``--zeros`` and ``--poles`` take (the √s band's limit)."""
MAX_CONTROLLER_GAIN = 1e100
"""Largest |gain| (the leading factor of C(s) = gain·Π(s − z)/Π(s − p)). A design's is near
1e7 (N·m/rad·(rad/s)^(poles − zeros)); this leaves more than 90 orders of magnitude for
stiffer beams, and room below double's 1e308 for the products with a design's root factors
that the discretization and the frequency response form (a gain of 1e308 made them NaN)."""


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

    def check_sampling(self, dt: float) -> None:
        """Refuse, naming the file and the key, a zero whose matched image e^{zT} at the
        sampling period ``dt`` (s) overflows (poles are in the left half-plane: theirs
        cannot)."""
        from waveabsorb.controllers.discretize import beyond_matched, matched_overflow

        index = beyond_matched(self.zpk.zeros, dt)
        if index is not None:
            raise ValueError(
                f"{self.source}: controller.zeros_rad_s.{index}: the zero "
                + matched_overflow(self.zpk.zeros[index], dt)
            )


def roots_to_json(roots: np.ndarray) -> list[list[float]]:
    """Roots as ``[[re, im], …]`` (JSON has no complex numbers)."""
    return [[float(r.real), float(r.imag)] for r in np.asarray(roots, dtype=complex)]


def _is_number(value) -> bool:
    """The config's rule: a JSON integer or float, never ``true`` or a string."""
    return isinstance(value, int | float) and not isinstance(value, bool)


def _roots(value, name: str, where: str) -> list[complex]:
    key = f"{where}: controller.{name}"
    if not isinstance(value, list):
        raise ValueError(f"{key} must be a list of [re, im] pairs (got {shown(value)})")
    if len(value) > MAX_CONTROLLER_ROOTS:
        raise ValueError(f"{key} must list at most {MAX_CONTROLLER_ROOTS} roots (got {len(value)})")
    out = []
    for index, item in enumerate(value):
        if not isinstance(item, list) or len(item) != 2 or not all(map(_is_number, item)):
            raise ValueError(
                f"{key}.{index} must be a pair of numbers [re, im] (got {shown(item)})"
            )
        # Each part first (NaN fails it, and a huge integer never becomes a float).
        if not (
            all(abs(x) <= MAX_ROOT_RAD_S for x in item) and abs(complex(*item)) <= MAX_ROOT_RAD_S
        ):
            raise ValueError(
                f"{key}.{index} must be a finite root of magnitude at most {MAX_ROOT_RAD_S:g} "
                f"rad/s (got {shown(item)})"
            )
        out.append(complex(item[0], item[1]))
    return out


def controller_from_document(document: dict, source: str = "controller file") -> DesignedController:
    """Read the ``controller`` block of a controller document (checked).

    Raises
    ------
    ValueError
        A document that is not a controller file, or a value out of range: every message
        names ``source`` and the key (``controller.gain``, ``controller.poles_rad_s.2``).
    """
    if not isinstance(document, dict) or document.get("format") != FORMAT:
        raise ValueError(f"{source}: not a waveabsorb controller file (format {FORMAT!r})")
    if document.get("version") != VERSION:
        raise ValueError(f"{source}: version {shown(document.get('version'))} (expected {VERSION})")
    block = document.get("controller")
    if not isinstance(block, dict):
        raise ValueError(f"{source}: no 'controller' block")
    gain = block.get("gain")
    if not _is_number(gain):
        raise ValueError(f"{source}: controller.gain must be a number (got {shown(gain)})")
    if isinstance(gain, float) and not math.isfinite(gain):  # an int is finite (if huge)
        raise ValueError(f"{source}: controller.gain must be finite (got {shown(gain)})")
    if abs(gain) > MAX_CONTROLLER_GAIN:
        raise ValueError(
            f"{source}: controller.gain = {shown(gain)} is too large: its magnitude must be at "
            f"most {MAX_CONTROLLER_GAIN:g} (a design's is near 1e7), or the controller's "
            "products overflow double precision"
        )
    zeros = _roots(block.get("zeros_rad_s"), "zeros_rad_s", source)
    poles = _roots(block.get("poles_rad_s"), "poles_rad_s", source)
    if not poles:
        raise ValueError(f"{source}: controller.poles_rad_s is empty")
    unstable = [k for k, p in enumerate(poles) if p.real >= 0]
    if unstable:
        raise ValueError(
            f"{source}: controller.poles_rad_s.{unstable[0]} is in the closed right half-plane "
            f"(got {shown(poles[unstable[0]])} rad/s)"
        )
    if len(zeros) > len(poles):
        raise ValueError(
            f"{source}: controller.zeros_rad_s lists {len(zeros)} zeros for {len(poles)} poles "
            "(an improper controller)"
        )
    try:
        zpk = Zpk(zeros, poles, float(gain), name="designed")
    except ValueError as exc:  # roots that are not in conjugate pairs
        message = re.sub(r"^(zeros|poles)\b", r"controller.\1_rad_s", str(exc))
        raise ValueError(f"{source}: {message}") from None
    return DesignedController(zpk, source)


def load_controller(path) -> DesignedController:
    """Read and check a controller file (``-`` for standard input)."""
    from waveabsorb._checks import read_input_text

    text, source = read_input_text(path, MAX_CONTROLLER_BYTES, "controller file")
    try:
        document = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{source}: not JSON ({exc.msg}, line {exc.lineno})") from None
    except RecursionError:  # the decoder recurses once per nesting level
        raise ValueError(f"{source}: arrays or objects nested too deeply") from None
    except ValueError:  # an integer beyond Python's conversion limit (4300 digits)
        limit = sys.get_int_max_str_digits()
        raise ValueError(
            f"{source}: a number of more than {limit} digits is no gain or root"
        ) from None
    return controller_from_document(document, source)
