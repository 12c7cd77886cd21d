"""Station configuration: one TOML file, every key optional, unknown keys refused.

Where it is read from: ``--config FILE``, else ``$KNIT_STATION_CONFIG``, else
``$XDG_CONFIG_HOME/knit-station/config.toml`` (``~/.config/...``) if that exists; otherwise the
defaults below. ``$KNIT_STATION_HOME`` overrides the default data root.

::

    data_root = "~/.local/share/knit-station"   # queue database and job folders
    [machine]
    port = "sim"            # "sim" = start the bundled simulator; or socket://host:port, a
                            # serial device (/dev/ttyUSB0), or any URL drivers.session accepts
    profile = ""            # machine profile TOML ("" = the default SWG091N2)
    sim_speed = 100         # bundled simulator: carriage passes per second (0 = unthrottled)
    [worker]
    transfer_retries = 3    # attempts per transfer before the job fails
    poll_seconds = 0.5      # how often an idle worker looks at the queue
    idle_timeout = 600      # seconds to wait for the machine to become idle before pausing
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


class ConfigError(InputError):
    """A configuration file or value that cannot be used (names the file and the key)."""


SIM_PORT = "sim"


def default_data_root() -> Path:
    env = os.environ.get("KNIT_STATION_HOME")
    if env:
        return Path(env).expanduser()
    base = os.environ.get("XDG_DATA_HOME") or "~/.local/share"
    return Path(base).expanduser() / "knit-station"


def default_config_path() -> Path:
    base = os.environ.get("XDG_CONFIG_HOME") or "~/.config"
    return Path(base).expanduser() / "knit-station" / "config.toml"


@dataclass(frozen=True)
class StationConfig:
    data_root: Path
    machine_port: str = SIM_PORT
    profile_path: Path | None = None
    transfer_retries: int = 3
    poll_seconds: float = 0.5
    idle_timeout: float = 600.0
    sim_speed: float = 100.0
    notify_command: str = ""
    source: str = "defaults"

    @property
    def is_simulated(self) -> bool:
        return self.machine_port == SIM_PORT

    def with_overrides(self, **kw) -> StationConfig:
        """A copy with the non-None values of ``kw`` replaced (for CLI flags)."""
        return replace(self, **{k: v for k, v in kw.items() if v is not None})


# key path -> (field, type, check, what the check demands)
_KEYS = {
    ("data_root",): ("data_root", str, lambda v: bool(v), "a non-empty path"),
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
            values[name] = float(v) if typ is float else v
    root = Path(values.pop("data_root")).expanduser() if "data_root" in values else \
        default_data_root()
    if not root.is_absolute() and source not in ("defaults",) and Path(source).is_file():
        root = Path(source).parent / root  # relative to the config file, not the cwd
    profile = values.pop("profile_path", None)
    return StationConfig(data_root=root, profile_path=Path(profile).expanduser() if profile else
                         None, source=source, **values)


def load_config(path: str | Path | None = None) -> StationConfig:
    """Read the configuration (see the module docstring for where from)."""
    explicit = path is not None or bool(os.environ.get("KNIT_STATION_CONFIG"))
    p = Path(path if path is not None else os.environ.get("KNIT_STATION_CONFIG") or
             default_config_path()).expanduser()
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


def config_from_args(args) -> StationConfig:
    cfg = load_config(getattr(args, "config", None))
    root = getattr(args, "data_root", None)
    port = getattr(args, "port", None)
    return cfg.with_overrides(data_root=Path(root).expanduser() if root else None,
                              machine_port=port)
