"""The loop layer, in the order a study uses it: settings and setup (:mod:`.setup`), state-space
assembly (:mod:`.assembly`), poles per mode (:mod:`.poles`), frequency responses and margins
(:mod:`.frequency`), gain sweeps (:mod:`.sweep`), the exact non-truncated loop
(:mod:`.exact`) and the truncation study (:mod:`.truncation`)."""
