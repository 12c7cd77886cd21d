"""``knit-station schedule``: writes checked knitout, reports figures, refuses bad graphs."""

from __future__ import annotations

import json

from planner.knitgraph import write_knitgraph
from planner.knitout.reader import read_knitout
from planner.schedule import generators as gen
from station import exit_codes
from station.cli import main


def test_schedule_writes_a_checked_program(tmp_path, capsys):
    src = tmp_path / "tube.txt"
    write_knitgraph(gen.taper([10, 10, 8]), src)
    out = tmp_path / "program.k"
    assert main(["schedule", str(src), "--out", str(out), "--json"]) == exit_codes.OK
    captured = capsys.readouterr()
    figures = json.loads(captured.out)
    assert figures["nodes"] == 28 and figures["passes"] > 0
    assert "wale" in figures["fidelity"]
    assert figures["peer_check"].startswith("peer accepts the program") and \
        "no warnings" in figures["peer_check"]
    assert "schedule" in captured.err and "fidelity" in captured.err and "bed" in captured.err
    program = read_knitout(out)
    assert program.headers["Machine"] == "SWG091N2"


def test_schedule_with_a_profile_and_waste_finish(tmp_path, capsys):
    src = tmp_path / "tube.txt"
    write_knitgraph(gen.taper([12, 12, 10]), src)
    prof = tmp_path / "tight.toml"
    prof.write_text('model = "SWG-tight"\nrack_limit = 1\n', encoding="utf-8")
    out = tmp_path / "p.k"
    code = main(["schedule", str(src), "--profile", str(prof), "--out", str(out),
                 "--finish", "waste"])
    assert code == exit_codes.OK
    text = capsys.readouterr().out
    assert "max_rack: 1" in text and "finish: waste" in text
    assert read_knitout(out).headers["Machine"] == "SWG-tight"


def test_helix_is_refused_and_nothing_written(tmp_path, capsys):
    src = tmp_path / "helix.txt"
    write_knitgraph(gen.helix(6, 3), src)
    out = tmp_path / "p.k"
    assert main(["schedule", str(src), "--out", str(out)]) == exit_codes.BAD_INPUT
    assert "helix" in capsys.readouterr().err
    assert not out.exists()


def test_bad_profile_is_refused(tmp_path, capsys):
    src = tmp_path / "tube.txt"
    write_knitgraph(gen.tube(6, 2), src)
    prof = tmp_path / "bad.toml"
    prof.write_text("rack_limt = 1\n", encoding="utf-8")
    code = main(["schedule", str(src), "--profile", str(prof), "--out", str(tmp_path / "p.k")])
    assert code == exit_codes.BAD_INPUT
    assert "unknown key 'rack_limt'" in capsys.readouterr().err
