"""The modal-model kind: a structure known by its modes (FE or test) — natural frequencies,
damping ratios and mode-shape values at its inputs and outputs (:mod:`.description`), read
from a ``[modal]`` TOML table (:mod:`.parse`) and written back (:mod:`.write`). The plant
layer turns it into the same :class:`~waveabsorb.plant.modal.ModalPlant` a beam gives."""
