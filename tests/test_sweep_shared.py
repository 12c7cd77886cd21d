"""The whole product on shared meshes, through the CLI (``benchmarks.sweep``): plan with S2 →
fidelity proof → ``.dat`` → decode → send and knit on a ``knit-sim`` process → the simulated
fabric equals the virtual-bed fabric of ``program.k``. Plus the fabric comparison itself."""

from __future__ import annotations

import pytest

from benchmarks.sweep import Simulator, cases, fabric_key, run_case

MODELS = ("cylinder", "sock", "cactus")


@pytest.fixture(scope="module")
def sim(tmp_path_factory, shared):
    s = Simulator(tmp_path_factory.mktemp("sim"))
    yield s
    assert s.close() == 0


@pytest.mark.slow
@pytest.mark.integration
@pytest.mark.corpus
@pytest.mark.parametrize("model", MODELS)
def test_plan_encode_send_knit_matches_at_median_edge_length(model, sim, tmp_path):
    [case] = cases([1.0], {model})
    o = run_case(case, tmp_path / "out", sim)
    assert o.failures == [], o.failures
    f = o.figures
    assert f["plan_rc"] == f["dat_rc"] == f["decode_rc"] == f["send_rc"] == 0
    assert f["helices"][1] == 0 and f["nodes"] > 0
    assert f["roundtrip"] and f["fabric_match"]
    assert f["courses"][0] == f["courses"][1] > 0  # knitted to the program's last course
    assert f["sim"] == f["bed"]  # passes, transfers, max |rack|, loops
    assert f["schedule"]["passes"] > 0


def _loop(i, needle, kind="knit", parents=(), carriers=("1",)):
    return {"id": i, "needle": needle, "kind": kind, "parents": list(parents),
            "carriers": list(carriers)}


def test_fabric_key_ignores_loop_ids_but_not_structure():
    a = [_loop(0, "f1", "tuck"), _loop(1, "f2", "tuck"), _loop(2, "f1", parents=[0]),
         _loop(3, "f2", parents=[1])]
    # the same fabric with the two needles' operations in the other order within each pass
    b = [_loop(0, "f2", "tuck"), _loop(1, "f1", "tuck"), _loop(2, "f2", parents=[0]),
         _loop(3, "f1", parents=[1])]
    drops_a = [{"needle": "f1", "loops": [2]}]
    drops_b = [{"needle": "f1", "loops": [3]}]
    assert fabric_key(a, drops_a) == fabric_key(b, drops_b)
    c = [*a[:3], _loop(3, "f2", parents=[0])]  # f2's second loop pulled through f1's tuck
    assert fabric_key(c, drops_a) != fabric_key(a, drops_a)
    d = [*a[:3], _loop(3, "f2", "tuck")]
    assert fabric_key(d, drops_a) != fabric_key(a, drops_a)
    assert fabric_key(a, [{"needle": "f2", "loops": [3]}]) != fabric_key(a, drops_a)
