"""The Flexible Spacecraft Simulator experiment (thesis Chapter IV), emulated.

* :mod:`~waveabsorb.experiment.hardware` — the lab's hardware, wheel and hub settings
  (plain validated data, the ``[experiment]`` config table);
* :mod:`~waveabsorb.experiment.emulator` — the compiled sampled-data loop (imports Numba);
* :mod:`~waveabsorb.experiment.thesis` — the thesis' runs and published values.

Nothing here is imported by ``import waveabsorb``.
"""
