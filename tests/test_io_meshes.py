"""OBJ and PLY polygon meshes: n-gons and names survive a round trip."""

from __future__ import annotations

import numpy as np
import pytest

from snapwright.io import PolygonMesh, read_mesh, write_mesh
from snapwright.synth import make_building


@pytest.mark.parametrize("extension", [".obj", ".ply"])
def test_building_round_trip_keeps_ngons_and_groups(tmp_path, extension):
    truth = make_building("dormer", seed=3)
    assert max(len(f) for f in truth.faces) > 4  # n-gons, not only triangles and quads
    path = tmp_path / f"truth{extension}"
    write_mesh(truth, path)
    result = read_mesh(path)
    np.testing.assert_allclose(result.vertices, truth.vertices, atol=1e-6)
    assert [f.tolist() for f in result.faces] == [f.tolist() for f in truth.faces]
    assert result.groups == truth.groups
    if extension == ".obj":
        assert result.objects == truth.objects


def test_obj_reads_texture_and_normal_indices_and_relative_indices(tmp_path):
    path = tmp_path / "indices.obj"
    path.write_text("# hand-written\nmtllib x.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n"
                    "o slab\ng roof\nusemtl red\nf 1/1/1 2/1/1 3/1/1 4/1/1\ng wall\nf -4//1 -1//1 -2//1\n")
    mesh = read_mesh(path)
    assert [f.tolist() for f in mesh.faces] == [[0, 1, 2, 3], [0, 3, 2]]
    assert mesh.groups == ["roof", "wall"] and mesh.objects == ["slab", "slab"]


def test_obj_rejects_unknown_statements(tmp_path):
    from snapwright import SnapwrightError
    path = tmp_path / "odd.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nbogus 1 2\nf 1 2 3\n")
    with pytest.raises(SnapwrightError, match="line 4"):
        read_mesh(path)


def test_ply_mesh_faces_keep_their_order_and_length(tmp_path):
    mesh = PolygonMesh(np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0], [1, 2, 0], [0, 2, 0.0]]),
                       [[0, 1, 2, 3, 4, 5]], ["floor"])
    path = tmp_path / "l.ply"
    write_mesh(mesh, path)
    back = read_mesh(path)
    assert back.faces[0].tolist() == [0, 1, 2, 3, 4, 5] and back.groups == ["floor"]
