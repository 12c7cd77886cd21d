"""A bundled garment as a job's input: its mesh written under the data root (named by its
measurements, so a job's history says where it came from) and the plan parameters that knit
it. Shared by ``queue add --garment`` and the UI's add-job dialog."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from planner.params import DEFAULT_TIME, PlanParams


def write_job_garment(name: str, settings: dict[str, float], data_root: Path) -> dict:
    """Write garment ``name`` with ``settings`` to ``data_root/garments/NAME-TAG.obj``; returns
    its plan arguments (``station.commands.garment.write_garment``)."""
    from station.commands.garment import write_garment

    tag = hashlib.sha256(json.dumps(sorted(settings.items())).encode()).hexdigest()[:10]
    return write_garment(name, settings, data_root / "garments" / f"{name}-{tag}.obj")


def garment_plan_params(plan: dict, **given) -> PlanParams:
    """The garment's own start, ends and periods, S2 by default; ``given`` (periods, strategy
    and the rest, None where not given) overrides what it names."""
    ends = ({"end": tuple(plan["end"])} if plan["end"]
            else {"end_vertices": tuple(plan["end_vertices"])})
    chosen = {k: v for k, v in given.items() if v is not None}
    return PlanParams(start=tuple(plan["start"]), **ends,
                      course_height=chosen.pop("course_height", plan["course_height"]),
                      wale_width=chosen.pop("wale_width", plan["wale_width"]),
                      strategy=chosen.pop("strategy", plan.get("strategy", "s2")),
                      time=chosen.pop("time", plan.get("time", DEFAULT_TIME)), **chosen)
