"""Many runs: the configuration schema, run folders, sweeps and their aggregated tables."""


class MachineError(RuntimeError):
    """Work stopped by a fault of the machine (a full disk, no memory, a file that cannot be read or
    written), not of the robot: nothing of the run it stopped is kept, and the work resumes from its
    complete runs once the fault is gone."""


def private_folder(path) -> None:
    """Make the folder ``path`` (each folder made, mode 0700) or check the one there: owned by this user and
    writable by no one else (a group-writable folder passes where the group is the user's own private
    group, as under Debian's umask 002).  For the folders whose files run code when they are loaded
    (numba's compiled kernels, which numba reads with pickle; submitit's job pickles) or sign what does
    (the warm starts' key): anyone who can write there could run code as this user.  A ``MachineError`` of
    one line naming the folder and the fix where the check fails."""
    import os
    import stat
    from pathlib import Path

    path = Path(path).absolute()
    missing = []
    for folder in (path, *path.parents):
        if folder.exists():
            break
        missing.append(folder)
    try:
        for folder in reversed(missing):
            folder.mkdir(exist_ok=True)
            os.chmod(folder, 0o700)
        info = path.stat()
    except OSError as err:
        raise MachineError(f"folder {path} cannot be made: {err.strerror}") from None
    if info.st_uid != os.getuid():
        raise MachineError(
            f"folder {path} belongs to user id {info.st_uid}, not this user ({os.getuid()}): its files would run "
            "as this user's code; remove it (it is a cache) or use a clone of your own"
        )
    if info.st_mode & stat.S_IWOTH or (info.st_mode & stat.S_IWGRP and not _own_group(info.st_gid)):
        raise MachineError(
            f"folder {path} is writable by others (mode {stat.filemode(info.st_mode)}): its files would run as "
            f"this user's code; chmod go-w {path}"
        )


def _own_group(gid: int) -> bool:
    """Whether ``gid`` is this user's private group: named as the user, with no other members."""
    import grp
    import os
    import pwd

    try:
        group, user = grp.getgrgid(gid), pwd.getpwuid(os.getuid())
    except KeyError:
        return False
    return group.gr_name == user.pw_name and set(group.gr_mem) <= {user.pw_name}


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
