"""planner.tomlio.read_toml and the three readers that use it (profile, faults, config): the
file is named, the reason is given, and each raises its own error class."""

from __future__ import annotations

import pytest

from planner.errors import ProfileError
from planner.profile import load_profile
from planner.tomlio import read_toml
from simulators.faults import FaultConfigError, load_faults
from station.config import ConfigError, load_config


def test_reads_a_table(tmp_path):
    p = tmp_path / "a.toml"
    p.write_text('x = 1\n[t]\nname = "é"\n', encoding="utf-8")
    assert read_toml(p, ProfileError, "thing") == {"x": 1, "t": {"name": "é"}}


@pytest.mark.parametrize("make, reason", [
    (lambda p: None, "cannot read thing: No such file or directory"),
    (lambda p: p.mkdir(), "cannot read thing: Is a directory"),
    (lambda p: p.write_bytes(b"x = 1\n\xff\xfe"), "cannot read thing: not UTF-8 text (byte 6)"),
    (lambda p: p.write_text("x = \n"), "not valid TOML: "),
])
def test_errors_name_the_file_and_the_reason(tmp_path, make, reason):
    p = tmp_path / "bad.toml"
    make(p)
    with pytest.raises(ProfileError) as info:
        read_toml(p, ProfileError, "thing")
    assert str(info.value).startswith(f"{p}: {reason}")


def test_invalid_toml_gives_the_line(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("a = 1\nb = = 2\n")
    with pytest.raises(ProfileError, match=r"not valid TOML: .*line 2"):
        read_toml(p, ProfileError, "thing")


@pytest.mark.parametrize("load, error, what", [
    (load_profile, ProfileError, "machine profile"),
    (load_faults, FaultConfigError, "fault file"),
    (load_config, ConfigError, "config"),
])
def test_each_reader_keeps_its_error_class_and_words(tmp_path, load, error, what):
    bad = tmp_path / "bad.toml"
    bad.write_text("key = [\n")
    with pytest.raises(error, match=f"^{bad}: not valid TOML"):
        load(bad)
    folder = tmp_path / "folder.toml"
    folder.mkdir()
    with pytest.raises(error, match=f"^{folder}: (cannot read {what}|no such config file)"):
        load(folder)
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\xff")
    with pytest.raises(error, match=f"^{binary}: cannot read {what}: not UTF-8"):
        load(binary)
