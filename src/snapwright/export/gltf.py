"""glTF 2.0 (.gltf with the buffer embedded, or .glb): a node per polygon along the hierarchy.

The building's root node holds the walls, roofs and ground; windows and doors are children of
their wall's node, reveals of their window's. Every node's ``extras`` carry the label, the
polygon id and the parent id; every label has its own material. glTF is y-up and float32:
the root node turns z-up into y-up and moves the model back from the centre its positions are
stored around, so georeferenced coordinates keep their precision. Textured parts use one
material per atlas image (PNG in the buffer, ``TEXCOORD_0`` per vertex); the others their label's.
"""

from __future__ import annotations

import base64
import os
from pathlib import Path

import numpy as np
import pygltflib as gl

from snapwright.errors import SnapwrightError
from snapwright.export.obj import part_name
from snapwright.export.scene import Building, Part, outward_normal
from snapwright.labels import LABEL_COLOR
from snapwright.texture.blobs import encode_png

Z_UP_TO_Y_UP = [-np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)]   # -90 degrees about x, as (x, y, z, w)


def write_gltf(building: Building, path: str | os.PathLike) -> None:
    path = Path(path)
    centre = (building.vertices.min(axis=0) + building.vertices.max(axis=0)) / 2
    materials = sorted({part.label or "part" for part in building.parts if part.id not in building.textures})
    document = gl.GLTF2(asset=gl.Asset(generator="snapwright", version="2.0"),
                        materials=[_material(name) for name in materials])
    blob = bytearray()
    atlases = building.atlases()
    if atlases:
        _add_atlases(document, blob, atlases.images)
    node_of: dict[int, int] = {}
    for part in building.parts:
        material = (len(materials) + atlases.placements[part.id].atlas if part.id in building.textures
                    else materials.index(part.label or "part"))
        mesh = _add_mesh(document, blob, building, part, centre, material)
        node_of[part.id] = len(document.nodes)
        document.nodes.append(gl.Node(name=part_name(part), mesh=mesh,
                                      extras={"label": part.label, "polygon": part.id, "parent": part.parent,
                                              "side_of": part.side_of}))
    root = gl.Node(name=building.name, rotation=Z_UP_TO_Y_UP,
                   translation=[float(centre[0]), float(centre[2]), float(-centre[1])],
                   extras={"closed": building.closed, "polygons": len(building.parts)})
    for part in building.parts:
        holder = root if part.parent is None else document.nodes[node_of[part.parent]]
        holder.children.append(node_of[part.id])
    document.nodes.append(root)
    document.scenes = [gl.Scene(nodes=[len(document.nodes) - 1])]
    document.scene = 0
    document.buffers = [gl.Buffer(byteLength=len(blob))]
    try:
        if path.suffix.lower() == ".glb":
            document.set_binary_blob(bytes(blob))
            document.save_binary(str(path))
        else:
            document.buffers[0].uri = "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
            document.save_json(str(path))
    except OSError as exc:
        raise SnapwrightError(f"cannot write ({exc.strerror})", path) from None


def _material(label: str) -> gl.Material:
    r, g, b = (c / 255 for c in LABEL_COLOR.get(label, (200, 200, 200)))
    return gl.Material(name=label, doubleSided=False,
                       pbrMetallicRoughness=gl.PbrMetallicRoughness(baseColorFactor=[r, g, b, 1.0],
                                                                  metallicFactor=0.0, roughnessFactor=0.9))


def _add_atlases(document: gl.GLTF2, blob: bytearray, images: list[np.ndarray]) -> None:
    """The atlas images as PNGs in the buffer, a texture and a material for each (after the label ones)."""
    document.samplers.append(gl.Sampler(magFilter=gl.LINEAR, minFilter=gl.LINEAR_MIPMAP_LINEAR,
                                        wrapS=gl.CLAMP_TO_EDGE, wrapT=gl.CLAMP_TO_EDGE))
    for k, image in enumerate(images):
        view = _view(document, blob, np.frombuffer(encode_png(image), np.uint8), None)
        document.images.append(gl.Image(name=f"atlas_{k}", bufferView=view, mimeType="image/png"))
        document.textures.append(gl.Texture(sampler=0, source=len(document.images) - 1))
        document.materials.append(gl.Material(
            name=f"texture_{k}", doubleSided=False,
            pbrMetallicRoughness=gl.PbrMetallicRoughness(baseColorTexture=gl.TextureInfo(index=len(document.textures) - 1),
                                                        metallicFactor=0.0, roughnessFactor=0.9)))


def _add_mesh(document: gl.GLTF2, blob: bytearray, building: Building, part: Part, centre: np.ndarray,
              material: int) -> int:
    """The part's triangles with flat normals (and texture coordinates when textured) as one mesh;
    returns its index."""
    corners = building.vertices[part.triangles.ravel()] - centre
    positions = corners.astype(np.float32)
    normals = np.repeat(part.plane.normal[None].astype(np.float32), len(positions), axis=0)
    if np.dot(part.plane.normal, outward_normal(building, part)) < 0:
        normals = -normals
    indices = np.arange(len(positions), dtype=np.uint32)
    arrays = [(positions, gl.ARRAY_BUFFER, gl.VEC3, gl.FLOAT), (normals, gl.ARRAY_BUFFER, gl.VEC3, gl.FLOAT),
              (indices, gl.ELEMENT_ARRAY_BUFFER, gl.SCALAR, gl.UNSIGNED_INT)]
    if part.id in building.textures:
        arrays.append((building.uv(part, part.triangles.ravel()).astype(np.float32), gl.ARRAY_BUFFER, gl.VEC2,
                       gl.FLOAT))
    accessors = []
    for data, target, kind, component in arrays:
        accessor = gl.Accessor(bufferView=_view(document, blob, data, target), componentType=component,
                               count=len(data), type=kind)
        if data is positions:
            accessor.min, accessor.max = positions.min(axis=0).tolist(), positions.max(axis=0).tolist()
        accessors.append(len(document.accessors))
        document.accessors.append(accessor)
    attributes = gl.Attributes(POSITION=accessors[0], NORMAL=accessors[1],
                               TEXCOORD_0=accessors[3] if len(accessors) > 3 else None)
    document.meshes.append(gl.Mesh(name=part_name(part), primitives=[gl.Primitive(
        attributes=attributes, indices=accessors[2], material=material)]))
    return len(document.meshes) - 1


def _view(document: gl.GLTF2, blob: bytearray, data: np.ndarray, target: int | None) -> int:
    while len(blob) % 4:
        blob.append(0)
    document.bufferViews.append(gl.BufferView(buffer=0, byteOffset=len(blob), byteLength=data.nbytes, target=target))
    blob.extend(data.tobytes())
    return len(document.bufferViews) - 1

