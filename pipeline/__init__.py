"""The pipeline, by stage of the data flow: one run (``sim``), many runs (``study``), analysis on tables
(``analysis``), hardware logs (``hardware``), what a person reads (``report``), the DVC stages' command
lines (``stages``), and ``run`` (a single run or a Hydra multirun)."""
