"""The DVC stages' command lines (dvc.yaml), one thin module each: parse the arguments, read params.yaml,
call the stage's code, write the paths given.  Each imports only what its stage needs, so the
dependencies dvc.yaml lists for it can be checked (``tests/test_dvc_dependencies.py``).

    python -m pipeline.stages.smoke      --params params.yaml --out reports/smoke.json
    python -m pipeline.stages.sweep      --params params.yaml --out data/sim/paper
    python -m pipeline.stages.figures    --params params.yaml --sweep data/sim/paper --out reports/figures
    python -m pipeline.stages.treadmill  --params params.yaml --out data/sim/treadmill
    python -m pipeline.stages.ingest     --logs data/raw/hardware data/sim/treadmill --out data/processed/hardware
    python -m pipeline.stages.fig5       --params params.yaml --hardware data/processed/hardware --out ...png
    python -m pipeline.stages.claims     --params params.yaml --sweep data/sim/paper --hardware ... --out ...
    python -m pipeline.stages.recordings --params params.yaml --sweep data/sim/paper --out reports/recordings
    python -m pipeline.stages.aggregate  --runs data/sim/runs --out data/sim/adhoc   # any run folders
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from controller.gait import Gait
from pipeline.analysis.sweeps import GAIT_PARAMETERS
from pipeline.study import MachineError, read_params_file
from pipeline.study.design import SweepSpec
from robot.schema import ConfigError, validate

#: the command-line options the stages share: flag -> argparse keywords
OPTIONS = {
    "--params": dict(default="params.yaml", help="the composed configuration (params.yaml)"),
    "--out": dict(required=True, help="what the stage writes"),
    "--sweep": dict(required=True, help="the sweep's table folder (runs.csv, strides.csv, runs/)"),
    "--hardware": dict(default=None, help="the ingested treadmill tables"),
}


def run_stage(description: str, flags: list[str], body: Callable[[argparse.Namespace], None], argv=None) -> None:
    """Parse the stage's options (``flags``: keys of ``OPTIONS``, or ``(flag, keywords)`` pairs) and run
    ``body(args)``; a configuration error ends the stage with its message (exit status 2), not a
    traceback."""
    parser = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    for flag in flags:
        name, keywords = (flag, OPTIONS[flag]) if isinstance(flag, str) else flag
        parser.add_argument(name, **keywords)
    args = parser.parse_args(argv)
    try:
        body(args)
    except ConfigError as err:
        print(f"configuration error: {err}", file=sys.stderr)
        sys.exit(2)
    except MachineError as err:
        print(f"machine error: {err}", file=sys.stderr)
        sys.exit(3)
    except OSError as err:  # a path the stage cannot write or read (not a folder, a read-only disk, full)
        print(f"machine error: {os_error(err)}", file=sys.stderr)
        sys.exit(3)
    except KeyboardInterrupt as err:  # Ctrl-C: a sweep's says what finished and how to resume
        print(str(err) or "interrupted", file=sys.stderr)
        sys.exit(130)


def os_error(err: OSError) -> str:
    """An ``OSError`` in one line: the path and the system's reason."""
    where = f"{err.filename}: " if err.filename else ""
    return f"{where}{err.strerror or err}"


def read_params(path: str) -> dict:
    """A params file as plain data (``pipeline.study.read_params_file``: one line naming the file where it is
    missing, not YAML, empty or not a mapping).  The stages that simulate check its schema too
    (``pipeline.study.config.load_params``); the report stages read only ``gait`` and ``sweep``, each
    validated by its dataclass."""
    return read_params_file(path)


def report_config(path: str) -> tuple[dict[str, float], SweepSpec]:
    """(the gait {duty_factor, phase_shift, stride_duration}, the sweep design) of a params file, each
    validated by its dataclass: all the report stages read of the configuration (nothing of the
    simulator)."""
    data = read_params(path)
    gait = validate(Gait, data.get("gait", {}), prefix="gait.")
    sweep = validate(SweepSpec, data.get("sweep", {}), prefix="sweep.")
    numbers = {k: getattr(gait, k) for k in GAIT_PARAMETERS}
    return numbers, sweep
