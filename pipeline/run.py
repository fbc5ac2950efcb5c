"""Run one configuration and print its summary.

    python -m pipeline.run                                  # the default configuration (conf/)
    python -m pipeline.run speed=1.5 gait.stride_duration=0.26
    python -m pipeline.run controller.stance_law=authors run.save_log=record

Hydra composes ``conf/``; the run is validated before anything is simulated, written to
``run.out_dir/<name>`` (name from the configuration; see pipeline/study/runs.py) and summarised on stdout,
with the settings it changed from the default.  A multirun (``-m``) also writes one table of all its runs,
``runs.csv`` and ``strides.csv`` in its folder (``outputs/hydra/multirun/<date>_<time>/``), and prints it.
A failing simulation is a result (status "failed" with its reason), not an error: the exit code is 0.
A bad configuration exits with status 2 and a message naming the parameter.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import hydra
import pandas as pd
from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from pipeline import ROOT
from pipeline.analysis.energetics import MEASURES
from pipeline.sim.simulate import RunResult, simulate
from pipeline.study.config import ConfigError, study_from_config
from pipeline.study.runs import (
    energy_of,
    is_complete,
    read_energy,
    read_meta,
    read_strides,
    run_name,
    summary,
    write_run,
)


def run_config(cfg: DictConfig, changed: list[str] = ()) -> dict:
    """Simulate and write one configuration (or, when its run folder is already complete and
    ``run.rerun`` is false, read it back: an interrupted multirun resumes); returns its metadata.
    ``changed``: the settings given on the command line, which the summary names."""
    study = study_from_config(cfg)
    print("settings changed from the default: " + (" ".join(changed) if changed else "none (the default run)"))
    spec = study.run_spec()
    name = run_name(spec)
    path = Path(study.run.out_dir) / name
    if is_complete(path) and not study.run.rerun:
        result = RunResult(pd.DataFrame(), read_meta(path), read_strides(path))
        energy = read_energy(path)
        print(f"already done (run.rerun=true to simulate again): {path}")
    else:
        _check_writable(Path(study.run.out_dir))
        result = simulate(spec)
        energy = energy_of(result, study.energetics)
        path = write_run(result, study.run.out_dir, name, log=study.run.log, energy=energy)
    print(summary(result, spec))
    if len(energy) and energy["valid"].any():
        valid = energy[energy["valid"].astype(bool)]
        print(f"cost of transport on {spec.actuator.plant}, median over {len(valid)} strides (quartiles):")
        for column, words in MEASURES.items():
            cot = valid[column]
            print(f"  {words}: {cot.median():.3f} ({cot.quantile(0.25):.3f}-{cot.quantile(0.75):.3f})")
        copper = valid["energy_copper"].sum() / valid["energy_electrical"].sum()
        print(f"  copper loss: {copper:.0%} of the electrical energy ({study.energetics.regeneration} regeneration)")
    print(f"written: {path}")
    job_dir = _job_dir()
    if job_dir is not None:  # a multirun's job: where its run is, for the multirun's table
        (job_dir / RUN_FILE).write_text(f"{Path(study.run.out_dir).resolve()}\n{name}\n")
    if study.run.record and len(result.log):
        from pipeline.report.recording import record

        target = path / "recording.rrd"
        cost = record(result.log, result.meta, result.strides, energy, target, name=name)
        print(f"recording: {target} ({cost['bytes'] / 1e6:.1f} MB); open it with: rerun {target}")
    return result.meta


def _check_writable(out_dir: Path) -> None:
    """An output folder that cannot be written is a configuration error before simulating."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        probe = out_dir / f".write-test-{os.getpid()}"
        probe.write_text("")
        probe.unlink()
    except OSError as err:
        raise ConfigError(f"run.out_dir {out_dir} cannot be written: {err.strerror}") from None


#: the file in a multirun job's folder naming its run (its out_dir and name), for ``MultirunTable``
RUN_FILE = "run.txt"


def _job_dir() -> Path | None:
    """A multirun job's own folder (Hydra's), or None in a single run."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    if not HydraConfig.initialized() or HydraConfig.get().mode != RunMode.MULTIRUN:
        return None
    folder = Path(HydraConfig.get().runtime.output_dir)
    folder.mkdir(parents=True, exist_ok=True)
    return folder


class MultirunTable(Callback):
    """At a multirun's end: one table of the runs its jobs wrote (``runs.csv``, ``strides.csv`` in the
    multirun's folder, as ``pipeline.stages.aggregate`` makes them), and its rows on stdout."""

    def on_multirun_end(self, config: DictConfig, **kwargs) -> None:
        from pipeline.study.sweep import aggregate

        sweep_dir = Path(config.hydra.sweep.dir)
        found = sorted(sweep_dir.glob(f"*/{RUN_FILE}"), key=lambda f: int(f.parent.name))
        runs = [f.read_text().split("\n")[:2] for f in found]
        if not runs:
            print(f"multirun: no job wrote a run ({sweep_dir})")
            return
        tables = [aggregate(folder, [name]) for folder, name in runs]
        table = pd.concat([r for r, _ in tables], ignore_index=True)
        strides = pd.concat([s for _, s in tables], ignore_index=True)
        table.to_csv(sweep_dir / "runs.csv", index=False)
        strides.to_csv(sweep_dir / "strides.csv", index=False)
        columns = [
            c
            for c in (
                "speed",
                "pattern",
                "duty_factor",
                "phase_shift",
                "stride_duration",
                "status",
                "median_cot",
                "reason",
            )
            if c in table
        ]
        print(
            f"multirun: {len(table)} runs, {sum(table['status'] == 'faithful')} faithful "
            f"(median COT: eq. 3); table: {sweep_dir / 'runs.csv'}"
        )
        with pd.option_context("display.width", 120, "display.max_colwidth", 40):
            print(table[columns].to_string(index=False))


# an absolute path: a console command (gait-run) runs from .venv/bin, not beside this file
@hydra.main(config_path=str(ROOT / "conf"), config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    hc = HydraConfig.get()
    multirun = hc.mode == RunMode.MULTIRUN
    try:
        run_config(cfg, list(hc.overrides.task))
    except ConfigError as err:
        job = f" in job {hc.job.num} ({', '.join(hc.overrides.task)})" if multirun else ""
        print(f"configuration error{job}: {err}", file=sys.stderr)
        if not multirun:  # a multirun's other jobs go on
            sys.exit(2)


def cli() -> None:
    """``main``, after one check Hydra's SLURM launcher would otherwise end in a traceback: a multirun on
    ``hydra/launcher=cluster`` needs SLURM's sbatch and srun here."""
    from pipeline.study.sweep import slurm_available

    if any(a.replace(" ", "") == "hydra/launcher=cluster" for a in sys.argv[1:]) and not slurm_available():
        print(
            "configuration error: hydra/launcher=cluster needs a SLURM cluster, and this machine has no "
            "sbatch/srun on PATH (hydra/launcher=local_submitit runs the same jobs here)",
            file=sys.stderr,
        )
        sys.exit(2)
    main()


if __name__ == "__main__":
    cli()
