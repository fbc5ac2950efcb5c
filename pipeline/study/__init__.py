"""Many runs: the configuration schema, run folders, sweeps and their aggregated tables."""


class MachineError(RuntimeError):
    """Work stopped by a fault of the machine (a full disk, no memory, a file that cannot be read or
    written), not of the robot: nothing of the run it stopped is kept, and the work resumes from its
    complete runs once the fault is gone."""


def read_params_file(path) -> dict:
    """A params file as plain data; a ``robot.schema.ConfigError`` of one line naming the file (and the line)
    where it is missing, unreadable, not YAML, empty or not a mapping."""
    from pathlib import Path

    import yaml

    from robot.schema import ConfigError

    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"params file {path} does not exist (./run params writes params.yaml)") from None
    except OSError as err:
        raise ConfigError(f"params file {path} cannot be read: {err.strerror}") from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        raise ConfigError(f"params file {path}{where}: not valid YAML ({getattr(err, 'problem', err)})") from None
    if data is None:
        raise ConfigError(f"params file {path} is empty (./run params writes params.yaml)")
    if not isinstance(data, dict):
        raise ConfigError(f"params file {path} must be a mapping of configuration sections")
    return data
