"""Knöppel wale phase: unit-modulus inverse iteration spreads the decreases of a tapering band."""

from __future__ import annotations

import numpy as np
import pytest
from material import MESHES

from planner.constraints import ConstraintSet, compile_system
from planner.dec import d1, energy_weights
from planner.guidance import guidance_forms
from planner.mesh.generate import cylinder
from planner.mesh.load import load_mesh
from planner.s2.form import S2Form, with_free_faces
from planner.s2.knoppel import phase_wale, stripe_form
from planner.timefunction import harmonic_time


@pytest.fixture(scope="module")
def band():
    """The hemisphere band knitted from the equator: (mesh, h, ω_w, P = median edge)."""
    mesh = load_mesh(MESHES / "hemisphere-7x32.obj")
    loops = sorted(mesh.loops, key=lambda lp: -lp.length)
    h = harmonic_time(mesh, [loops[0].id], [lp.id for lp in loops[1:]])
    _, ow = guidance_forms(mesh, h)
    lengths = np.linalg.norm(np.diff(mesh.vertices[mesh.edges], axis=1)[:, 0], axis=1)
    return mesh, h, ow, float(np.median(lengths))


def _energy(mesh, ow, period, psi) -> tuple[float, np.ndarray]:
    """(S2 wale energy with the phase's face integers fixed, those integers (F,))."""
    cset = with_free_faces(ConstraintSet(), mesh.n_faces)
    form = S2Form(mesh, compile_system(mesh, cset, "wale", period), ow, energy_weights(mesh))
    sigma, _ = stripe_form(mesh, ow, psi, period)
    k = form.optimise_rest(mesh, form.integers_from(sigma))
    return form.solve(k)[1], form.faces(k)


def test_the_unit_phase_is_unit_and_its_stripe_form_closed_modulo_p(band):
    mesh, _, ow, period = band
    psi = phase_wale(mesh, ow, period)
    assert np.allclose(np.abs(psi), 1.0)
    sigma, k = stripe_form(mesh, ow, psi, period)
    curl = d1(mesh) @ sigma / period
    assert np.allclose(curl, k, atol=1e-9)


def test_an_untwisted_tube_gets_straight_wales_and_no_singular_face():
    mesh = cylinder(rings=10, around=16, radius=1, height=2)
    h = harmonic_time(mesh, [0], [1])
    _, ow = guidance_forms(mesh, h)
    period = 2 * np.pi / 16  # 16 wales around
    for unit in (True, False):
        _, k = stripe_form(mesh, ow, phase_wale(mesh, ow, period, unit=unit), period)
        assert not k.any()


def test_unit_phase_spreads_the_decreases_of_the_band_over_its_height(band):
    mesh, h, ow, period = band
    e_unit, k_unit = _energy(mesh, ow, period, phase_wale(mesh, ow, period))
    e_eig, k_eig = _energy(mesh, ow, period, phase_wale(mesh, ow, period, iterations=12,
                                                        unit=False))
    # the band narrows from ~29 to ~7.5 periods: ~21 wales end (decreases, index −1)
    curl = float((d1(mesh) @ ow).sum() / period)
    for k in (k_unit, k_eig):
        assert abs(int(k.sum()) - curl) < 2.5
    assert e_unit < 0.5 * e_eig
    # the plain eigenvector's magnitude fades where the curl is dense, so its zeros crowd the
    # top third; the unit phase keeps the lower two thirds' share (more than a third of them)
    hf = h[mesh.faces].mean(axis=1)
    low_unit = np.abs(k_unit[hf < 2 / 3]).sum() / np.abs(k_unit).sum()
    low_eig = np.abs(k_eig[hf < 2 / 3]).sum() / np.abs(k_eig).sum()
    assert low_unit > 1 / 3 > low_eig
