"""Exporting a program to a USB stick (a temporary folder): names a machine shows, the check
before writing, clashes, the manifest, and full, read-only, vanished and pulled sticks that
leave the stick as it was."""

from __future__ import annotations

import functools
import hashlib
import json
import os
import shutil
from pathlib import Path

import pytest
from stick_fakes import listing, pulled_writer, quota_writer, read_only_writer

from drivers.shima import encode_dat
from drivers.transports.usb_drive import write_to_drive
from planner.errors import InputError, MachineError
from planner.knitout.reader import parse_knitout
from planner.profile import MachineProfile
from simulators.passes import course_count, split_passes
from simulators.samples import tube_program
from station.stick.export import (
    StickFullError,
    StickNameClash,
    StickReadOnlyError,
    export_program,
)
from station.stick.manifest import MANIFEST, ManifestError, read_manifest
from station.stick.mount import StickMissingError, mount_point
from station.stick.names import StickNameError, check_stick_name, file_stick_name, job_stick_name
from station.stick.status import stick_status
from station.stick.verify import ProgramCheckError

PROFILE = MachineProfile()
TUBE = tube_program(width=6, courses=10)
DAT = encode_dat(parse_knitout(TUBE), PROFILE)


def export(folder, name="tube.dat", data=DAT, **kw):
    kw.setdefault("require_mount", False)
    return export_program(data, folder, name, profile=PROFILE, source="tube", **kw)


def test_export_writes_the_bytes_and_lists_them_in_the_manifest(tmp_path):
    record = export(tmp_path, "tube.dat", job=4, job_name="tube", station="here:/data",
                    clock=lambda: 0.0)
    assert record.path == tmp_path / "tube.dat" and record.path.read_bytes() == DAT
    (entry,) = read_manifest(tmp_path)
    assert entry == record.entry
    assert entry.sha256 == hashlib.sha256(DAT).hexdigest() and entry.size == len(DAT)
    # courses as the simulated machine counts them (an independent count of the program)
    assert entry.courses == course_count(split_passes(parse_knitout(TUBE)))
    assert entry.yarns == ("3",) and entry.job == 4 and entry.written == "1970-01-01T00:00:00Z"
    doc = json.loads((tmp_path / MANIFEST).read_text())
    assert doc["format"] == 1 and doc["files"][0]["name"] == "tube.dat"
    assert listing(tmp_path) == [MANIFEST, "tube.dat"]


@pytest.mark.parametrize("name, why", [("a/b.dat", "path separators"),
                                       ("..\\x.dat", "path separators"),
                                       ("sweater-for-the-winter.dat", "1..16 ASCII"),
                                       ("pull\u00f6ver.dat", "1..16 ASCII"),
                                       (".dat", "1..16 ASCII"), ("a b.dat", "1..16 ASCII")])
def test_names_a_machine_cannot_show_are_refused_before_anything_is_written(tmp_path, name, why):
    with pytest.raises(StickNameError, match=why):
        export(tmp_path, name)
    assert listing(tmp_path) == []


def test_default_names_are_short_ascii_and_carry_the_job_id():
    assert check_stick_name("SOCK1") == "SOCK1.dat"
    assert job_stick_name(17, "sock") == "sock-17.dat"
    long = job_stick_name(12345, "Pullöver für Oma, Größe 40")
    assert long == "Pullover_f-12345.dat" and check_stick_name(long) == long
    assert file_stick_name(Path("/x/mein strick.dat")) == "mein_strick.dat"


def test_a_program_that_would_not_knit_is_refused_and_nothing_written(tmp_path):
    with pytest.raises(ProgramCheckError, match="would not knit"):
        export(tmp_path, data=DAT[:-10])  # truncated raster
    # encoded for a machine that racks 6 pitches: this one racks 4 at most
    racked = TUBE.replace("releasehook 3\n", "releasehook 3\nrack 6\nxfer f10 b4\n"
                          "xfer b4 f10\nrack 0\n", 1)
    data = encode_dat(parse_knitout(racked), MachineProfile(rack_limit=8))
    with pytest.raises(ProgramCheckError, match=r"tube:\d+: rack: racking 6 is beyond"):
        export(tmp_path, data=data)
    with pytest.raises(ProgramCheckError, match="unknown carrier .3."):
        export_program(DAT, tmp_path, "t.dat", profile=MachineProfile(carriers=("1", "2")),
                       source="tube", require_mount=False)
    assert listing(tmp_path) == []


def test_a_clash_is_an_error_unless_replace_or_the_same_job(tmp_path):
    (tmp_path / "TUBE.DAT").write_bytes(b"someone else's program")
    with pytest.raises(StickNameClash, match="another --name or pass --replace"):
        export(tmp_path, "tube.dat")
    assert (tmp_path / "TUBE.DAT").read_bytes() == b"someone else's program"
    record = export(tmp_path, "tube.dat", replace=True)
    assert record.replaced == "TUBE.DAT" and listing(tmp_path) == [MANIFEST, "tube.dat"]
    # the same content again is no clash; the same job from the same station neither
    export(tmp_path, "tube.dat")
    export(tmp_path, "job.dat", job=3, station="s")
    export(tmp_path, "job.dat", data=DAT + b"", job=3, station="s")
    with pytest.raises(StickNameClash, match="job 3"):
        export(tmp_path, "job.dat", data=_other_program(), job=4, station="s")
    assert [e.name for e in read_manifest(tmp_path)] == ["job.dat", "tube.dat"]


def _other_program() -> bytes:
    return encode_dat(parse_knitout(tube_program(width=4, courses=6)), PROFILE)


def test_entries_of_files_deleted_at_the_machine_leave_the_manifest(tmp_path):
    export(tmp_path, "a.dat")
    (tmp_path / "a.dat").unlink()
    export(tmp_path, "b.dat")
    assert [e.name for e in read_manifest(tmp_path)] == ["b.dat"]


def test_full_stick_leaves_no_half_file_and_the_old_files_intact(tmp_path):
    export(tmp_path, "old.dat")
    before = {p: (tmp_path / p).read_bytes() for p in listing(tmp_path)}
    with pytest.raises(StickFullError, match="the stick is full.*nothing was left half written"):
        export(tmp_path, "new.dat", data=_other_program(), writer=quota_writer(2000))
    assert {p: (tmp_path / p).read_bytes() for p in listing(tmp_path)} == before


def test_full_stick_found_before_writing_from_its_free_space(tmp_path, monkeypatch):
    import station.stick.export as export_module

    monkeypatch.setattr(export_module, "room", lambda folder: (1000, 10**9))
    with pytest.raises(StickFullError, match="1000 bytes free"):
        export(tmp_path)
    assert listing(tmp_path) == []


def test_read_only_stick_is_named_and_nothing_written(tmp_path):
    with pytest.raises(StickReadOnlyError, match="read-only.*write-protect"):
        export(tmp_path, writer=read_only_writer())
    assert listing(tmp_path) == []


def test_stick_pulled_mid_write_leaves_no_half_file(tmp_path):
    with pytest.raises(MachineError, match="nothing was left under that name"):
        export(tmp_path, writer=pulled_writer(3000))
    assert listing(tmp_path) == []


def test_vanished_and_missing_folders_are_one_line_input_errors(tmp_path):
    stick = tmp_path / "stick"
    stick.mkdir()
    export(stick)
    shutil.rmtree(stick)  # pulled between two exports
    with pytest.raises(StickMissingError, match="does not exist; insert the stick"):
        export(stick)
    (tmp_path / "file").write_text("x")
    with pytest.raises(StickMissingError, match="not a folder"):
        export(tmp_path / "file")
    assert not stick.exists()


def test_a_folder_on_the_stations_own_disk_is_not_a_stick(tmp_path):
    if mount_point(tmp_path) is not None:
        pytest.skip(f"{tmp_path} is on a mounted drive here")
    with pytest.raises(StickMissingError, match="not on a mounted drive.*--any-folder"):
        export(tmp_path, require_mount=True)
    assert listing(tmp_path) == []


@pytest.mark.skipif(not os.path.ismount("/dev/shm"), reason="needs a tmpfs mounted at /dev/shm")
def test_a_folder_on_a_mounted_drive_is_a_stick(tmp_path):
    folder = Path("/dev/shm") / f"knit-stick-{os.getpid()}"
    folder.mkdir()
    try:
        record = export(folder / "", require_mount=True)
        assert record.path.read_bytes() == DAT
        st = stick_status(folder)
        assert st.mounted and st.state == "stick mounted" and st.free > 0
        assert [e.name for e in st.files] == ["tube.dat"]
    finally:
        shutil.rmtree(folder)


def test_temporaries_of_dead_writers_are_removed_at_the_next_export(tmp_path):
    dead = tmp_path / ".knit-partial-999999999-tube.dat"
    live = tmp_path / f".knit-partial-{os.getpid()}-other.dat"
    dead.write_bytes(b"half")
    live.write_bytes(b"being written")
    export(tmp_path)
    assert not dead.exists() and live.exists()


def test_a_broken_manifest_is_named_and_the_stick_left_alone(tmp_path):
    (tmp_path / MANIFEST).write_text("{not json")
    with pytest.raises(ManifestError, match="knit-station.json: not a knit-station manifest"):
        export(tmp_path)
    assert listing(tmp_path) == [MANIFEST]
    assert issubclass(ManifestError, InputError)


def test_status_of_a_missing_stick_says_so(tmp_path):
    st = stick_status(tmp_path / "gone", require_mount=False)
    assert not st.mounted and st.state == "no stick" and "does not exist" in st.problem


def test_a_stick_pulled_during_the_write_is_named_as_gone(tmp_path):
    stick = tmp_path / "stick"
    stick.mkdir()

    def vanish(path):
        shutil.rmtree(stick)
        raise FileNotFoundError(2, "No such file or directory", str(path))

    with pytest.raises(StickMissingError, match="went away while tube.dat was written"):
        export(stick, writer=functools.partial(write_to_drive, opener=vanish))
    assert not stick.exists()


def test_the_check_reports_its_progress(tmp_path):
    seen = []
    export(tmp_path, progress=lambda stage, fraction, message: seen.append(stage))
    # decoding and the bed run report under "verify" (drivers.shima.verify), the write after
    assert seen[0] == "verify" and seen.count("verify") >= 2 and seen[-1] == "usb-drive"
