"""dvc.yaml matches the code: every project file a stage's entry point imports (transitively, by the
import statements in the source, also those inside functions) is a dependency of that stage, so changing
it reruns the stage."""

from __future__ import annotations

import ast
import shlex
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("robot", "controller", "pipeline")


def module_file(name: str) -> Path | None:
    """The project file of module ``name`` (a package's ``__init__.py``), or None outside the project."""
    if name.split(".")[0] not in PACKAGES:
        return None
    base = ROOT.joinpath(*name.split("."))
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def imports_of(path: Path) -> set[str]:
    """Modules imported anywhere in ``path`` but under ``if TYPE_CHECKING:`` (absolute imports; ``from a.b
    import c`` gives a.b and a.b.c)."""
    out: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING":
            return
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
            out.update(f"{node.module}.{a.name}" for a in node.names)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(path.read_text()))
    return out


def closure(module: str) -> set[Path]:
    """Every project file ``module`` needs: its own, what it imports, their packages' ``__init__``s."""
    seen: set[Path] = set()
    todo = [module]
    while todo:
        name = todo.pop()
        parts = name.split(".")
        for k in range(1, len(parts) + 1):  # importing a.b.c runs a/__init__ and a/b/__init__ too
            f = module_file(".".join(parts[:k]))
            if f is not None and f not in seen:
                seen.add(f)
                todo.extend(imports_of(f))
    return seen


def stages() -> dict[str, dict]:
    """The stages of dvc.yaml and of the pipelines outside the default one (sensitivity/dvc.yaml: their
    paths relative to the repository root, wdir ..)."""
    out = {}
    for name, stage in yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"].items():
        if "foreach" in stage:  # one stage per item, its ${item.*} and ${key} filled in
            for key, item in stage["foreach"].items():
                text = yaml.safe_dump(stage["do"]).replace("${key}", key)
                for k, v in item.items():
                    text = text.replace("${item." + k + "}", str(v))
                out[f"{name}@{key}"] = yaml.safe_load(text)
        else:
            out[name] = stage
    for extra in sorted(ROOT.glob("*/dvc.yaml")):
        for name, stage in yaml.safe_load(extra.read_text())["stages"].items():
            assert stage.get("wdir") == "..", f"{extra}: stage {name} should run from the repository root"
            out[f"{extra.parent.name}/{name}"] = stage
    return out


def entry_module(cmd: str) -> str:
    words = shlex.split(cmd)
    return words[words.index("-m") + 1]


def covered(path: Path, deps: list[str]) -> bool:
    rel = path.relative_to(ROOT)
    return any(rel == Path(d) or Path(d) in rel.parents for d in deps)


@pytest.mark.parametrize("name", sorted(stages()))
def test_stage_lists_every_file_it_imports(name):
    stage = stages()[name]
    module = entry_module(stage["cmd"])
    assert module_file(module) is not None, f"{name}: {module} is not a project module"
    deps = [d for d in stage.get("deps", [])]
    missing = sorted(str(f.relative_to(ROOT)) for f in closure(module) if not covered(f, deps))
    assert not missing, f"dvc.yaml stage {name!r} imports these but does not list them as deps: {missing}"
    for d in deps:
        assert (ROOT / d).exists() or d.startswith("data/"), f"{name}: dependency {d} does not exist"


def test_closure_finds_nested_imports(tmp_path):
    """The import walk sees an import inside a function (the stages import lazily)."""
    f = ROOT / "pipeline" / "stages" / "sweep.py"
    assert "pipeline.study.sweep" in imports_of(f)
    assert ROOT / "pipeline" / "sim" / "plant.py" in closure("pipeline.stages.sweep")


def test_the_committed_lock_records_the_code_in_the_tree():
    """Every git-tracked dependency of the default pipeline hashes as ``dvc.lock`` records it: a change of
    code without ``./run repro`` (which rewrites the lock) would make a fresh clone's repro rerun that stage
    and change the committed lock.  Outputs are not compared (a checkout holds none of them)."""
    import json
    import subprocess

    dvc = ROOT / ".venv" / "bin" / "dvc"
    if not dvc.exists():
        pytest.skip("no .venv/bin/dvc (./run builds the environment)")
    proc = subprocess.run(
        [str(dvc), "status", "--json", "dvc.yaml"], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    status = json.loads(proc.stdout or "{}")
    tracked = set(
        subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    )

    def in_git(path: str) -> bool:
        return path in tracked or any(f.startswith(path.rstrip("/") + "/") for f in tracked)

    stale = sorted(
        f"{stage}: {path}"
        for stage, changes in status.items()
        for change in changes
        if isinstance(change, dict)
        for path, how in change.get("changed deps", {}).items()
        if how == "modified" and in_git(path)
    )
    assert not stale, f"dvc.lock records other bytes of these dependencies (./run repro rewrites it): {stale}"
