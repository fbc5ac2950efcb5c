"""Hardware logs: the recorder and LowState formats, ingestion, the simulated treadmill that writes them."""
