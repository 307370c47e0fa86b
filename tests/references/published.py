"""Published values: BEAM.M's output (thesis Appendix B)."""

from __future__ import annotations

import numpy as np

#: The 16 natural frequencies (Hz) BEAM.M prints for the FSS beam (Appendix B, "eigen values"
#: converted to Hz as the listing does); exact to the digits printed.
APPENDIX_B_HZ = 1e3 * np.array(
    [
        0.00101324976094, 0.01775301423174, 0.04638342775662, 0.07923661265561,
        0.11935988578432, 0.22849778748830, 0.37813429140721, 0.56949274733975,
        0.61770877977266, 0.79596117358377, 1.16976439767046, 1.54850209877084,
        2.04634262642825, 2.68166333705337, 3.45392614581641, 4.22726231062265,
    ]
)  # fmt: skip
