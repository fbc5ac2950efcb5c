"""Joint optimisation of a gait's timing per speed: Optuna's TPE sampler with failed and
unfaithful runs as constraint violations, a journal file as the study's storage (resumable, shareable by
processes), trials evaluated in batches on the sweep's worker pool."""
