"""Stage ingest: every recorder run under the given folders (real or simulated) into validated tables."""

from __future__ import annotations

import sys
from pathlib import Path

from pipeline.stages import run_stage

LOGS = ("--logs", dict(nargs="+", required=True, help="folders holding one recorder/LowState run per subfolder"))


def _body(args) -> None:
    from pipeline.hardware.formats import LogError
    from pipeline.hardware.ingest import ingest
    from pipeline.study.tables import write_tables

    try:
        runs, strides = ingest([Path(p) for p in args.logs])
    except LogError as err:
        print(f"ingest: {err}", file=sys.stderr)
        sys.exit(2)
    write_tables(runs, strides, Path(args.out))
    counts = runs["status"].value_counts().to_dict() if len(runs) else {}
    print(f"ingested {len(runs)} runs from {', '.join(args.logs)}: {counts}")


def main(argv=None) -> None:
    run_stage(__doc__, [LOGS, "--out"], _body, argv)


if __name__ == "__main__":
    main()
