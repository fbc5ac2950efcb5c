"""Stage paper_law_changes: each documented change to the paper's stance law (PAPER_LAW_CHANGES) on its
own, over the paper's feasible ranges (paper_law.changes_step), into OUT/<change>/{runs,strides}.csv."""

from __future__ import annotations

from pathlib import Path

from pipeline.stages import run_stage


def slug(name: str) -> str:
    return name.replace(" ", "_").replace(".", "")


def _body(args) -> None:
    from pipeline.study.config import PAPER_LAW_CHANGES, load_params
    from pipeline.study.sweep import paper_range_specs, paper_sweep

    study = load_params(args.params)
    for change in PAPER_LAW_CHANGES:
        changed = study.paper_law_study(change)
        print(f"paper's law, change: {change}")
        specs = paper_range_specs(changed, study.paper_law.changes_step)
        paper_sweep(changed, Path(args.out) / slug(change), specs)


def main(argv=None) -> None:
    run_stage(__doc__, ["--params", "--out"], _body, argv)


if __name__ == "__main__":
    main()
