"""Stage smoke: build both engines from the description, check they agree, hold the stand pose."""

from __future__ import annotations

import json
from pathlib import Path

from pipeline.stages import run_stage


def _body(args) -> None:
    from pipeline.sim.smoke import check
    from pipeline.study.config import load_params

    metrics = check(load_params(args.params).sim.timestep, 4.0)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(metrics, indent=2) + "\n")
    print(json.dumps(metrics, indent=2))
    if not metrics["finite"] or abs(metrics["mass_mujoco_kg"] - metrics["mass_pinocchio_kg"]) > 1e-9:
        raise SystemExit("smoke check failed: engines disagree or the state is not finite")


def main(argv=None) -> None:
    run_stage(__doc__, ["--params", "--out"], _body, argv)


if __name__ == "__main__":
    main()
