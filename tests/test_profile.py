"""Machine profile: defaults, TOML loading, and errors that name the key."""

from __future__ import annotations

import pytest

from planner.errors import ProfileError
from planner.profile import MachineProfile, load_profile


def test_defaults_are_an_swg091n2():
    p = load_profile(None)
    assert p == MachineProfile()
    assert p.model == "SWG091N2" and p.rack_limit == 4 and p.max_stacked == 2
    assert p.carriers == tuple(str(c) for c in range(1, 11))


def test_toml_round_trip(tmp_path):
    f = tmp_path / "m.toml"
    f.write_text('model = "SWG061N2"\nneedles = 360\nrack_limit = 2\ncarriers = ["1", "2"]\n')
    p = load_profile(f)
    assert (p.model, p.needles, p.rack_limit, p.carriers) == ("SWG061N2", 360, 2, ("1", "2"))


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("rack_limt = 3", "unknown key 'rack_limt'"),
        ("rack_limit = 30", "rack_limit = 30 is out of range"),
        ('needles = "many"', "needles must be an integer"),
        ("stitch_range = [9, 1]", r"stitch_range = \[9, 1\] is empty"),
        ("speed_number = 99", "speed_number = 99 is outside speed_range"),
        ("model = ", "not valid TOML"),
    ],
)
def test_bad_profiles(tmp_path, text, words):
    f = tmp_path / "m.toml"
    f.write_text(text + "\n")
    with pytest.raises(ProfileError, match=words) as info:
        load_profile(f)
    assert str(f) in str(info.value)
