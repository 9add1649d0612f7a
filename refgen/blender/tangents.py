"""Blender's MikkTSpace tangents on glbs kiln wrote: the reference of cli/tests/tangents_blender.rs.

usage: python tangents.py OUT.json NAME=FILE.glb [NAME=FILE.glb ...]   (Python with bpy 5.0.1)

Run through refgen/blender/tangents.sh, which bakes the glbs first. Each glb is imported with
Blender's glTF importer (its vertices keep the glb's indices, its corner normals are the glb's
NORMALs as custom normals), Mesh.calc_tangents runs on TEXCOORD_0, and every triangle corner's
tangent is written in the glb's frame (glTF Y up: glb (x, y, z) = Blender (x, z, -y)) with its
bitangent sign, in the glb's triangle order. Positions and UVs are written too, so the test can
tell a changed mesh (regenerate) from a changed tangent (a regression).
"""

import json
import struct
import sys

import bpy
import numpy as np


def read_glb(path):
    """Positions, UVs and triangles of a single-primitive glb, as kiln writes them."""
    data = open(path, "rb").read()
    json_len = struct.unpack("<I", data[12:16])[0]
    doc = json.loads(data[20:20 + json_len])
    binary = data[20 + json_len + 8:]

    def accessor(i):
        a = doc["accessors"][i]
        view = doc["bufferViews"][a["bufferView"]]
        width = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}[a["type"]]
        dtype = {5126: np.float32, 5125: np.uint32, 5123: np.uint16, 5121: np.uint8}[a["componentType"]]
        offset = view.get("byteOffset", 0) + a.get("byteOffset", 0)
        values = np.frombuffer(binary, dtype=dtype, count=a["count"] * width, offset=offset)
        return values.reshape(a["count"], width) if width > 1 else values

    primitives = doc["meshes"][0]["primitives"]
    assert len(doc["meshes"]) == 1 and len(primitives) == 1, f"{path}: one mesh, one primitive expected"
    attributes = primitives[0]["attributes"]
    positions = accessor(attributes["POSITION"])
    uvs = accessor(attributes["TEXCOORD_0"])
    triangles = accessor(primitives[0]["indices"]).reshape(-1, 3).astype(np.int64)
    return positions, uvs, triangles


def to_gltf(v):
    return [v[0], v[2], -v[1]]


def reference(path):
    positions, uvs, triangles = read_glb(path)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=path)
    meshes = [o for o in bpy.data.objects if o.type == "MESH"]
    assert len(meshes) == 1, f"{path}: one mesh object expected"
    me = meshes[0].data
    assert len(me.vertices) == len(positions), f"{path}: the importer changed the vertex count"
    for i, v in enumerate(me.vertices):
        assert np.abs(np.array(to_gltf(v.co)) - positions[i]).max() < 1e-6, f"{path}: vertex {i} moved"
    me.calc_tangents(uvmap=me.uv_layers[0].name)

    # Blender polygon -> glb triangle, by their vertex triples (duplicates in order).
    by_triple = {}
    for t, tri in enumerate(triangles):
        by_triple.setdefault(tuple(sorted(tri.tolist())), []).append(t)
    tangents = [None] * len(triangles)
    for poly in me.polygons:
        loops = [me.loops[li] for li in poly.loop_indices]
        candidates = by_triple.get(tuple(sorted(l.vertex_index for l in loops)), [])
        assert candidates, f"{path}: polygon {poly.index} is no glb triangle"
        t = candidates.pop(0)
        corner = {l.vertex_index: l for l in loops}
        tangents[t] = [
            [round(float(x), 7) for x in to_gltf(corner[v].tangent)] + [float(corner[v].bitangent_sign)]
            for v in triangles[t].tolist()
        ]
    return {
        "vertices": len(positions),
        "positions": [[round(float(x), 6) for x in p] for p in positions],
        "uvs": [[round(float(x), 6) for x in uv] for uv in uvs],
        "triangles": triangles.tolist(),
        # Per triangle, per corner: tangent xyz (glTF frame) and bitangent sign; null where the
        # importer dropped the triangle.
        "tangents": tangents,
    }


def main():
    out, cases = sys.argv[1], sys.argv[2:]
    result = {
        "generator": "refgen/blender/tangents.sh (refgen/blender/tangents.py)",
        "blender": bpy.app.version_string,
        "method": "glTF import, Mesh.calc_tangents(uvmap=TEXCOORD_0), per loop tangent and bitangent_sign",
        "meshes": {},
    }
    for case in cases:
        name, path = case.split("=", 1)
        result["meshes"][name] = reference(path)
        dropped = sum(t is None for t in result["meshes"][name]["tangents"])
        print(f"{name}: {len(result['meshes'][name]['triangles'])} triangles, {dropped} dropped by the importer")
    with open(out, "w") as f:
        json.dump(result, f, separators=(",", ":"))
        f.write("\n")


main()
