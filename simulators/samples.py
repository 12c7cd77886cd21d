"""Small knitout programs the simulator can knit without the planner (self-test and tests).

``tube_program(width, courses)`` is a plain tube in the round on alternate needles: a tuck
cast-on, ``courses`` courses (each a back pass - and a front pass +), carrier out, then every
loop dropped. The yarn comes in from the hook at the right, so the first pass (the back's
cast-on) runs leftward and the hook lets go before the yarn turns. It is valid on the default
SWG profile and on any profile with ≥ 2·width needles.
"""

from __future__ import annotations


def tube_program(width: int = 6, courses: int = 10, carrier: str = "3") -> str:
    if width < 1 or courses < 1:
        raise ValueError("a tube needs width >= 1 and courses >= 1")
    front = [2 * i + 2 for i in range(width)]  # even needles, left to right
    back = [n - 1 for n in reversed(front)]  # odd needles, right to left
    c = carrier
    out = [";!knitout-2", ";;Machine: SWG091N2", ";;Gauge: 15",
           ";;Carriers: 1 2 3 4 5 6 7 8 9 10", f"inhook {c}"]
    out += [f"tuck - b{n} {c}" for n in back]
    out.append(f"releasehook {c}")
    out += [f"tuck + f{n} {c}" for n in front]
    for _ in range(courses):
        out += [f"knit - b{n} {c}" for n in back]
        out += [f"knit + f{n} {c}" for n in front]
    out.append(f"outhook {c}")
    out += [f"drop f{n}" for n in front] + [f"drop b{n}" for n in back]
    return "\n".join(out) + "\n"
