"""A humanoid's visual meshes for the browser, decimated: a page of a few MB, not twenty.

example-robot-data's STL meshes are fine for rendering a still (g1: 290,000 triangles, 14.5
MB of files; talos: 159,000, 7.9 MB); an animation page inlines each once, and at full size
g1's jump page was 20.5 MB. :func:`decimated_mesh` keeps :data:`SHARE` of each mesh's
triangles (at least :data:`LEAST`), by quadric edge collapse (``fast_simplification``, the
library pyvista uses), on the mesh with its duplicated STL vertices merged.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

SHARE = 0.1
"""The share of a mesh's triangles kept."""
LEAST = 500
"""A mesh keeps at least this many triangles (or all it has)."""
AGGRESSIVENESS = 3
"""``fast_simplification``'s ``agg`` (its default 7): at 3 every decimated mesh of g1 and talos
stays within 1.5 % of its size outside the original's bounding box, its extent within 2.3 %
(at 7 and 200 triangles at least, g1's wrists moved 7 % and shrank 14 %)."""
_STL_TRIANGLE = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attr", "<u2")])


def read_binary_stl(path: Path) -> tuple[np.ndarray, np.ndarray] | None:
    """``(vertices (n, 3), faces (m, 3))`` of a binary STL file, its equal vertices merged.

    None if the file is not one (an ASCII STL, another format).
    """
    data = Path(path).read_bytes()
    if len(data) < 84:
        return None
    count = int(np.frombuffer(data, "<u4", 1, 80)[0])
    if len(data) != 84 + 50 * count or count == 0:
        return None
    corners = np.frombuffer(data, _STL_TRIANGLE, count, 84)["vertices"].reshape(-1, 3)
    vertices, faces = np.unique(corners.astype(np.float64), axis=0, return_inverse=True)
    return vertices, faces.reshape(-1, 3)


def decimated_mesh(geometry_object):
    """The object's mesh file, :data:`SHARE` of its triangles, as meshcat geometry.

    A ``meshcat.geometry.TriangularMeshGeometry``, unscaled as the file is (the scene scales
    it as it does a file); None where the object is not a binary STL file (the caller's own
    loader then takes it).
    """
    import meshcat.geometry as mg

    path = Path(geometry_object.meshPath)
    if path.suffix.lower() != ".stl" or not path.is_file():
        return None
    mesh = _decimated(str(path.resolve()))
    return None if mesh is None else mg.TriangularMeshGeometry(*mesh)


@functools.cache
def _decimated(path: str) -> tuple[np.ndarray, np.ndarray] | None:
    """The decimated mesh of one file, once per process (a notebook draws a robot often)."""
    import fast_simplification

    mesh = read_binary_stl(Path(path))
    if mesh is None:
        return None
    vertices, faces = mesh
    target = max(LEAST, int(SHARE * len(faces)))
    if target < len(faces):
        vertices, faces = fast_simplification.simplify(
            vertices, faces, target_reduction=1.0 - target / len(faces), agg=AGGRESSIVENESS
        )
    vertices.flags.writeable = False  # shared by every page of the process
    faces.flags.writeable = False
    return vertices, faces


__all__ = ["AGGRESSIVENESS", "LEAST", "SHARE", "decimated_mesh", "read_binary_stl"]
