"""Triangle meshes: the record (``record``), generators of test shapes (``generate``); file
input and validation live beside them (``load``, ``validate``)."""

from planner.mesh.record import BoundaryLoop, Mesh, build_mesh

__all__ = ["BoundaryLoop", "Mesh", "build_mesh"]
