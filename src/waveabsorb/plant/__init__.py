"""The plant layer: the truncated modal plant in state space (:mod:`.modal`) and its sampled
models, zero-order hold and Tustin (:mod:`.sampled`)."""
