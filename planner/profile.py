"""Machine profile: what the target V-bed can do (read from TOML, defaults for an SWG091N2).

Every layer that needs a machine limit takes a ``MachineProfile``: the scheduler (needle count,
racking, stacked loops, carriers), the ``.dat`` codec (bed width, stitch and speed ranges), the
simulator (it enforces the same limits) and the station (which profile a job uses).

TOML layout (all keys optional; unknown keys are an error, so a typo is not silently ignored)::

    model = "SWG091N2"
    gauge = 15            # needles per inch
    needles = 540         # needles per bed (36 in at 15 gauge), numbered 1..needles
    rack_limit = 4        # |racking| in needle pitches
    max_stacked = 2       # loops one needle may hold
    carriers = ["1", "2", "3", "4", "5", "6", "7", "8", "9", "10"]
    stitch_number = 5     # default x-stitch-number for knitting
    stitch_range = [1, 120]
    speed_number = 0
    speed_range = [0, 15]
    sliders = true
    hook_side = "right"   # where the yarn inserting hook holds a new yarn's end
    hook_reach = 5        # needles beyond the first stitch the hook itself occupies
    max_float = 20        # longest float, in needle slots between a yarn's consecutive loops

Yarn-hook and carrier defaults (a profile without these keys gets them): an SWG brings every
carrier in from its ``hook_side`` (``"right"``): the hook holds the yarn end just beyond the
yarn's first stitch, so the first pass after ``inhook`` runs away from the hook (leftward), no
stitch is made on the hook's side of that first stitch until ``releasehook``, and no needle
within ``hook_reach`` (5) needles beyond the first stitch is used at all while the hook is there.
``max_float`` (20 slots) is the longest float a yarn may make between consecutive loops
(a slot is a front needle's index, or a back needle's index plus the racking); the scheduler
cuts and re-inserts (or routes) the yarn rather than float farther.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

from planner.errors import ProfileError
from planner.tomlio import read_toml

SWG_CARRIERS = tuple(str(c) for c in range(1, 11))
HOOK_SIDES = ("right", "left")


@dataclass(frozen=True)
class MachineProfile:
    model: str = "SWG091N2"
    gauge: int = 15
    needles: int = 540
    rack_limit: int = 4
    max_stacked: int = 2
    carriers: tuple[str, ...] = field(default=SWG_CARRIERS)
    stitch_number: int = 5
    stitch_range: tuple[int, int] = (1, 120)
    speed_number: int = 0
    speed_range: tuple[int, int] = (0, 15)
    sliders: bool = True
    hook_side: str = "right"
    hook_reach: int = 5
    max_float: int = 20

    def __post_init__(self) -> None:
        def bad(key: str, message: str) -> ProfileError:
            return ProfileError(f"machine profile: {key} {message}")

        if not (1 <= self.needles <= 2000):
            raise bad("needles", f"= {self.needles} is out of range 1..2000")
        if not (0 <= self.rack_limit <= 8):
            raise bad("rack_limit", f"= {self.rack_limit} is out of range 0..8 (SWG converter "
                      "limit is 8)")
        if not (1 <= self.max_stacked <= 4):
            raise bad("max_stacked", f"= {self.max_stacked} is out of range 1..4")
        if self.hook_side not in HOOK_SIDES:
            raise bad("hook_side", f"= {self.hook_side!r}; choose {' or '.join(HOOK_SIDES)}")
        if not (0 <= self.hook_reach <= 50):
            raise bad("hook_reach", f"= {self.hook_reach} is out of range 0..50 needles")
        if not (1 <= self.max_float <= 2000):
            raise bad("max_float", f"= {self.max_float} is out of range 1..2000 needles")
        if not self.carriers or len(set(self.carriers)) != len(self.carriers):
            raise bad("carriers", "must be a non-empty list of distinct names")
        for key in ("stitch_range", "speed_range"):
            lo, hi = getattr(self, key)
            if lo > hi:
                raise bad(key, f"= [{lo}, {hi}] is empty")
        if not (self.stitch_range[0] <= self.stitch_number <= self.stitch_range[1]):
            raise bad("stitch_number", f"= {self.stitch_number} is outside stitch_range "
                      f"{list(self.stitch_range)}")
        if not (self.speed_range[0] <= self.speed_number <= self.speed_range[1]):
            raise bad("speed_number", f"= {self.speed_number} is outside speed_range "
                      f"{list(self.speed_range)}")

    @property
    def hook_sign(self) -> int:
        """+1 when the hook works from the right (first pass leftward), -1 from the left."""
        return 1 if self.hook_side == "right" else -1

    def to_dict(self) -> dict:
        d = asdict(self)
        d["carriers"] = list(self.carriers)
        d["stitch_range"] = list(self.stitch_range)
        d["speed_range"] = list(self.speed_range)
        return d


def profile_from_dict(data: dict, source: str = "machine profile") -> MachineProfile:
    """Build a profile from parsed TOML; names the unknown key or the wrong type."""
    known = {f.name: f for f in fields(MachineProfile)}
    kwargs = {}
    for key, value in data.items():
        if key not in known:
            raise ProfileError(f"{source}: unknown key {key!r} (known: {', '.join(known)})")
        default = getattr(MachineProfile(), key)
        if isinstance(default, tuple):
            if not isinstance(value, list):
                raise ProfileError(f"{source}: {key} must be a list, got {value!r}")
            value = tuple(str(v) for v in value) if key == "carriers" else tuple(value)
            if key != "carriers" and (len(value) != 2 or
                                      not all(isinstance(v, int) for v in value)):
                raise ProfileError(f"{source}: {key} must be two integers [low, high]")
        elif isinstance(default, bool):
            if not isinstance(value, bool):
                raise ProfileError(f"{source}: {key} must be true or false, got {value!r}")
        elif isinstance(default, int):
            if not isinstance(value, int) or isinstance(value, bool):
                raise ProfileError(f"{source}: {key} must be an integer, got {value!r}")
        elif not isinstance(value, str):
            raise ProfileError(f"{source}: {key} must be a string, got {value!r}")
        kwargs[key] = value
    try:
        return MachineProfile(**kwargs)
    except ProfileError as exc:
        reason = str(exc).removeprefix("machine profile: ")
        raise ProfileError(f"{source}: {reason}") from None


def load_profile(path: str | Path | None) -> MachineProfile:
    """Read a profile TOML file; ``None`` gives the default SWG091N2 profile."""
    if path is None:
        return MachineProfile()
    return profile_from_dict(read_toml(path, ProfileError, "machine profile"),
                             source=str(Path(path)))
