"""The export layer: the designed controller leaves Python — second-order sections
(:mod:`.sections`), their coefficients in a target's precision and what that does to the
loop (:mod:`.quantize`), the reference stepping every target must reproduce
(:mod:`.reference`), the C99, JSON and Python writers (:mod:`.writers`, :mod:`.c_code`), and
the compiled C controller loaded back for tests and the emulator (:mod:`.compiled`)."""
