"""References shared by tests and benchmarks, each derived independently of the package:
mpmath roots and textbook matrices (:mod:`.beams`), an extended-precision closed loop
(:mod:`.mp_loop`), published values (:mod:`.published`), the recorded command output
that shows behaviour unchanged (:mod:`.record_cli_golden`), and a 3-D frame's FE model
rebuilt in OpenSees (:mod:`.opensees`)."""
