"""The thesis' measurements (Tables 3–5) that the emulated experiment is compared with."""

from __future__ import annotations

PUBLISHED = {
    "free_decay": [
        {"mode": 1, "frequency_hz": 0.95, "damping_ratio": 3.7e-3},
        {"mode": 2, "frequency_hz": 17.0, "damping_ratio": 3.9e-3},
    ],
    "initial_condition": [
        {"law": "none", "frequency_hz": 0.95, "damping_ratio": 3.9e-3},
        {"law": "sqrt-filter", "frequency_hz": 0.98, "damping_ratio": 3.7e-2},
        {"law": "derivative-filter", "frequency_hz": 0.96, "damping_ratio": 3.9e-2},
    ],
    "forced": [
        {"law": "sqrt-filter", "amplitude_ratio": 5.0, "reduction_db": 14.0},
        {"law": "derivative-filter", "amplitude_ratio": 3.35, "reduction_db": 10.5},
    ],
    "sources": {
        "free_decay": "Strong (1994) Table 3, §IV.B.2 (mode 2 at 500 Hz, 14 Hz high-pass FIR)",
        "initial_condition": "Table 4, §IV.B.3 (derivative excites mode 2 after ~30 s)",
        "forced": "Table 5, §IV.B.4 (1 Hz wheel disturbance; derivative: higher modes after ~55 s)",
    },
}
"""The thesis' measured values, with where they are printed."""
