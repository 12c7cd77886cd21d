"""Each traceback the fuzz suite (or probing next to it) found, pinned at the reader that now
refuses it with a one-line project error naming the place and the fix."""

from __future__ import annotations

import logging

import pytest
from fuzz_targets import CONSTRAINTS_SEED, _read_constraints, _tube_trimesh
from material import KNITGRAPHS

from drivers.link.control import Control, SyncInfo
from drivers.link.errors import MessageFormatError
from planner.constraints.errors import ConstraintError
from planner.errors import InputError, KnitGraphFormatError, KnitoutError, ProfileError
from planner.knitgraph.textio import parse_knitgraph
from planner.mesh.load import load_mesh
from planner.mesh.validate import DegenerateGeometryError, MeshFormatError
from planner.profile import load_profile
from station.queue.limits import COPIES, PRIORITY


def one_line(exc: pytest.ExceptionInfo) -> str:
    text = str(exc.value)
    assert text and "\n" not in text
    return text


def test_mesh_coordinate_1e308_is_refused_before_the_neighbour_search(tmp_path):
    p = tmp_path / "m.obj"
    p.write_text("v 0 0 0\nv 1e308 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(DegenerateGeometryError) as err:
        load_mesh(p)
    assert "coordinates beyond ±1e+09 mesh units at vertex 1 (e.g. 1e+308)" in one_line(err)


def test_scaled_coordinates_are_checked_in_millimetres(tmp_path):
    p = tmp_path / "m.obj"
    p.write_text("v 0 0 0\nv 1e6 0 0\nv 0 1e6 0\nf 1 2 3\n")
    with pytest.raises(DegenerateGeometryError, match="beyond ±1e\\+09 mm"):
        load_mesh(p, scale=1e4)


def test_obj_vertex_with_two_numbers_is_a_format_error(tmp_path):
    p = tmp_path / "m.obj"
    p.write_text("v 0 0 0\nv 1 0\nv 0 1 0\nv 1 1 0\nf 1 3 4\n")
    with pytest.raises(MeshFormatError) as err:
        load_mesh(p)
    assert one_line(err) == f"{p}:2: cannot read as .obj: 'v' needs 3, 4, 6 or 7 numbers, got '1 0'"


def test_damaged_stl_logs_no_traceback(tmp_path, caplog):
    text = _tube_trimesh().export(file_type="stl_ascii").replace("facet normal ", "facet normal\0",
                                                                 1)
    p = tmp_path / "m.stl"
    p.write_text(text)
    import trimesh

    with caplog.at_level(logging.DEBUG):  # trimesh itself logs a traceback for this file
        trimesh.load(str(p), file_type="stl", process=False, force="mesh")
    assert any(r.exc_info for r in caplog.records)
    caplog.clear()
    with caplog.at_level(logging.DEBUG):
        try:
            load_mesh(p)
        except MeshFormatError as exc:
            assert "\n" not in str(exc)
    assert [r for r in caplog.records if r.exc_info] == []


@pytest.mark.parametrize("word, message", [
    (str(2**63), f"row_out = {2**63} is out of range (node ids are 0..{2**62}, -1 for none)"),
    ("9" * 5000, "row_out = '999999999999999999999999'… is not an integer node id"),
    ("-2", "row_out = -2 is out of range"),
    ("1.5", "row_out = '1.5' is not an integer node id"),
])
def test_knit_graph_ids_past_int64_name_the_line(word, message):
    lines = (KNITGRAPHS / "sock-cut.txt").read_text().splitlines()
    words = lines[2].split()
    words[5] = word
    lines[2] = " ".join(words)
    with pytest.raises(KnitGraphFormatError) as err:
        parse_knitgraph("\n".join(lines), source="g.txt")
    assert one_line(err).startswith("g.txt:3: ") and message in str(err.value)


@pytest.mark.parametrize("text, message", [
    ("needles = " + "9" * 5000 + "\n", "a number of more than 4300 digits (line 1)"),
    ("a = " + "[" * 3000 + "]" * 3000 + "\n", "nested too deeply"),
    ("model = 'x'\n\xff", "not UTF-8 text (byte 12)"),
])
def test_toml_oddities_are_profile_errors(tmp_path, text, message):
    p = tmp_path / "p.toml"
    p.write_bytes(text.encode("utf-8", "surrogateescape") if "\xff" not in text
                  else text.encode("latin-1"))
    with pytest.raises(ProfileError) as err:
        load_profile(p)
    assert message in one_line(err)


@pytest.mark.parametrize("old, new, message", [
    ("index = 0", f"index = {2**63}", f"index = {2**63} is beyond ±1000000"),
    ("value = 0.0", "value = nan", "value must be a finite number, got nan"),
    ("value = 0.0", "value = -inf", "value must be a finite number, got -inf"),
])
def test_constraint_numbers_past_the_solver_are_refused(old, new, message):
    text = CONSTRAINTS_SEED.decode().replace(old, new, 1)
    with pytest.raises(ConstraintError) as err:
        _read_constraints(text.encode())
    assert message in one_line(err)


def test_constraints_not_utf8_name_the_byte():
    with pytest.raises(ConstraintError) as err:
        _read_constraints(b"[options]\nroot_loop = 0 # \xe9\n")
    assert "cannot read the constraints file: not UTF-8 text (byte 26)" in one_line(err)


def test_sync_with_an_unknown_decision_is_a_message_error():
    payload = SyncInfo(1, 0, 5, 0, 0, 0, 0, 1, 16, 1024, 7).pack()
    with pytest.raises(MessageFormatError, match="SYNC decision 7 is not one of") as err:
        SyncInfo.unpack(payload)
    assert err.value.kind == Control.SYNC and err.value.exit_code == 4


@pytest.mark.parametrize("call, message", [
    (lambda q, job: q.set_priority(job, 2**63), f"priority = {2**63} is outside"),
    (lambda q, job: q.set_priority(job, PRIORITY[1] + 1), "is outside -1000000..1000000"),
    (lambda q, job: q.set_copies(job, 2**63), f"copies = {2**63} is outside"),
    (lambda q, job: q.set_copies(job, COPIES[1] + 1), "is outside 1..10000"),
    (lambda q, job: q.retry(job, from_course=2**63), "from course"),
    (lambda q, job: q.get(2**63), f"no job {2**63}"),
    (lambda q, job: q.get(-(2**63) - 1), "no job"),
])
def test_queue_integers_are_checked_before_sqlite(q, mesh, call, message):
    job = q.add(mesh).id
    with pytest.raises(InputError) as err:  # JobNotFound is one
        call(q, job)
    assert message in one_line(err)
    assert q.get(job).priority == 0 and q.get(job).copies == 1


def test_queue_add_checks_priority_and_copies_before_making_a_folder(q, mesh):
    with pytest.raises(InputError, match="priority = 9223372036854775808 is outside"):
        q.add(mesh, priority=2**63)
    with pytest.raises(InputError, match="copies = 0 is outside 1..10000"):
        q.add(mesh, copies=0)
    assert q.jobs() == [] and list((q.data_root / "jobs").iterdir()) == []


def test_knit_graph_not_utf8_names_line_and_byte(tmp_path):
    from planner.knitgraph.textio import read_knitgraph

    p = tmp_path / "g.txt"
    p.write_bytes((KNITGRAPHS / "sock-cut.txt").read_bytes().replace(b"\n", b"\n\xff", 1))
    first = (KNITGRAPHS / "sock-cut.txt").read_bytes().index(b"\n") + 1
    with pytest.raises(KnitGraphFormatError) as err:
        read_knitgraph(p)
    assert one_line(err) == f"{p}:2: not UTF-8 text (byte {first}); knit-graph files are ASCII " \
        "or UTF-8"


@pytest.mark.parametrize("text, message", [
    ('data_root = "/tmp/a\\u0000b"\n', "data_root = '/tmp/a\\x00b' holds a NUL character"),
    ('[machine]\nport = "socket://h\\u0000:1"\n', "machine.port = "),
    ('data_root = "~no-such-user-13/x"\n',
     "data_root '~no-such-user-13/x': cannot find the home folder of '~no-such-user-13'"),
    ('[machine]\nprofile = "~no-such-user-13/p.toml"\n', "machine.profile '~no-such-user-13"),
])
def test_config_paths_that_no_os_call_can_take_are_config_errors(tmp_path, text, message):
    from station.config import ConfigError, load_config

    p = tmp_path / "config.toml"
    p.write_text(text)
    with pytest.raises(ConfigError) as err:
        load_config(p)
    assert message in one_line(err)


def test_data_root_flag_with_an_unknown_home_is_one_line_exit_3(tmp_path, capsys):
    from station.cli import main

    assert main(["queue", "--data-root", "~no-such-user-13/x", "list"]) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot find the home folder of '~no-such-user-13'" in err


def test_toml_path_with_a_nul_is_refused_before_any_os_call():
    with pytest.raises(ProfileError, match=r"a\\0b\.toml: cannot read machine profile: the path "
                       "holds a NUL character"):
        load_profile("a\0b.toml")


def test_needle_number_past_float_range_is_a_knitout_error():
    """A 400-digit needle number reached float arithmetic in the bed's pass counter."""
    from planner.knitout.bed import VirtualBed
    from planner.knitout.reader import parse_knitout
    from planner.profile import MachineProfile

    text = ";!knitout-2\n;;Carriers: 1 2 3 4 5 6 7 8 9 10\ninhook 3\ntuck + f" + "9" * 400 + " 3\n"
    with pytest.raises(KnitoutError) as err:
        VirtualBed(MachineProfile()).run(parse_knitout(text, source="k.k"))
    assert one_line(err).startswith("k.k:4: tuck: needle 'f99999")
    assert "index beyond ±1000000 (no bed is that wide)" in str(err.value)
