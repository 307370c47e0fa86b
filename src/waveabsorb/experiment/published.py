"""The thesis' measurements (Tables 3–5) that the emulated experiment is compared with."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class FreeDecayRow:
    """A free decay (thesis Table 3), measured or emulated: mode, frequency (Hz) and ζ."""

    mode: int
    frequency_hz: float
    damping_ratio: float


@dataclass(frozen=True)
class PublishedControlledDecay:
    """A measured controlled decay: law, frequency (Hz) and damping ratio."""

    law: str
    frequency_hz: float
    damping_ratio: float


@dataclass(frozen=True)
class PublishedForced:
    """A measured forced-response reduction: initial/final amplitude ratio and dB."""

    law: str
    amplitude_ratio: float
    reduction_db: float


@dataclass(frozen=True)
class PublishedSources:
    """Where each table is printed in the thesis."""

    free_decay: str
    initial_condition: str
    forced: str


@dataclass(frozen=True)
class Published:
    """The thesis' Tables 3 (free decay), 4 (initial condition) and 5 (forced)."""

    free_decay: tuple[FreeDecayRow, ...]
    initial_condition: tuple[PublishedControlledDecay, ...]
    forced: tuple[PublishedForced, ...]
    sources: PublishedSources


PUBLISHED = Published(
    free_decay=(
        FreeDecayRow(1, 0.95, 3.7e-3),
        FreeDecayRow(2, 17.0, 3.9e-3),
    ),
    initial_condition=(
        PublishedControlledDecay("none", 0.95, 3.9e-3),
        PublishedControlledDecay("sqrt-filter", 0.98, 3.7e-2),
        PublishedControlledDecay("derivative-filter", 0.96, 3.9e-2),
    ),
    forced=(
        PublishedForced("sqrt-filter", 5.0, 14.0),
        PublishedForced("derivative-filter", 3.35, 10.5),
    ),
    sources=PublishedSources(
        free_decay="Strong (1994) Table 3, §IV.B.2 (mode 2 at 500 Hz, 14 Hz high-pass FIR)",
        initial_condition="Table 4, §IV.B.3 (derivative excites mode 2 after ~30 s)",
        forced="Table 5, §IV.B.4 (1 Hz wheel disturbance; derivative: higher modes after ~55 s)",
    ),
)
"""The thesis' measured values, with where they are printed."""
