"""Time responses of the linear sampled loop: the exact lifted recursion (:mod:`.lifted`) and
the BEAM.M forced and initial-condition responses (:mod:`.responses`)."""
