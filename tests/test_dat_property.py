"""Property tests over random valid programs: the round trip keeps every needle's and carrier's
operations (with racking, stitch and speed), and re-encoding the decoded file is byte-identical.
"""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drivers.shima import decode_dat, encode_dat
from drivers.shima.codes import CARRIER_NAMES, STITCH_TABLE
from drivers.shima.compare import carrier_sequences, needle_sequences
from planner.knitout import parse_knitout

HEAD = ";!knitout-2\n;;Carriers: 1 2 3 4 5 6 7 8 9 10\n;;Position: Keep\n"
RACKINGS = [-2, -1, 0, 1, 2, 0.25, -0.75, 1.25]
STEPS = ["yarn", "yarn", "yarn", "rack", "xfer", "split", "drop", "amiss", "stitch", "speed",
         "xfer-stitch", "presser", "pause", "release", "out", "in"]


@st.composite
def programs(draw) -> str:
    lo = 5
    hi = lo + draw(st.integers(2, 10))
    lines: list[str] = []
    free = list(CARRIER_NAMES)
    pending: list[tuple[str, ...]] = []  # brought in, not used yet
    active: list[tuple[str, ...]] = []
    hooked: tuple[str, ...] | None = None
    hook_used = False
    racking: float = 0

    def bring_in() -> None:
        nonlocal hooked
        if not free:
            return
        size = draw(st.sampled_from([1, 1, 2])) if len(free) > 1 else 1
        cs = tuple(draw(st.permutations(free))[:size])
        for c in cs:
            free.remove(c)
        op = "inhook" if hooked is None and draw(st.booleans()) else "in"
        if op == "inhook":
            hooked = cs
        lines.append(f"{op} {' '.join(cs)}")
        pending.append(cs)

    def needle(slot: int, back: bool, shift: float) -> str:
        return f"b{slot - int(shift // 1)}" if back else f"f{slot}"

    def yarn(cs: tuple[str, ...]) -> None:
        nonlocal hook_used
        d = draw(st.sampled_from("+-"))
        slots = sorted(draw(st.sets(st.integers(lo, hi), min_size=1, max_size=hi - lo + 1)))
        if d == "-":
            slots.reverse()
        for s in slots:
            beds = draw(st.sampled_from(["f", "b", "fb"]))
            if d == "-":
                beds = beds[::-1]
            for bed in beds:
                op = draw(st.sampled_from(["knit", "knit", "tuck", "miss"]))
                lines.append(f"{op} {d} {needle(s, bed == 'b', racking)} {' '.join(cs)}")
        if cs in pending:
            pending.remove(cs)
            active.append(cs)
        if cs == hooked:
            hook_used = True

    bring_in()
    for _ in range(draw(st.integers(1, 14))):
        step = draw(st.sampled_from(STEPS))
        integer = racking == int(racking)
        if step == "yarn" and (pending or active):
            yarn(draw(st.sampled_from(pending + active)))
        elif step == "rack":
            racking = draw(st.sampled_from(RACKINGS))
            lines.append(f"rack {racking}")
        elif step == "xfer" and integer:
            for s in draw(st.sets(st.integers(lo, hi), min_size=1, max_size=4)):
                f, b = f"f{s}", f"b{s - int(racking)}"
                kind = draw(st.sampled_from(["fb", "bf", "f>bs", "b>fs", "fs>b", "bs>f"]))
                pair = {"fb": (f, b), "bf": (b, f), "f>bs": (f, "bs" + b[1:]),
                        "b>fs": (b, "fs" + f[1:]), "fs>b": ("fs" + f[1:], b),
                        "bs>f": ("bs" + b[1:], f)}[kind]
                lines.append(f"xfer {pair[0]} {pair[1]}")
        elif step == "split" and integer and active:
            cs = draw(st.sampled_from(active))
            s = draw(st.integers(lo, hi))
            f, b = f"f{s}", f"b{s - int(racking)}"
            src, dst = (f, b) if draw(st.booleans()) else (b, f)
            lines.append(f"split {draw(st.sampled_from('+-'))} {src} {dst} {' '.join(cs)}")
        elif step in ("drop", "amiss"):
            for _ in range(draw(st.integers(1, 3))):
                s = draw(st.integers(lo, hi))
                lines.append(f"{step} {needle(s, draw(st.booleans()), racking)}")
        elif step == "stitch":
            if draw(st.booleans()):
                lines.append(f"x-stitch-number {draw(st.integers(1, 120))}")
            else:
                lt = draw(st.sampled_from(sorted(STITCH_TABLE)))
                lines.append(f"stitch {lt[0]} {lt[1]}")
        elif step == "speed":
            lines.append(f"x-speed-number {draw(st.integers(0, 15))}")
        elif step == "xfer-stitch":
            lines.append(f"x-xfer-stitch-number {draw(st.integers(0, 120))}")
        elif step == "presser":
            lines.append(f"x-presser-mode {draw(st.sampled_from(['on', 'off', 'auto']))}")
        elif step == "pause":
            lines.append("pause")
        elif step == "release" and hooked is not None and hook_used:
            lines.append(f"releasehook {' '.join(hooked)}")
            hooked, hook_used = None, False
        elif step == "out" and active:
            cs = draw(st.sampled_from(active))
            if cs != hooked:
                lines.append(f"{'outhook' if hooked is None and draw(st.booleans()) else 'out'} "
                             f"{' '.join(cs)}")
                active.remove(cs)
                free.extend(cs)
        elif step == "in":
            bring_in()
    for cs in list(pending):  # every carrier brought in knits at least once
        yarn(cs)
    if hooked is not None:
        lines.append(f"releasehook {' '.join(hooked)}")
    for cs in active:
        lines.append(f"out {' '.join(cs)}")
    lines.append(f"drop f{lo}")  # at least one needle operation
    return HEAD + "\n".join(lines) + "\n"


SETTINGS = settings(max_examples=120, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@SETTINGS
@given(programs())
def test_round_trip_keeps_sequences_and_bytes(text):
    program = parse_knitout(text)
    data = encode_dat(program)
    decoded = decode_dat(data)
    assert needle_sequences(decoded) == needle_sequences(program)
    assert carrier_sequences(decoded) == carrier_sequences(program)
    assert encode_dat(decoded) == data
