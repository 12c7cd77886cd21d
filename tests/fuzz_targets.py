"""Every reader of outside input, as a fuzz target: valid seeds, how to damage them, how the
reader is called and which project error it must raise when it refuses.

A reader is *total* when any case either gives a result or raises the target's error class with
a one-line message and the target's exit code (3 for files and flags, 4 for the link and for
the machine's own checks of an upload); anything else (a traceback) is a bug.
``tests/test_fuzz_readers.py`` runs these with hypothesis, and ``python -m benchmarks.fuzz``
counts cases and tracebacks per reader.

Targets call the readers directly (no CLI in between), each the way the product calls it:
files through their path (so the encoding checks are exercised), the knitout and ``.dat`` also
on to the virtual bed and the encoder / listing (what ``dat``, ``send`` and the machine run),
constraints also compiled against their mesh (what ``plan`` does next).
"""

from __future__ import annotations

import atexit
import functools
import logging
import shutil
import tempfile
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from fuzz_mutations import damaged
from hypothesis import strategies as st
from material import MESHES

from planner.errors import InputError, KnitStationError, MachineError


@dataclass(frozen=True)
class Target:
    name: str
    seeds: Callable[[], list]  # valid cases (the reader accepts each); built on first use
    run: Callable[[object], object]  # calls the reader on one case
    error: type[KnitStationError]  # what a refusal must raise
    exit_code: int
    text: bool = True  # damage seeds as text (numbers, words, encodings) or as binary
    strategy: Callable[[], st.SearchStrategy] | None = None  # instead of damaged seeds

    def cases(self) -> st.SearchStrategy:
        if self.strategy is not None:
            return self.strategy()
        return damaged(self.seeds(), text=self.text)


@functools.cache
def workdir() -> Path:
    """One scratch folder per process for the files the cases are written to (removed when
    the process ends)."""
    path = Path(tempfile.mkdtemp(prefix="knit-fuzz-"))
    atexit.register(shutil.rmtree, path, ignore_errors=True)
    return path


def _as_file(name: str, data: bytes) -> Path:
    p = workdir() / name
    p.write_bytes(data)
    return p


# -- meshes --------------------------------------------------------------------------------------

@functools.cache
def _tube_trimesh():
    import trimesh

    from planner.mesh.generate import cylinder

    m = cylinder(rings=4, around=6)
    return trimesh.Trimesh(m.vertices, m.faces, process=False)


def _mesh_seeds(ext: str) -> list[bytes]:
    tm = _tube_trimesh()
    if ext == "obj":
        quads = (b"# a quad strip with normals and texture coordinates\n"
                 b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\n"
                 b"vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
                 b"f 1/1/1 2/2/1 3/3/1 4/4/1\nf 2/1/1 5/2/1 6/3/1 3/4/1\n")
        return [(MESHES / "curved-cylinder-9x6.obj").read_bytes(), quads]
    if ext == "ply":
        return [tm.export(file_type="ply", encoding="binary"),
                tm.export(file_type="ply", encoding="ascii")]
    if ext == "stl":
        return [tm.export(file_type="stl"), tm.export(file_type="stl_ascii").encode()]
    text = tm.export(file_type="off")
    return [text.encode() if isinstance(text, str) else text]


def _mesh_target(ext: str) -> Target:
    from planner.mesh.load import load_mesh
    from planner.mesh.validate import MeshError

    return Target(f"mesh .{ext}", lambda: _mesh_seeds(ext),
                  lambda data: load_mesh(_as_file(f"case.{ext}", data)), MeshError, 3,
                  text=ext in ("obj", "off"))


# -- knit graph, knitout, .dat ------------------------------------------------------------------

def _knitgraph_seeds() -> list[bytes]:
    from planner.knitgraph.textio import format_knitgraph, read_knitgraph

    small = read_knitgraph(Path(MESHES).parent / "knitgraphs" / "sock-cut.txt")
    return [format_knitgraph(small).encode(),
            (Path(MESHES).parent / "knitgraphs" / "sock-cut.txt").read_bytes()]


def _read_knitgraph(data: bytes):
    from planner.knitgraph.textio import read_knitgraph

    return read_knitgraph(_as_file("case.txt", data))


@functools.cache
def _knitout_seed() -> str:
    from simulators.samples import tube_program

    extra = ("rack 1\nxfer f2 b1\nrack 0.25\nrack 0\nx-stitch-number 7\nstitch 10 15\n"
             "x-speed-number 3\nx-presser-mode on\nsplit + f4 b4 3\nmiss - f6 3\namiss f8\n"
             "pause\n;a comment\n")
    lines = tube_program(width=4, courses=3).splitlines(keepends=True)
    # before outhook and the drops; the split left a loop on b4
    return "".join(lines[:-9]) + extra + "".join(lines[-9:]) + "drop b4\n"


def _knitout_seeds() -> list[bytes]:
    from simulators.samples import tube_program

    return [tube_program(width=4, courses=3).encode(), _knitout_seed().encode(),
            tube_program(width=4, courses=3).replace("\n", "\r\n").encode()]


def _read_knitout(data: bytes):
    """Read, then what ``dat`` and the machine do with it: encode it and run the bed."""
    from drivers.shima import encode_dat
    from planner.knitout.bed import VirtualBed
    from planner.knitout.reader import read_knitout
    from planner.profile import MachineProfile

    program = read_knitout(_as_file("case.k", data))
    VirtualBed(MachineProfile(), source="case.k").run(program)
    return encode_dat(program, source="case.k")


def _dat_seeds() -> list[bytes]:
    from drivers.shima import encode_dat
    from planner.knitout.reader import parse_knitout
    from simulators.samples import tube_program

    return [encode_dat(parse_knitout(tube_program(width=4, courses=3))),
            encode_dat(parse_knitout(tube_program(width=2, courses=1, carrier="5")))]


def _read_dat(data: bytes):
    """Decode, list, and run the decoded program on the bed (what ``send`` checks)."""
    from drivers.shima import decode_dat, dump_dat
    from planner.knitout.bed import VirtualBed
    from planner.knitout.writer import knitout_text
    from planner.profile import MachineProfile

    dump_dat(data)
    program = decode_dat(data)
    knitout_text(program)
    return VirtualBed(MachineProfile(), source="case.dat").run(program)


def _machine_program(data: bytes):
    """What the machine (the simulator) does with an uploaded file: check the container at
    commit, then decode and check it at start."""
    from planner.profile import MachineProfile
    from simulators.validate import load_program

    return load_program("upload.dat", data, MachineProfile())


# -- TOML files ----------------------------------------------------------------------------------

CONSTRAINTS_SEED = b"""[options]
root_loop = 0
boundary_alignment = true
boundary_tight = true
wale_closure = true

[[face_index]]
form = "course"
face = 12
index = 0

[[level_set]]
name = "seam"
vertices = [0, 6, 12]
value = 0.0

[[level_set]]
from = {face = 7, bary = [0.2, 0.3, 0.5]}
to = {vertex = 20}

[[helix_elimination]]
form = "wale"
cycle = [10, 11, 12, 13, 14, 15, 16, 17, 18, 19]

[[placement]]
point = {face = 30, bary = [0.3, 0.3, 0.4]}

[[alignment]]
points = [{edge = [6, 7], t = 0.5}, {edge = [7, 17], t = 0.25}]
"""


@functools.cache
def _constraints_mesh():
    from planner.mesh.load import load_mesh

    return load_mesh(MESHES / "cylinder-27x10.obj")


def _read_constraints(data: bytes):
    """Read, then compile both forms against the mesh (what ``plan`` does next)."""
    from planner.constraints.system import compile_system
    from planner.constraints.tomlfile import load_constraints

    mesh = _constraints_mesh()
    cset = load_constraints(_as_file("constraints.toml", data), mesh)
    return [compile_system(mesh, cset, form, 4.0) for form in ("course", "wale")]


PROFILE_SEED = b"""model = "SWG091N2"
gauge = 15
needles = 540
rack_limit = 4
max_stacked = 2
carriers = ["1", "2", "3", "4", "5", "6", "7", "8", "9", "10"]
stitch_number = 5
stitch_range = [1, 120]
speed_number = 0
speed_range = [0, 15]
sliders = true
"""

CONFIG_SEED = b"""data_root = "data"
[machine]
port = "sim"
profile = ""
sim_speed = 100
[worker]
transfer_retries = 3
poll_seconds = 0.5
idle_timeout = 600
"""


def _read_profile(data: bytes):
    from planner.profile import load_profile

    return load_profile(_as_file("profile.toml", data))


def _read_config(data: bytes):
    """Read, then resolve the paths it names as the queue does (without creating anything)."""
    from station.config import load_config

    cfg = load_config(_as_file("config.toml", data))
    for path in (cfg.data_root, cfg.profile_path):
        if path is not None:
            Path(path).expanduser().resolve()
    return cfg


# -- queue integers ------------------------------------------------------------------------------

#: Integers an operator can type: ordinary, negative, and past every machine integer width.
QUEUE_INTEGERS = st.one_of(
    st.integers(-5, 5),
    st.sampled_from([2**31 - 1, 2**31, 2**63 - 1, 2**63, -2**63, -2**63 - 1, 2**64, 10**30,
                     -10**30]),
    st.integers(-2**70, 2**70),
)
QUEUE_ACTIONS = ("add --priority", "add --copies", "priority", "copies", "show", "cancel",
                 "move JOB", "move --by", "retry", "retry --from-course")


@functools.cache
def _queue():
    from station.queue import JobQueue

    q = JobQueue(workdir() / "queue")
    mesh = _as_file("queue-mesh.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    return q, mesh, q.add(mesh, name="fuzz").id


def _queue_action(case: tuple[str, int]):
    """One ``knit-station queue`` action with an operator-typed integer, as the CLI calls it."""
    action, n = case
    q, mesh, job = _queue()
    if action == "add --priority":
        return q.add(mesh, name="fuzz", priority=n)
    if action == "add --copies":
        return q.add(mesh, name="fuzz", copies=n)
    if action == "priority":
        return q.set_priority(job, n)
    if action == "copies":
        return q.set_copies(job, n)
    if action == "show":
        return q.get(n), q.history(n)
    if action == "cancel":
        return q.cancel(n)
    if action == "move JOB":
        return q.move(n, 1)
    if action == "move --by":
        return q.move(job, n)
    if action == "retry":
        return q.retry(n)
    return q.retry(job, from_course=n)


# -- link frames ---------------------------------------------------------------------------------

def _frame_seeds() -> list[bytes]:
    from drivers.link import messages as m
    from drivers.link.control import Control, SyncInfo, pack_reject
    from drivers.link.frame import Frame, encode_frame

    sync = SyncInfo(1, 0, 77, 0, 0, 0, 0, 3, 16, 4096).pack()
    payloads = [(Control.SYNC, sync), (Control.ACK, b"\x00\x00\x00\x05"),
                (Control.REJECT, pack_reject(3, 0x22, 9, "bad")),
                m.encode(m.UploadBegin("program.dat", 1234, bytes(32))),
                m.encode(m.StatusReport(3, "program.dat", 4, 20, 9, (3,), 0, 0))]
    frames = [encode_frame(Frame(kind, seq=i, ack=2, payload=p, epoch=3, fec=i % 2 == 1))
              for i, (kind, p) in enumerate(payloads)]
    return [b"".join(frames), frames[1], frames[3]]


def _read_frames(data: bytes):
    """The receive path's byte reader: it never raises, it reports damage."""
    from drivers.link.frame import FrameDecoder

    events = FrameDecoder().feed(data)
    return events + FrameDecoder().feed(data[: len(data) // 2])


def _message_seeds() -> list[tuple[int, bytes]]:
    from drivers.link import messages as m
    from drivers.link.control import Control, SyncInfo, pack_reject

    samples = [m.Hello(), m.Ident(1, 0, "SWG091N2", 15, 540, "sim 1.0", 1 << 24), m.Ok(0x20),
               m.Error(0x0301, 0x25, "bad"), m.UploadBegin("a.dat", 10, bytes(32)),
               m.UploadReady("a.dat", 4), m.UploadChunk(4, b"abcdef"), m.UploadVerify("a.dat"),
               m.VerifyReport("a.dat", 10, bytes(32)), m.UploadCommit("a.dat"),
               m.Start("a.dat", 3), m.Pause(), m.StatusRequest(),
               m.StatusReport(3, "a.dat", 4, 20, 9, (3, 5), 0, 0), m.StateEvent(3, 2),
               m.ProgressEvent(4, 20, 9, (3,)), m.FaultEvent(0x0401, 4, "yarn break"),
               m.Bye(), m.ByeAck()]
    out = [m.encode(s) for s in samples]
    out.append((Control.REJECT, pack_reject(3, 0x22, 9, "bad")))
    out.append((Control.SYNC, SyncInfo(1, 0, 77, 0, 0, 0, 0, 3, 16, 4096).pack()))
    out.append((Control.SYNC_ACK, SyncInfo(1, 0, 78, 77, 5, 9, 4, 3, 16, 4096, 1).pack()))
    return out


@st.composite
def _messages(draw) -> tuple[int, bytes]:
    seeds = _message_seeds()
    kind, payload = draw(st.sampled_from(seeds))
    if draw(st.integers(0, 9)) == 0:
        kind = draw(st.integers(0, 255))
    return kind, draw(damaged([payload], text=False, max_random=64))


def _read_message(case: tuple[int, bytes]):
    """Decode a received payload of ``kind`` (application message or link control)."""
    from drivers.link import messages as m
    from drivers.link.control import Control, Decision, SyncInfo

    kind, payload = case
    if kind in (Control.SYNC, Control.SYNC_ACK):
        info = SyncInfo.unpack(payload)
        return Decision(info.decision)  # what the link does with an accepted SYNC_ACK
    return m.decode(kind, payload)


# -- the catalogue -------------------------------------------------------------------------------

def targets() -> list[Target]:
    from drivers.link.errors import LinkError
    from planner.constraints.errors import ConstraintError
    from planner.errors import KnitGraphFormatError, KnitoutError, ProfileError
    from simulators.validate import ProgramRejected
    from station.config import ConfigError

    return [
        *(_mesh_target(ext) for ext in ("obj", "ply", "stl", "off")),
        Target("knit graph", _knitgraph_seeds, _read_knitgraph, KnitGraphFormatError, 3),
        Target("knitout", _knitout_seeds, _read_knitout, KnitoutError, 3),
        Target(".dat", _dat_seeds, _read_dat, InputError, 3, text=False),
        Target("machine upload", lambda: _dat_seeds() + _knitout_seeds()[:1], _machine_program,
               ProgramRejected, 4, text=False),
        Target("constraints TOML", lambda: [CONSTRAINTS_SEED], _read_constraints,
               ConstraintError, 3),
        Target("profile TOML", lambda: [PROFILE_SEED], _read_profile, ProfileError, 3),
        Target("config TOML", lambda: [CONFIG_SEED], _read_config, ConfigError, 3),
        Target("queue integers", lambda: [("add --priority", 5), ("add --copies", 2),
                                          ("priority", -3), ("move --by", 2)],
               _queue_action, InputError, 3,
               strategy=lambda: st.tuples(st.sampled_from(QUEUE_ACTIONS), QUEUE_INTEGERS)),
        Target("link frames", _frame_seeds, _read_frames, MachineError, 4, text=False),
        Target("link messages", _message_seeds, _read_message, LinkError, 4,
               strategy=_messages),
    ]


class _LoggedTracebacks(logging.Handler):
    """Collects log records that carry a traceback (a library logging one to stderr is a
    traceback in front of the operator, even when the reader then refuses cleanly)."""

    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        if record.exc_info:
            self.records.append(record)


def outcome(target: Target, case: object) -> tuple[str, str]:
    """How one case ends: ``("accepted", "")``, ``("refused", message)`` or
    ``("traceback", what went wrong)`` (an exception the reader should not let out, a
    refusal that breaks the message rules, or a traceback logged on the way)."""
    handler = _LoggedTracebacks()
    root = logging.getLogger()
    root.addHandler(handler)
    try:
        target.run(case)
    except target.error as exc:
        message = str(exc)
        problem = ("empty error message" if not message.strip()
                   else "message of several lines" if "\n" in message
                   else f"exit code {exc.exit_code}, expected {target.exit_code}"
                   if exc.exit_code != target.exit_code else "")
        if problem:
            return "traceback", f"{target.name}: {problem}: {type(exc).__name__}: {message!r}"
        result = ("refused", message)
    except Exception:  # noqa: BLE001 - classifying them is the point
        return "traceback", traceback.format_exc(limit=-4)
    else:
        result = ("accepted", "")
    finally:
        root.removeHandler(handler)
    if handler.records:
        r = handler.records[0]
        return "traceback", f"logged a traceback: {r.name}: {r.getMessage()}"
    return result


def check(target: Target, case: object) -> None:
    """Assert one case ends as a result or a proper refusal (the suite's test body)."""
    how, detail = outcome(target, case)
    assert how != "traceback", detail
