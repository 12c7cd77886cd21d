"""Station configuration: defaults, every key, and errors that name the key."""

from __future__ import annotations

from pathlib import Path

import pytest

from station.config import ConfigError, load_config


def test_defaults_without_file(tmp_path, monkeypatch):
    monkeypatch.delenv("KNIT_STATION_CONFIG", raising=False)
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "none"))
    monkeypatch.setenv("KNIT_STATION_HOME", str(tmp_path / "home"))
    cfg = load_config()
    assert cfg.data_root == tmp_path / "home"
    assert cfg.is_simulated and cfg.profile_path is None and cfg.source == "defaults"


def test_full_file(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('data_root = "data"\n[machine]\nport = "socket://127.0.0.1:9"\n'
                 'profile = "/p.toml"\n[worker]\ntransfer_retries = 5\npoll_seconds = 1\n')
    cfg = load_config(f)
    assert cfg.data_root == tmp_path / "data"  # relative to the config file
    assert cfg.machine_port == "socket://127.0.0.1:9" and not cfg.is_simulated
    assert cfg.profile_path == Path("/p.toml")
    assert cfg.transfer_retries == 5 and cfg.poll_seconds == 1.0


@pytest.mark.parametrize("text, match", [
    ("dta_root = 'x'", r"unknown key 'dta_root'"),
    ("[machine]\nprot = 'x'", r"unknown key 'machine.prot'"),
    ("[worker]\ntransfer_retries = 0", r"worker.transfer_retries = 0 must be an integer 1..100"),
    ("[worker]\ntransfer_retries = 'a'", r"worker.transfer_retries = 'a'"),
    ("machine = 3", r"\[machine\] must be a table"),
    ("data_root = ", "not valid TOML"),
])
def test_errors_name_file_and_key(tmp_path, text, match):
    f = tmp_path / "c.toml"
    f.write_text(text)
    with pytest.raises(ConfigError, match=match) as info:
        load_config(f)
    assert str(f) in str(info.value)


def test_explicit_missing_file_is_an_error(tmp_path):
    with pytest.raises(ConfigError, match="no such config file"):
        load_config(tmp_path / "missing.toml")
