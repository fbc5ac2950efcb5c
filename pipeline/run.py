"""Run one configuration and print its summary.

    python -m pipeline.run                                  # the default configuration (conf/)
    python -m pipeline.run speed=1.5 gait.stride_duration=0.26
    python -m pipeline.run controller.stance_law=authors run.save_log=record

Hydra composes ``conf/``; the run is validated before anything is simulated, written to
``run.out_dir/<name>`` (name from the configuration; see pipeline/runs.py) and summarised on stdout.
A failing simulation is a result (status "failed" with its reason), not an error: the exit code is 0.
A bad configuration exits with status 2 and a message naming the parameter.
"""

from __future__ import annotations

import sys

import hydra
from omegaconf import DictConfig

from pipeline.sim.simulate import simulate
from pipeline.study.config import ConfigError, study_from_config
from pipeline.study.runs import energy_of, run_name, summary, write_run


def run_config(cfg: DictConfig) -> dict:
    """Simulate and write one configuration; returns its metadata."""
    study = study_from_config(cfg)
    spec = study.run_spec()
    result = simulate(spec)
    energy = energy_of(result, study.energetics)
    name = run_name(spec)
    path = write_run(result, study.run.out_dir, name, log=study.run.log, energy=energy)
    print(summary(result, spec))
    if len(energy) and energy["valid"].any():
        cot = energy.loc[energy["valid"], "cot"]
        print(
            f"cost of transport (eq. 3): median {cot.median():.3f}, quartiles {cot.quantile(0.25):.3f}-"
            f"{cot.quantile(0.75):.3f} over {len(cot)} strides"
        )
    print(f"written: {path}")
    if study.run.record:
        from pipeline.report.recording import record

        target = path / "recording.rrd"
        cost = record(result.log, result.meta, result.strides, energy, target, name=name)
        print(f"recording: {target} ({cost['bytes'] / 1e6:.1f} MB); open it with: rerun {target}")
    return result.meta


@hydra.main(config_path="../conf", config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    try:
        run_config(cfg)
    except ConfigError as err:
        print(f"configuration error: {err}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
