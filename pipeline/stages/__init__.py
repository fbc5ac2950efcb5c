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

from omegaconf import OmegaConf

from robot.schema import ConfigError, validate


def run_stage(description: str, add_arguments: Callable[[argparse.ArgumentParser], None], body, argv=None) -> None:
    """Parse the stage's arguments and run ``body(args)``; a configuration error ends the stage with its
    message (exit status 2), not a traceback."""
    parser = argparse.ArgumentParser(description=description)
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        body(args)
    except ConfigError as err:
        print(f"configuration error: {err}", file=sys.stderr)
        sys.exit(2)


def load_sections(path: str, **sections: type) -> dict:
    """Only the named sections of a params file, each validated by its dataclass (``gait=BoundingGait``):
    the report stages read the gait and the sweep design and nothing of the simulator."""
    data = OmegaConf.to_container(OmegaConf.load(path), resolve=True)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: not a mapping of configuration sections")
    return {name: validate(cls, data.get(name, {}), prefix=f"{name}.") for name, cls in sections.items()}
