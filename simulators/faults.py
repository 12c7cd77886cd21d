"""Fault injection for the simulated machine: what to break, read from flags or a TOML file.

Byte counts are bytes the device has *received* on the link since it started (all connections
together), so ``--stall-at 100000`` means "after the host has sent 100 kB". Rates are per byte
and apply to both directions of each connection (``drivers.link.transport.FaultyTransport``).

TOML layout (every key optional; unknown keys are an error)::

    corrupt = 0.01            # probability a byte is changed
    drop = 0.0                # probability a byte is lost
    disconnect_every = 1500000  # bytes per connection before the device cuts it
    disconnects = 3           # at most this many planned cuts (default: no limit)
    stall_at = 200000         # the device stops answering once, for stall_seconds
    stall_seconds = 1.0
    reboot_at = 3000000       # the device power-cycles once (job lost, acked bytes kept)
    yarn_break_at = 12        # the yarn breaks when the machine reaches this course
    jam_at = 20               # the carriage jams (needs an operator CLEAR)
    drop_stitch_at = 30       # a loop falls off a needle (the fabric shows the ladder)
    door_open_at = 40         # a safety door opens
    yarn_out = "3:25"         # carrier 3's cone is empty after 25 m (simulators.shop_faults)
    bad_frames_every = 50000  # after every 50 kB received: a REJECT shorter than 5 bytes and a
                              # truncated STATUS_REPORT (a host must count and resync, go on)
    seed = 0                  # makes corruption and drops reproducible
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

from planner.errors import InputError
from planner.tomlio import read_toml
from simulators.shop_faults import ShopFaults, parse_yarn_out


class FaultConfigError(InputError):
    """A fault flag or fault file entry is out of range or unknown."""


@dataclass(frozen=True)
class FaultPlan:
    corrupt: float = 0.0
    drop: float = 0.0
    disconnect_every: int | None = None
    disconnects: int | None = None
    stall_at: int | None = None
    stall_seconds: float = 1.0
    reboot_at: int | None = None
    yarn_break_at: int | None = None
    jam_at: int | None = None
    drop_stitch_at: int | None = None
    door_open_at: int | None = None
    yarn_out: str | None = None  # "CARRIER:METRES"
    bad_frames_every: int | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        for key in ("corrupt", "drop"):
            rate = getattr(self, key)
            if not 0.0 <= rate < 1.0:
                raise FaultConfigError(f"fault {key} = {rate} must be a rate in [0, 1)")
        for key in ("disconnect_every", "disconnects", "stall_at", "reboot_at",
                    "yarn_break_at", "jam_at", "drop_stitch_at", "door_open_at",
                    "bad_frames_every"):
            value = getattr(self, key)
            if value is not None and value < (1 if key != "stall_at" else 0):
                raise FaultConfigError(f"fault {key} = {value} must be a positive count")
        if self.yarn_out is not None:
            try:
                parse_yarn_out(self.yarn_out)
            except ValueError as exc:
                raise FaultConfigError(f"fault {exc}") from None
        # "not >= 0" also refuses nan, which compares false with everything and would stall
        # the device for an undefined time; inf would stall it forever
        if not 0 <= self.stall_seconds < float("inf"):
            raise FaultConfigError(f"fault stall_seconds = {self.stall_seconds} must be a "
                                   "finite number of seconds >= 0")

    def shop_faults(self) -> ShopFaults:
        """The course faults for the machine (``simulators.shop_faults``)."""
        carrier, metres = parse_yarn_out(self.yarn_out) if self.yarn_out else (None, None)
        return ShopFaults(yarn_break_at=self.yarn_break_at, jam_at=self.jam_at,
                          drop_stitch_at=self.drop_stitch_at, door_open_at=self.door_open_at,
                          yarn_out_carrier=carrier, yarn_out_metres=metres)

    @property
    def link_faults(self) -> bool:
        return bool(self.corrupt or self.drop or self.disconnect_every)


_KEYS = {f.name: f for f in fields(FaultPlan)}


def faults_from_dict(data: dict, source: str = "faults") -> FaultPlan:
    kwargs = {}
    for key, value in data.items():
        name = key.replace("-", "_")
        if name not in _KEYS:
            raise FaultConfigError(f"{source}: unknown fault {key!r} (known: "
                                   f"{', '.join(_KEYS)})")
        want_float = name in ("corrupt", "drop", "stall_seconds")
        if name == "yarn_out":
            if not isinstance(value, str):
                raise FaultConfigError(f"{source}: yarn_out must be \"CARRIER:METRES\", got "
                                       f"{value!r}")
            kwargs[name] = value
            continue
        ok = isinstance(value, (int, float)) if want_float else isinstance(value, int)
        if not ok or isinstance(value, bool):
            kind = "a number" if want_float else "an integer"
            raise FaultConfigError(f"{source}: {key} must be {kind}, got {value!r}")
        kwargs[name] = float(value) if want_float else value
    try:
        return FaultPlan(**kwargs)
    except FaultConfigError as exc:
        raise FaultConfigError(f"{source}: {exc}") from None


def load_faults(path: str | Path) -> FaultPlan:
    return faults_from_dict(read_toml(path, FaultConfigError, "fault file"),
                            source=str(Path(path)))


def with_overrides(plan: FaultPlan, **overrides: object) -> FaultPlan:
    """``plan`` with every override that is not ``None`` applied (flags beat the file)."""
    given = {k: v for k, v in overrides.items() if v is not None}
    return faults_from_dict({**{f: getattr(plan, f) for f in _KEYS
                                if getattr(plan, f) is not None}, **given}) if given else plan

