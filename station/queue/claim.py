"""Which station may claim which job: pins to a station name or to a machine profile.

A job pinned to a station (``pins["station"]``) is claimed only by the station of that name.
A job pinned to a profile (``gauge``, ``needles``, ``carriers``, from the profile it was
planned for) is claimed only by a station whose machine has the same gauge and at least that
many needles per bed and yarn carriers. Unpinned jobs go to any station. The test is SQL
(``fits_sql``), so the claim picks the first fitting job in queue order in one statement.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from planner.errors import InputError
from station.jobs.folders import check_job_name

if TYPE_CHECKING:
    from station.queue.stations import StationInfo

PIN_KEYS = ("station", "gauge", "needles", "carriers")
_LIMITS = {"gauge": (1, 100), "needles": (1, 2000), "carriers": (1, 100)}


def check_pins(pins: dict) -> tuple:
    """``pins`` as the four column values (None where not pinned); a bad key or value is an
    ``InputError`` naming it."""
    unknown = set(pins) - set(PIN_KEYS)
    if unknown:
        raise InputError(f"job pins: unknown key(s) {', '.join(sorted(unknown))} (known: "
                         f"{', '.join(PIN_KEYS)})")
    station = pins.get("station")
    if station is not None:
        check_station_name(station)
    values: list = [station]
    for key in PIN_KEYS[1:]:
        v = pins.get(key)
        if v is not None:
            lo, hi = _LIMITS[key]
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                raise InputError(f"job pin {key} = {v!r} must be a whole number {lo}..{hi}")
        values.append(v)
    return tuple(values)


def check_station_name(name: str) -> str:
    """A station name follows the job-name rule (letters, digits, ``-``, ``_``, ``.``)."""
    try:
        return check_job_name(name)
    except InputError as exc:
        raise InputError(str(exc).replace("job name", "station name")) from None


def fits_sql(station: StationInfo | None) -> tuple[str, list]:
    """`` AND …`` conditions (and their arguments) on ``jobs`` rows that ``station`` fits."""
    if station is None:
        return "", []
    return (" AND (pin_station IS NULL OR pin_station = ?) AND (pin_gauge IS NULL OR "
            "pin_gauge = ?) AND (pin_needles IS NULL OR pin_needles <= ?) AND (pin_carriers IS "
            "NULL OR pin_carriers <= ?)",
            [station.name, station.gauge, station.needles, station.carriers])
