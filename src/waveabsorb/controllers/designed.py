"""A designed controller read back from its file (``waveabsorb design --out DIR``).

The file (``controller.json``, written by :mod:`waveabsorb.report.serialize_design`) holds
the implemented continuous controller ``C(s)`` (N·m/rad, ``M = −C θ``) in zero-pole-gain
form, the sensor filter included: every loop command realizes it as the law ``designed``
(by matched pole–zero for a sampled loop, as every other law), at gain factor 1 as designed.
Its state-space form, design record and predictions are for the reader; only ``controller``,
the design's sampling period ``fixed_part.ts_s`` and the plant it was designed for
(``plant``, :mod:`waveabsorb.controllers.design_plant`; absent from older files) are read.

The design was made for a loop sampled at ``fixed_part.ts_s``: its filter is digital at that
period, and the same C(s) realized at another period is another controller, whose loop may
be unstable (the shipped FSS design, made at 0.01 s, is unstable at 0.05 s).
:meth:`DesignedController.check_ts` refuses such a period unless asked to resample.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import sys
from dataclasses import dataclass

import numpy as np

from waveabsorb._checks import shown
from waveabsorb.controllers.design_plant import DesignPlant, plant_from_document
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
MAX_TS_S = 1e6
"""Longest design sampling period (s) a file may state: far beyond any loop's (a slow
structure samples at 1 s); it also keeps a huge JSON integer from becoming ``inf``."""
TS_RELATIVE_TOLERANCE = 1e-12
"""Sampling periods closer than this (relative) are one period: a period typed as 0.01 and
one written by ``json`` from 0.01 agree to the last bit, and a period computed as 1/100 Hz
within a few units of 1e-16; anything wider is a different sampled controller."""


@dataclass(frozen=True)
class DesignedController:
    """The controller of a controller file.

    Attributes
    ----------
    zpk
        The continuous controller C(s) (N·m/rad), filter included.
    source
        Where it was read from (for messages): the path, or ``"standard input"``.
    ts_s
        The sampling period (s) the design was made for (``fixed_part.ts_s``), or ``None``
        for a file that does not state it (files written before it was read).
    path
        The path as given (``"-"`` for standard input), or ``""`` if not read from a file.
    sha256
        The SHA-256 (hex) of the file's bytes as read, or ``""``: provenance of an export.
    plant
        The plant the design was made for (its config, embedded and hashed, and its loop),
        or ``None`` for a file that does not record it (files written before it was).
    """

    zpk: Zpk
    source: str = ""
    ts_s: float | None = None
    path: str = ""
    sha256: str = ""
    plant: DesignPlant | None = None

    @property
    def zeros_rad_s(self) -> tuple[complex, ...]:
        return tuple(complex(z) for z in self.zpk.zeros)

    @property
    def poles_rad_s(self) -> tuple[complex, ...]:
        return tuple(complex(p) for p in self.zpk.poles)

    @property
    def gain(self) -> float:
        return self.zpk.gain

    def check_ts(
        self,
        dt: float | None,
        resample: bool = False,
        *,
        what: str | None = None,
        remedy: str = "resample=True",
    ) -> None:
        """Refuse a sampling period ``dt`` (s) other than the design's (:attr:`ts_s`).

        Parameters
        ----------
        dt
            The loop's sampling period (s); ``None`` for a continuous loop, which is no
            mismatch (the design's C(s) is analysed as it is).
        resample
            Realize the controller at ``dt`` anyway (no check).
        what
            How the message names ``dt`` (the command line: ``"--ts 0.05 s"``); default
            ``"dt = 0.05 s"``.
        remedy
            How the message names ``resample`` (the command line: ``"--resample"``).

        Raises
        ------
        ValueError
            ``dt`` and :attr:`ts_s` differ by more than :data:`TS_RELATIVE_TOLERANCE`
            (relative): one line naming both and the file.

        Examples
        --------
        >>> designed = DesignedController(Zpk([], [-1.0], 1.0), "c.json", ts_s=0.01)
        >>> designed.check_ts(0.01), designed.check_ts(None), designed.check_ts(0.05, True)
        (None, None, None)
        >>> designed.check_ts(0.05)
        Traceback (most recent call last):
        ...
        ValueError: dt = 0.05 s differs from the controller file's design sampling period ...
        """
        if dt is None or resample or self.ts_s is None:
            return
        if abs(dt - self.ts_s) <= TS_RELATIVE_TOLERANCE * self.ts_s:
            return
        period = repr(float(dt))
        what = f"dt = {period} s" if what is None else what
        raise ValueError(
            f"{what} differs from the controller file's design sampling period ts_s = "
            f"{float(self.ts_s)!r} s ({self.source}): pass {remedy} to realize it at "
            f"{period} s anyway"
        )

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


def _design_ts(document: dict, source: str) -> float | None:
    """``fixed_part.ts_s`` (s), checked: a positive finite number; ``None`` if absent."""
    fixed = document.get("fixed_part")
    if fixed is None:
        return None
    if not isinstance(fixed, dict):
        raise ValueError(f"{source}: fixed_part must be an object (got {shown(fixed)})")
    if "ts_s" not in fixed:
        return None
    ts = fixed["ts_s"]
    if not _is_number(ts):
        raise ValueError(f"{source}: fixed_part.ts_s must be a number (got {shown(ts)})")
    # A huge integer is finite but no sampling period: compare before converting.
    if not (ts > 0 and (isinstance(ts, int) or math.isfinite(ts)) and ts <= MAX_TS_S):
        raise ValueError(
            f"{source}: fixed_part.ts_s must be a positive finite sampling period of at most "
            f"{MAX_TS_S:g} s (got {shown(ts)})"
        )
    return float(ts)


def controller_from_document(
    document: dict, source: str = "controller file", *, path: str = "", sha256: str = ""
) -> DesignedController:
    """Read the ``controller`` block, ``fixed_part.ts_s`` and the ``plant`` block of a
    controller document (checked).

    Parameters
    ----------
    document
        The parsed JSON document.
    source
        The file's name in messages.
    path, sha256
        The file's path as given and the SHA-256 (hex) of its bytes, kept as provenance.

    Raises
    ------
    ValueError
        A document that is not a controller file, or a value out of range: every message
        names ``source`` and the key (``controller.gain``, ``controller.poles_rad_s.2``,
        ``fixed_part.ts_s``, ``plant.config_toml``).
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
    ts = _design_ts(document, source)
    plant = plant_from_document(document, source, ts)
    return DesignedController(zpk, source, ts_s=ts, path=path, sha256=sha256, plant=plant)


class _RepeatedKey(ValueError):
    """A key given twice in one JSON object."""


def _unique_keys(pairs: list[tuple[str, object]]) -> dict:
    """A JSON object, refusing a key given twice: ``json`` keeps the last in silence, so
    ``{"gain": 5, ..., "gain": 1}`` would be read as gain 1."""
    document = {}
    for key, value in pairs:
        if key in document:
            raise _RepeatedKey(f"the key {key!r} is given twice in one object")
        document[key] = value
    return document


def load_controller(path) -> DesignedController:
    """Read and check a controller file (``-`` for standard input); the result keeps the
    path as given and the SHA-256 of the bytes read."""
    from waveabsorb._checks import decode_input, read_input_bytes

    data, source = read_input_bytes(path, MAX_CONTROLLER_BYTES, "controller file")
    digest = hashlib.sha256(data).hexdigest()
    text, source = decode_input(data, source)
    try:
        document = json.loads(text, object_pairs_hook=_unique_keys)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{source}: not JSON ({exc.msg}, line {exc.lineno})") from None
    except _RepeatedKey as exc:
        raise ValueError(f"{source}: {exc}") from None
    except RecursionError:  # the decoder recurses once per nesting level
        raise ValueError(f"{source}: arrays or objects nested too deeply") from None
    except ValueError:  # an integer beyond Python's conversion limit (4300 digits)
        limit = sys.get_int_max_str_digits()
        raise ValueError(
            f"{source}: a number of more than {limit} digits is no gain or root"
        ) from None
    return controller_from_document(document, source, path=str(path), sha256=digest)
