"""What is read from disk is checked before it is believed, and a fault of the machine is an error, never
a result: a warm start is unpickled only with this clone's signature; a full disk stops a sweep with no
complete folder of the run it hit, and the sweep resumed afterwards gives the uninterrupted sweep's bytes."""

from __future__ import annotations

import errno
import pickle
import zlib

import pytest

from controller.bounding import ControllerParams
from controller.gait import Gait
from controller.protocol import ProtocolSettings
from pipeline.sim.simulate import RunSpec
from pipeline.study import MachineError, sweep, warmstart
from pipeline.study.runs import is_complete

#: the impulse law, a short protocol: the cheapest runs, for the machinery
SPEC = RunSpec(
    speed=0.5,
    controller=ControllerParams(),
    protocol=ProtocolSettings(hold_time=0.3, transition_strides=2, settle_strides=1, record_strides=3),
)


class _Planted:
    """A pickle that, loaded, writes a file: what a planted snapshot could run."""

    def __init__(self, target: str) -> None:
        self.target = target

    def __reduce__(self):
        return (open, (self.target, "w"))


def test_a_planted_snapshot_is_never_unpickled(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(warmstart, "_MEMO", warmstart.OrderedDict())
    target = tmp_path / "pwned"
    path = tmp_path / "cache" / f"{warmstart.warm_key(SPEC)}.snapshot"
    path.parent.mkdir()
    planted = zlib.compress(pickle.dumps(_Planted(str(target))))
    for attempt in (planted, warmstart.MAGIC + b"\0" * 32 + planted):  # unsigned, and signed with another key
        path.write_bytes(attempt)
        warmstart._MEMO.clear()
        data = warmstart.warm_start(SPEC, path.parent)
        assert not target.exists()
        assert "not signed by this clone's key, never loaded" in capsys.readouterr().err
        assert data == warmstart.snapshot(SPEC)  # computed again, and the file replaced by a signed one
        assert path.read_bytes().startswith(warmstart.MAGIC) and warmstart._read(path) == data


def test_a_refused_key_folder_stops_the_sweep_and_keeps_no_failed_run(tmp_path, monkeypatch):
    import os

    key = tmp_path / "cache" / "warm_start.key"
    key.parent.mkdir()
    os.chmod(key.parent, 0o777)
    monkeypatch.setattr(warmstart, "KEY_FILE", key)
    with pytest.raises(MachineError, match="is writable by others"):
        sweep.run_many([SPEC], tmp_path / "out", workers=1, log="none", quiet=True, warm=tmp_path / "warm")
    assert not [p for p in (tmp_path / "out").iterdir() if not p.name.startswith(".")]
    # and where the folder is refused in a worker (checked there too): a machine error, not a failed run
    monkeypatch.setattr(warmstart, "_key", lambda path=key: (_ for _ in ()).throw(MachineError("refused")))
    with pytest.raises(MachineError, match="refused"):
        sweep._run_one("a_run", SPEC, str(tmp_path / "out"), "none", sweep.EnergySettings(), str(tmp_path / "w2"))
    assert not (tmp_path / "out" / "a_run").exists()


@pytest.mark.parametrize("content", [b"\x80\x05garbage", pickle.dumps({"not": "a run"})])
def test_a_signed_snapshot_that_does_not_load_is_computed_again(tmp_path, monkeypatch, capsys, content):
    # a cache corrupted before it was signed: a corrupt cache, not a failed run
    monkeypatch.setattr(warmstart, "_MEMO", warmstart.OrderedDict())
    path = tmp_path / f"{warmstart.warm_key(SPEC)}.snapshot"
    path.write_bytes(warmstart._signed(zlib.compress(content)))
    data = warmstart.warm_start(SPEC, tmp_path)
    assert "signed but does not load" in capsys.readouterr().err
    assert data == warmstart.snapshot(SPEC) and warmstart._read(path) == data


def test_the_clones_key_is_private_and_kept(tmp_path):
    key_file = tmp_path / "key"
    key = warmstart._key(key_file)
    assert len(key) == 32 and warmstart._key(key_file) == key
    assert key_file.stat().st_mode & 0o777 == 0o600
    key_file.write_bytes(b"short")
    with pytest.raises(OSError, match="not a warm-start key"):
        warmstart._key(key_file)


def test_a_full_disk_stops_the_sweep_and_keeps_no_complete_folder(tmp_path, monkeypatch):
    specs = [RunSpec(**{**SPEC.__dict__, "gait": Gait(duty_factor=g)}) for g in (0.22, 0.26)]
    names = sweep.run_many(specs, tmp_path / "clean", workers=1, log="none", quiet=True, warm=False)
    real = sweep.write_run

    def full_disk(result, out_dir, name, **kwargs):
        if name == names[1]:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(result, out_dir, name, **kwargs)

    monkeypatch.setattr(sweep, "write_run", full_disk)  # the pool's workers fork from this process
    with pytest.raises(MachineError, match="No space left on device.*the sweep stopped with 1 of 2 runs complete"):
        sweep.run_many(specs, tmp_path / "full", workers=1, log="none", quiet=True, warm=False)
    assert is_complete(tmp_path / "full" / names[0]) and not (tmp_path / "full" / names[1]).exists()
    monkeypatch.setattr(sweep, "write_run", real)
    assert sweep.run_many(specs, tmp_path / "full", workers=1, log="none", quiet=True, warm=False) == names
    for name in names:
        for f in ("meta.json", "strides.csv", "energy.csv", "complete.json"):
            assert (tmp_path / "full" / name / f).read_bytes() == (tmp_path / "clean" / name / f).read_bytes()


@pytest.mark.parametrize(
    "text, message",
    [
        (None, "does not exist"),
        ("", "is empty"),
        ("speed: [1,\n gait: x\n", "line 3: not valid YAML"),
        ("- a\n- b\n", "must be a mapping"),
        ("speed: 0.5\n", "has no schema key, this code's configuration schema is"),
        ("schema: schema-abc\nspeed: 0.5\n", "has schema schema-abc, this code's configuration schema is"),
    ],
    ids=["missing", "empty", "yaml", "list", "older", "other"],
)
def test_a_params_file_is_refused_with_one_line(tmp_path, text, message):
    from pipeline.study.config import ConfigError, load_params

    path = tmp_path / "params.yaml"
    if text is not None:
        path.write_text(text)
    with pytest.raises(ConfigError, match=message) as err:
        load_params(path)
    assert "\n" not in str(err.value)


def test_a_stage_names_the_bad_params_file_and_exits_2(tmp_path, capsys):
    from pipeline.stages import sweep as stage

    with pytest.raises(SystemExit) as end:
        stage.main(["--params", str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "out")])
    assert end.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        f"configuration error: params file {tmp_path / 'missing.yaml'} does not exist (./run params writes params.yaml)"
    ]


def _params(path, **changes):
    """A complete params file (the default's) with ``changes``: section -> dict of keys (None: drop the
    section; a value None inside: drop the key)."""
    import yaml

    from pipeline.study.params import composed

    data = composed()
    for section, keys in changes.items():
        if keys is None:
            data.pop(section)
            continue
        for k, v in keys.items():
            if v is None:
                data[section].pop(k)
            else:
                data[section][k] = v
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"actuator": None}, "lacks the section actuator: a params file holds every setting"),
        ({"gait": {"lead": None}}, "lacks gait.lead: a params file holds every setting"),
        ({"sweep": {"speeds": []}}, "sweep: speeds must hold at least one speed, got []"),
    ],
    ids=["section", "key", "no-speeds"],
)
def test_an_incomplete_or_empty_design_is_refused_and_nothing_removed(tmp_path, capsys, changes, message):
    from pipeline.stages import sweep as stage

    out = tmp_path / "out"
    kept = out / "runs" / "v0.50_a_run_of_before"
    kept.mkdir(parents=True)
    (kept / "meta.json").write_text("{}")
    (out / "runs.csv").write_text("run\n")
    with pytest.raises(SystemExit) as end:
        stage.main(["--params", str(_params(tmp_path / "p.yaml", **changes)), "--out", str(out)])
    assert end.value.code == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("configuration error:") and message in line
    assert (kept / "meta.json").read_text() == "{}" and (out / "runs.csv").read_text() == "run\n"


def test_a_sweep_of_no_runs_removes_no_run_folder(tmp_path):
    (tmp_path / "a_run").mkdir()
    assert sweep.prune_runs(tmp_path, []) == 0 and (tmp_path / "a_run").is_dir()


def test_a_stage_that_cannot_write_its_output_says_so_in_one_line(tmp_path, capsys):
    from pipeline.stages import sweep as stage

    blocker = tmp_path / "a_file"
    blocker.write_text("")
    with pytest.raises(SystemExit) as end:
        stage.main(["--params", str(_params(tmp_path / "p.yaml")), "--out", str(blocker / "out")])
    assert end.value.code == 3
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line == f"machine error: {blocker / 'out' / 'runs'}: Not a directory"


@pytest.mark.parametrize(
    "override, message",
    [
        ("gait.dutyfactor=0.3", "no parameter gait.dutyfactor (did you mean gait.duty_factor?)"),
        ("actuator=nonesuch", "Could not find 'actuator/nonesuch' (options: a1, ideal)"),
    ],
)
def test_an_override_hydra_cannot_apply_is_named_in_one_line(override, message):
    from pipeline.study.config import ConfigError
    from pipeline.study.params import composed

    with pytest.raises(ConfigError) as err:
        composed([override])
    assert str(err.value).startswith(message) and "\n" not in str(err.value)


def test_the_composed_params_carry_this_schema_and_load():
    from pipeline.study.config import SCHEMA_KEY, schema_id, study_from_config
    from pipeline.study.params import composed

    data = composed()
    assert data[SCHEMA_KEY] == schema_id() and study_from_config(data) is not None


@pytest.mark.integration
def test_one_ctrl_c_stops_a_two_worker_sweep_and_its_workers(tmp_path):
    """SIGINT to the sweep's process group (what Ctrl-C in a terminal sends): the stage ends within seconds
    with one line saying what finished and how to resume, its workers gone, nothing half-written kept."""
    import os
    import signal
    import subprocess
    import sys
    import time

    import psutil
    from omegaconf import OmegaConf

    from pipeline.study.params import ROOT, composed
    from pipeline.study.runs import incomplete

    params = tmp_path / "params.yaml"
    # runs long enough to be under way when the signal comes, even when warm starts from earlier tests skip
    # their ramps (with 20 strides the whole sweep had finished within the 3 s)
    OmegaConf.save(OmegaConf.create(composed(["sweep=tiny", "protocol.record_strides=200"])), params)
    out = tmp_path / "sweep"
    cmd = [sys.executable, "-m", "pipeline.stages.sweep", "--params", str(params), "--out", str(out)]
    proc = subprocess.Popen(cmd, cwd=ROOT, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(psutil.Process(proc.pid).children(recursive=True)) < 2:
        time.sleep(0.2)
    workers = psutil.Process(proc.pid).children(recursive=True)
    assert len(workers) >= 2, "the sweep's workers never started"
    time.sleep(3.0)  # runs under way
    os.killpg(proc.pid, signal.SIGINT)
    t0 = time.monotonic()
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130 and time.monotonic() - t0 < 10
    assert err.strip().splitlines()[-1].startswith("interrupted: ") and "the same command resumes" in err
    assert not any(w.is_running() and w.status() != psutil.STATUS_ZOMBIE for w in workers)
    runs = out / "runs"
    assert all(incomplete(f) in ("", "not run") for f in runs.iterdir() if not f.name.startswith("."))


def test_a_sweep_whose_runs_all_fail_writes_its_tables_and_says_so(tmp_path, capsys):
    from pipeline.study.config import study_from_config
    from pipeline.study.params import composed

    # the trunk "too low" from the first tick: every run fails at once
    study = study_from_config(composed(["sweep=tiny", "controller=impulse", "protocol.failure.min_height=0.9"]))
    runs, strides = sweep.paper_sweep(study, tmp_path)
    assert len(runs) > 1 and (runs["status"] == "failed").all() and runs["median_cot"].isna().all()
    assert (tmp_path / "runs.csv").exists() and (tmp_path / "strides.csv").exists()
    assert "every one of its" in capsys.readouterr().out


def test_the_tiny_study_is_one_word():
    from pipeline.study.config import study_from_config, sweep_specs_from_config
    from pipeline.study.params import composed

    tiny = composed(["sweep=tiny"])
    study = study_from_config(tiny)
    assert study.protocol.record_strides == 4 and study.sweep.speeds == (0.5,)
    assert len(sweep_specs_from_config(tiny)) <= 5 and study.treadmill.duty_factor.start == 0.22


def test_a_same_size_edit_of_a_run_folder_is_recomputed_with_the_reason(tmp_path, capsys):
    from pipeline.study.runs import incomplete

    (name,) = sweep.run_many([SPEC], tmp_path, workers=1, log="none", quiet=True, warm=False)
    folder = tmp_path / name
    original = {f.name: f.read_bytes() for f in folder.iterdir()}
    energy = folder / "energy.csv"
    text = energy.read_text()
    digit = next(i for i, c in enumerate(text) if c.isdigit() and i > text.index("\n"))
    energy.write_text(text[:digit] + str((int(text[digit]) + 1) % 10) + text[digit + 1 :])  # one digit
    assert incomplete(folder) == "energy.csv changed since it was written (its SHA-256)"
    sweep.run_many([SPEC], tmp_path, workers=1, log="none", quiet=False, warm=False)
    assert f"recomputing {name} (energy.csv changed since it was written" in capsys.readouterr().out
    assert {f.name: f.read_bytes() for f in folder.iterdir() if f.name != "timing.json"} == {
        k: v for k, v in original.items() if k != "timing.json"
    }
    meta = folder / "meta.json"
    meta.write_bytes(b"x" * meta.stat().st_size)  # same-size garbage
    assert incomplete(folder) == "meta.json changed since it was written (its SHA-256)"


def test_a_folder_whose_files_run_code_must_be_this_users_alone(tmp_path, monkeypatch):
    import os
    import stat

    import pipeline.study
    from pipeline.study import private_folder

    made = tmp_path / "cache" / "numba"
    private_folder(made)  # made, readable by its owner only
    assert stat.S_IMODE(made.stat().st_mode) == 0o700
    shared = tmp_path / "shared"
    shared.mkdir()
    os.chmod(shared, 0o777)
    with pytest.raises(MachineError) as err:
        private_folder(shared)
    assert (
        str(err.value) == f"folder {shared} is writable by others (mode drwxrwxrwx): its files would run as "
        f"this user's code; chmod go-w {shared}"
    )
    os.chmod(shared, 0o755)
    private_folder(shared)  # readable by others is fine: nothing there can be changed by them
    # group-writable: refused where the group has others in it, not where it is the user's private group
    os.chmod(shared, 0o775)
    monkeypatch.setattr(pipeline.study, "_own_group", lambda gid: False)
    with pytest.raises(MachineError, match="is writable by others"):
        private_folder(shared)
    monkeypatch.setattr(pipeline.study, "_own_group", lambda gid: True)
    private_folder(shared)
    # every folder it makes is private, whatever the umask
    old = os.umask(0o002)
    try:
        private_folder(tmp_path / "a" / "b" / "c")
    finally:
        os.umask(old)
    for folder in ("a", "a/b", "a/b/c"):
        assert stat.S_IMODE((tmp_path / folder).stat().st_mode) == 0o700, folder


def test_a_sweep_refuses_a_numba_cache_others_can_write(tmp_path, monkeypatch):
    import os

    cache = tmp_path / "numba"
    cache.mkdir()
    os.chmod(cache, 0o757)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(cache))
    with pytest.raises(MachineError, match=f"folder {cache} is writable by others"):
        sweep.run_many([SPEC], tmp_path / "out", workers=1, log="none", quiet=True, warm=False)
