"""Station configuration: one TOML file, every key optional, unknown keys refused.

Where it is read from: ``--config FILE``, else ``$KNIT_STATION_CONFIG``, else
``$XDG_CONFIG_HOME/knit-station/config.toml`` (``~/.config/...``) if that exists; otherwise the
defaults below. ``$KNIT_STATION_HOME`` overrides the default data root.

::

    data_root = "~/.local/share/knit-station"   # queue database and job folders
    queue = ""              # "" = sqlite:///<data_root>/queue.sqlite3; a shop shares one
                            # postgresql://USER@HOST:PORT/DB (data_root: a folder all reach)
    [machine]
    port = "sim"            # "sim" = start the bundled simulator; or socket://host:port, a
                            # serial device (/dev/ttyUSB0), or any URL drivers.session accepts
    profile = ""            # machine profile TOML ("" = the default SWG091N2)
    sim_speed = 100         # bundled simulator: carriage passes per second (0 = unthrottled)
    [worker]
    transfer_retries = 3    # attempts per transfer before the job fails
    poll_seconds = 0.5      # how often an idle worker looks at the queue
    idle_timeout = 600      # seconds to wait for the machine to become idle before pausing
    station = ""            # this worker's station name ("" = the host name)
    lease = 30              # seconds of silence after which a station's jobs are interrupted
    [ui]
    notify_command = ""     # run when a job is done or fails (event in KNIT_STATION_EVENT,
                            # _JOB_ID, _JOB_NAME, _MESSAGE; see station/tui/notify.py)
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from pathlib import Path

from planner.errors import InputError
from planner.tomlio import read_toml
from simulators.speed import DEFAULT_SPEED


class ConfigError(InputError):
    """A configuration file or value that cannot be used (names the file and the key)."""


SIM_PORT = "sim"


def expand_path(text: str | Path, what: str) -> Path:
    """``text`` with a leading ``~`` / ``~user`` expanded; a home that cannot be found (an
    unknown user, no $HOME) is a ``ConfigError`` naming ``what`` (pathlib raises
    RuntimeError)."""
    try:
        return Path(text).expanduser()
    except RuntimeError:
        head = str(text).split("/", 1)[0]
        raise ConfigError(f"{what} {str(text)!r}: cannot find the home folder of {head!r} (no "
                          "such user, or $HOME unset); give the folder in full") from None


def default_data_root() -> Path:
    env = os.environ.get("KNIT_STATION_HOME")
    if env:
        return expand_path(env, "$KNIT_STATION_HOME")
    base = os.environ.get("XDG_DATA_HOME") or "~/.local/share"
    return expand_path(base, "$XDG_DATA_HOME") / "knit-station"


def default_config_path() -> Path:
    base = os.environ.get("XDG_CONFIG_HOME") or "~/.config"
    return expand_path(base, "$XDG_CONFIG_HOME") / "knit-station" / "config.toml"


@dataclass(frozen=True)
class StationConfig:
    data_root: Path
    machine_port: str = SIM_PORT
    profile_path: Path | None = None
    transfer_retries: int = 3
    poll_seconds: float = 0.5
    idle_timeout: float = 600.0
    sim_speed: float = DEFAULT_SPEED
    queue: str = ""  # the queue URL ("" = SQLite under data_root)
    station: str = ""  # "" = the host name
    lease: float = 30.0
    notify_command: str = ""
    source: str = "defaults"

    @property
    def station_name(self) -> str:
        import socket

        from station.queue.claim import check_station_name

        return check_station_name(self.station or socket.gethostname().split(".")[0])

    @property
    def is_simulated(self) -> bool:
        return self.machine_port == SIM_PORT

    def with_overrides(self, **kw) -> StationConfig:
        """A copy with the non-None values of ``kw`` replaced (for CLI flags)."""
        return replace(self, **{k: v for k, v in kw.items() if v is not None})


# key path -> (field, type, check, what the check demands)
_KEYS = {
    ("data_root",): ("data_root", str, lambda v: bool(v), "a non-empty path"),
    ("queue",): ("queue", str, lambda v: True,
                 "a queue URL: sqlite:///PATH or postgresql://USER@HOST:PORT/DB"),
    ("worker", "station"): ("station", str, lambda v: True, "a station name"),
    ("worker", "lease"): ("lease", float, lambda v: 3 <= v <= 3600,
                          "a number of seconds 3..3600"),
    ("machine", "port"): ("machine_port", str, lambda v: bool(v), "a non-empty port or URL"),
    ("machine", "profile"): ("profile_path", str, lambda v: True, "a path"),
    ("worker", "transfer_retries"): ("transfer_retries", int, lambda v: 1 <= v <= 100,
                                     "an integer 1..100"),
    ("worker", "poll_seconds"): ("poll_seconds", float, lambda v: 0.01 <= v <= 60,
                                 "a number of seconds 0.01..60"),
    ("worker", "idle_timeout"): ("idle_timeout", float, lambda v: 1 <= v <= 86400,
                                 "a number of seconds 1..86400"),
    ("machine", "sim_speed"): ("sim_speed", float, lambda v: 0 <= v <= 1e6,
                               "passes per second, 0..1e6 (0 = unthrottled)"),
    ("ui", "notify_command"): ("notify_command", str, lambda v: True, "a command line"),
}
_SECTIONS = {"machine", "worker", "ui"}


def config_from_dict(data: dict, source: str) -> StationConfig:
    values: dict = {}
    for key, value in data.items():
        if key in _SECTIONS:
            if not isinstance(value, dict):
                raise ConfigError(f"{source}: [{key}] must be a table")
            items = [((key, sub), v) for sub, v in value.items()]
        else:
            items = [((key,), value)]
        for path, v in items:
            dotted = ".".join(path)
            if path not in _KEYS:
                known = ", ".join(".".join(k) for k in _KEYS)
                raise ConfigError(f"{source}: unknown key {dotted!r} (known: {known})")
            name, typ, check, demand = _KEYS[path]
            ok_type = isinstance(v, typ) and not isinstance(v, bool) or (
                typ is float and isinstance(v, int) and not isinstance(v, bool))
            if not ok_type or not check(v):
                raise ConfigError(f"{source}: {dotted} = {v!r} must be {demand}")
            if isinstance(v, str) and "\0" in v:  # no path or URL can hold one (a traceback
                # in the first os call that saw it)
                raise ConfigError(f"{source}: {dotted} = {v!r} holds a NUL character (\\u0000); "
                                  "remove it")
            values[name] = float(v) if typ is float else v
    if "data_root" in values:
        root = expand_path(values.pop("data_root"), f"{source}: data_root")
    else:
        root = default_data_root()
    if not root.is_absolute() and source not in ("defaults",) and Path(source).is_file():
        root = Path(source).parent / root  # relative to the config file, not the cwd
    if values.get("queue"):
        from station.queue.url import parse_queue_url

        try:
            parse_queue_url(values["queue"], root)
        except InputError as exc:
            raise ConfigError(f"{source}: {exc}") from None
    profile = values.pop("profile_path", None)
    profile_path = expand_path(profile, f"{source}: machine.profile") if profile else None
    return StationConfig(data_root=root, profile_path=profile_path, source=source, **values)


def load_config(path: str | Path | None = None) -> StationConfig:
    """Read the configuration (see the module docstring for where from)."""
    explicit = path is not None or bool(os.environ.get("KNIT_STATION_CONFIG"))
    p = Path(path if path is not None else os.environ.get("KNIT_STATION_CONFIG") or
             default_config_path())
    p = expand_path(p, "config file")
    if not p.is_file():
        if explicit:
            raise ConfigError(f"{p}: no such config file")
        return config_from_dict({}, "defaults")
    return config_from_dict(read_toml(p, ConfigError, "config"), str(p))


def add_config_arguments(parser) -> None:
    """``--config`` and ``--data-root`` for every station command."""
    parser.add_argument("--config", metavar="FILE",
                        help="station config TOML (default: $KNIT_STATION_CONFIG or "
                             "~/.config/knit-station/config.toml)")
    parser.add_argument("--data-root", metavar="DIR",
                        help="queue database and job folders (overrides data_root)")


def add_queue_argument(parser) -> None:
    """``--queue URL`` for every command that touches the queue."""
    parser.add_argument("--queue", metavar="URL",
                        help="the job queue: sqlite:///PATH or postgresql://USER@HOST:PORT/DB "
                             "(overrides the config key queue; default: SQLite under data_root)")


def config_from_args(args) -> StationConfig:
    cfg = load_config(getattr(args, "config", None))
    root = getattr(args, "data_root", None)
    port = getattr(args, "port", None)
    return cfg.with_overrides(data_root=expand_path(root, "--data-root") if root else None,
                              machine_port=port, queue=getattr(args, "queue", None),
                              station=getattr(args, "station", None))
