"""Fault plans for the simulator: TOML file, flags over the file, and clear errors."""

from __future__ import annotations

import pytest

from simulators.faults import FaultConfigError, FaultPlan, load_faults, with_overrides


def test_toml_file_and_flag_overrides(tmp_path):
    path = tmp_path / "faults.toml"
    path.write_text("corrupt = 0.01\ndisconnect-every = 5000\nyarn_break_at = 4\nseed = 3\n")
    plan = load_faults(path)
    assert plan == FaultPlan(corrupt=0.01, disconnect_every=5000, yarn_break_at=4, seed=3)
    assert plan.link_faults
    merged = with_overrides(plan, corrupt=0.0, stall_at=10, drop=None)
    assert merged.corrupt == 0.0 and merged.stall_at == 10 and merged.disconnect_every == 5000
    assert with_overrides(plan) is plan
    assert not FaultPlan(yarn_break_at=2).link_faults


@pytest.mark.parametrize("text, words", [
    ("corupt = 0.1\n", "unknown fault 'corupt'"),
    ("corrupt = 1.5\n", "[0, 1)"),
    ("disconnect_every = 0\n", "positive"),
    ("reboot_at = 'soon'\n", "must be an integer"),
    ("stall_seconds = -1\n", ">= 0"),
    ("stall_seconds = nan\n", "finite number of seconds"),
    ("stall_seconds = inf\n", "finite number of seconds"),
    ("corrupt = nan\n", "[0, 1)"),
    ("corrupt = \n", "not valid TOML"),
])
def test_bad_fault_files_name_file_and_key(tmp_path, text, words):
    path = tmp_path / "f.toml"
    path.write_text(text)
    with pytest.raises(FaultConfigError) as info:
        load_faults(path)
    assert words in str(info.value) and str(path) in str(info.value)


def test_missing_fault_file():
    with pytest.raises(FaultConfigError, match="cannot read fault file"):
        load_faults("/nonexistent/faults.toml")
