"""The robustness layer: uncertain parameters (:mod:`.uncertainty`), their samples
(:mod:`.sampling`), the evaluation of a batch of perturbed designs (:mod:`.evaluate`), its
execution on Dask (:mod:`.execute`), the Parquet store with resume (:mod:`.store`) and the
campaign's summary (:mod:`.summary`)."""
