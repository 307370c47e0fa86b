"""The Flexible Spacecraft Simulator experiment (thesis Chapter IV), emulated.

* :mod:`~waveabsorb.experiment.hardware`: the lab's hardware, wheel and hub settings
  (plain validated data, the ``[experiment]`` config table);
* :mod:`~waveabsorb.experiment.emulator`: the compiled sampled-data loop (imports Numba,
  with its kernels in :mod:`~waveabsorb.experiment.kernels`);
* :mod:`~waveabsorb.experiment.rig`: the beam on its hub, plants, controllers and gains;
* :mod:`~waveabsorb.experiment.runs`: the thesis' runs (Tables 3–5);
* :mod:`~waveabsorb.experiment.published`: the thesis' measured values;
* :mod:`~waveabsorb.experiment.identify`: damping identification from measured decays.

Nothing here is imported by ``import waveabsorb``.
"""
