"""The page's query parameters → validated library settings (or one clear message).

Every value is parsed here and validated by the library (:class:`LoopSettings`,
:class:`Requirements`), so the page gets exactly the messages the command line prints.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from waveabsorb.controllers.laws import DEFAULT_BAND_RAD_S
from waveabsorb.loop.setup import LoopSettings
from waveabsorb.simulate.explore import Requirements
from waveabsorb.simulate.responses import BEAM_M_DISTURBANCE_HZ

_FLOATS = (
    "gain",
    "cutoff_rad_s",
    "ts_s",
    "delay_s",
    "band_low_rad_s",
    "band_high_rad_s",
    "disturbance_hz",
    "min_mode1_damping",
    "min_gain_margin_db",
)
_INTS = ("modes", "order")
_TEXTS = ("law", "approximation", "plant_discretization")
KNOWN = frozenset(_FLOATS + _INTS + _TEXTS)
MAX_TEXT = 64
"""Longest text a parameter may carry (law and method names are short)."""


@dataclass(frozen=True)
class Request:
    """One update asked by the page."""

    settings: LoopSettings
    requirements: Requirements
    disturbance_hz: float


def _float(name: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{name} must be a number (got {text!r})") from None
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite (got {text!r})")
    return value


def _int(name: str, text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise ValueError(f"{name} must be a whole number (got {text!r})") from None


def parse_request(query: Mapping[str, str]) -> Request:
    """Settings, requirements and disturbance frequency from the page's query parameters.

    Raises
    ------
    ValueError
        Naming the parameter and its value: unknown name, malformed or out-of-range value.
    """
    unknown = sorted(set(query) - KNOWN)
    if unknown:
        raise ValueError(f"unknown parameter {unknown[0]!r} (known: {', '.join(sorted(KNOWN))})")
    for name, text in query.items():
        if len(text) > MAX_TEXT:
            raise ValueError(f"{name} is too long ({len(text)} characters)")
    number = {n: _float(n, query[n]) for n in _FLOATS if n in query}
    whole = {n: _int(n, query[n]) for n in _INTS if n in query}
    text = {n: query[n] for n in _TEXTS if n in query}
    band = (
        number.pop("band_low_rad_s", DEFAULT_BAND_RAD_S[0]),
        number.pop("band_high_rad_s", DEFAULT_BAND_RAD_S[1]),
    )
    requirements = Requirements(
        min_mode1_damping=number.pop("min_mode1_damping", 0.0),
        min_gain_margin_db=number.pop("min_gain_margin_db", 0.0),
    )
    disturbance = number.pop("disturbance_hz", BEAM_M_DISTURBANCE_HZ)
    if "ts_s" in number:
        number["dt"] = number.pop("ts_s")
    settings = LoopSettings(**number, **whole, **text, band_rad_s=band)
    return Request(settings, requirements, disturbance)
