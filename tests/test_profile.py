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
        ('hook_side = "front"', "hook_side = 'front'; choose right or left"),
        ("hook_reach = -1", "hook_reach = -1 is out of range"),
        ("max_float = 0", "max_float = 0 is out of range 1..2000"),
        ('max_float = "long"', "max_float must be an integer"),
    ],
)
def test_bad_profiles(tmp_path, text, words):
    f = tmp_path / "m.toml"
    f.write_text(text + "\n")
    with pytest.raises(ProfileError, match=words) as info:
        load_profile(f)
    assert str(f) in str(info.value)


def test_a_profile_without_hook_or_float_keys_gets_the_documented_defaults(tmp_path):
    # issue 11: the yarn inserting hook at the right, reaching 5 needles; floats up to 20
    f = tmp_path / "m.toml"
    f.write_text('model = "SWG061N2"\nneedles = 360\n')
    p = load_profile(f)
    assert (p.hook_side, p.hook_reach, p.max_float) == ("right", 5, 20)
    import planner.profile as module

    for words in ('hook_side = "right"', "hook_reach = 5", "max_float = 20"):
        assert words in module.__doc__
    f.write_text('hook_side = "left"\nhook_reach = 3\nmax_float = 12\n')
    p = load_profile(f)
    assert (p.hook_side, p.hook_sign, p.hook_reach, p.max_float) == ("left", -1, 3, 12)
