"""References shared by tests and benchmarks, each derived independently of the package:
mpmath roots and textbook matrices (:mod:`.beams`), an extended-precision closed loop
(:mod:`.mp_loop`), published values (:mod:`.published`), and the recorded command output
that shows behaviour unchanged (:mod:`.record_cli_golden`)."""
