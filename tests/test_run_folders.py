"""Run folders on resume: a folder is done only when its completeness marker lists every file at the size
written; a half-written, truncated or emptied file is found and the run recomputed; stale temporary
folders of dead processes are removed."""

from __future__ import annotations

import pandas as pd

from pipeline.sim.simulate import RunResult
from pipeline.study.runs import MARKER, incomplete, is_complete, write_run
from pipeline.study.sweep import _remove_stale_temporaries


def written(tmp_path):
    result = RunResult(log=pd.DataFrame(), meta={"status": "ok", "reason": ""},
                       strides=pd.DataFrame({"t_start": [0.0, 0.2], "t_end": [0.2, 0.4]}))  # fmt: skip
    energy = pd.DataFrame({"t_start": [0.0, 0.2], "cot": [1.5, 1.6]})
    return write_run(result, tmp_path, "run", log="none", energy=energy)


def test_a_written_run_is_complete(tmp_path):
    path = written(tmp_path)
    assert is_complete(path) and (path / MARKER).is_file()
    assert incomplete(tmp_path / "other") == "not run"


def test_truncated_emptied_or_missing_files_are_found(tmp_path):
    path = written(tmp_path)
    (path / "energy.csv").write_text((path / "energy.csv").read_text()[:-5])  # half a file
    assert "energy.csv is" in incomplete(path)
    path = written(tmp_path)
    (path / "meta.json").write_text("")
    assert "meta.json is 0 bytes" in incomplete(path)
    path = written(tmp_path)
    (path / "strides.csv").unlink()
    assert incomplete(path) == "strides.csv missing"
    path = written(tmp_path)
    (path / MARKER).unlink()  # a folder of an older code, or a write that stopped before its marker
    assert incomplete(path) == f"no {MARKER}"
    (path / MARKER).write_text("{")
    assert incomplete(path) == f"{MARKER} unreadable"


def test_stale_temporaries_are_removed(tmp_path):
    stale = tmp_path / ".tmp-run-999999999"
    stale.mkdir()
    (stale / "meta.json").write_text("{}")
    _remove_stale_temporaries(tmp_path)
    assert not stale.exists()
