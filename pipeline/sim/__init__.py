"""One run: the MuJoCo plant, the run loop, the per-tick log."""
