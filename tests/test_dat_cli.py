"""``knit-station dat``: encode, --decode, --dump, and one-line errors with exit code 3."""

from __future__ import annotations

from station.cli import main

EXAMPLE = (";!knitout-2\n;;Carriers: 1 2 3 4 5 6 7 8 9 10\n;;Position: Keep\nin 3\n"
           "knit - f13 3\nknit - f12 3\nknit - f11 3\nknit + f11 3\nknit + f12 3\nknit + f13 3\n"
           "out 3\n")


def test_encode_decode_dump(tmp_path, capsys):
    src = tmp_path / "program.k"
    src.write_text(EXAMPLE)
    assert main(["dat", str(src)]) == 0  # default output: program.dat beside it
    dat = tmp_path / "program.dat"
    assert dat.stat().st_size == 2926
    assert main(["dat", str(src), "-o", str(tmp_path / "other.dat")]) == 0
    assert (tmp_path / "other.dat").read_bytes() == dat.read_bytes()
    capsys.readouterr()
    assert main(["dat", "--decode", str(dat)]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[3:] == EXAMPLE.splitlines()[3:]
    assert main(["dat", "--dump", str(dat)]) == 0
    assert "R10=103" in capsys.readouterr().out
    assert main(["dat", "--decode", str(dat), "-o", str(tmp_path / "back.k")]) == 0
    assert main(["dat", str(tmp_path / "back.k"), "-o", str(tmp_path / "back.dat")]) == 0
    assert (tmp_path / "back.dat").read_bytes() == dat.read_bytes()


def test_refusal_is_one_line_with_the_knitout_line(tmp_path, capsys):
    src = tmp_path / "bad.k"
    src.write_text(EXAMPLE.replace("knit - f12 3", "xfer f12 f11"))
    assert main(["dat", str(src)]) == 3
    err = capsys.readouterr().err.strip()
    assert err == (f"knit-station: error: {src}:6: xfer f12 f11: both needles are on the front "
                   "side; a loop moves to the opposite bed (e.g. f5 to b5)")
    assert not (tmp_path / "bad.dat").exists()


def test_bad_dat_names_file_and_offset(tmp_path, capsys):
    bad = tmp_path / "bad.dat"
    bad.write_bytes(b"\x00" * 100)
    assert main(["dat", "--decode", str(bad)]) == 3
    err = capsys.readouterr().err
    assert f"{bad}, byte 100 (0x64): file is 100 bytes" in err
    assert main(["dat", "--decode", str(tmp_path / "missing.dat")]) == 3
    assert "cannot read" in capsys.readouterr().err
