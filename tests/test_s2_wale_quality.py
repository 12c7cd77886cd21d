"""Per-face size of a stripe form: exact for gradients, area share of |g| within 10 % of 1."""

from __future__ import annotations

import numpy as np

from planner.dec import d0, face_normals
from planner.guidance import guidance_forms
from planner.mesh.generate import cylinder
from planner.s2.wale_quality import form_vectors, unit_share
from planner.timefunction import harmonic_time


def test_the_face_vector_of_a_gradient_is_the_tangential_gradient():
    mesh = cylinder(rings=8, around=12, radius=1, height=2, jitter=0.2, seed=5)
    a = np.array([0.3, -1.2, 0.7])
    g = form_vectors(mesh, d0(mesh) @ (mesh.vertices @ a))
    n, _ = face_normals(mesh)
    tangential = a - (n @ a)[:, None] * n
    assert np.allclose(g, tangential, atol=1e-10)


def test_unit_share_of_the_wale_guidance_and_of_a_stretched_copy():
    mesh = cylinder(rings=8, around=12, radius=1, height=2)
    h = harmonic_time(mesh, [0], [1])
    _, ow = guidance_forms(mesh, h)
    assert unit_share(mesh, ow) > 0.99  # ω_w is a unit field along the rows
    assert unit_share(mesh, 1.15 * ow) == 0.0
    assert unit_share(mesh, 1.15 * ow, tol=0.2) > 0.99
