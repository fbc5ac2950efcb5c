"""Compose ``conf/`` (Hydra) into ``params.yaml``, the file ``dvc repro`` reads.

python -m pipeline.params            # rewrite params.yaml from conf/
python -m pipeline.params --check    # exit 1 if params.yaml is out of step with conf/
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

ROOT = Path(__file__).resolve().parent.parent


def composed(overrides: list[str] | None = None) -> dict:
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose(config_name="config", overrides=overrides or [])
    return OmegaConf.to_container(cfg, resolve=True)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true")
    parser.add_argument("--out", default=str(ROOT / "params.yaml"))
    args = parser.parse_args(argv)
    text = OmegaConf.to_yaml(OmegaConf.create(composed()))
    out = Path(args.out)
    if args.check:
        current = OmegaConf.to_container(OmegaConf.load(out)) if out.exists() else None
        if current != composed():
            print(f"{out} is out of step with conf/: run python -m pipeline.params", file=sys.stderr)
            sys.exit(1)
        return
    out.write_text("# Composed from conf/ by python -m pipeline.params; do not edit by hand.\n" + text)


if __name__ == "__main__":
    main()
