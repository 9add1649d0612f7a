"""Reference bakes on coarse low-poly meshes (issue 24): decimated fixture meshes and their Cycles bakes.

Run with the bpy 5.0.1 module (`/work/venv-bpy/bin/python refgen/blender/coarse_lows.py [--quick] [case ...]`):
for every case below it

1. imports the fixture OBJ (`../shared/fixtures/meshes/<mesh>.obj`, Blender's OBJ importer, its +90 deg X
   rotation applied to the vertices so the mesh's glTF coordinates are the OBJ's own) as the *high* mesh,
   shaded smooth (Blender's corner-angle-weighted vertex normals);
2. makes the *low* mesh: a copy with a Decimate modifier (COLLAPSE, `ratio`, triangulated) applied, shaded
   smooth or flat, Smart UV Project (66 deg, island margin 0.02), exported as `<case>_low.glb` (positions,
   normals, TEXCOORD_0, MikkTSpace tangents; identity node);
3. bakes at `SIZE`² with Cycles on the CPU (2 threads, adaptive sampling and denoising off, seed 0):
   - `<case>_ao_<S>spp.png`: AO of the low mesh alone on its own UVs (the high is hidden), AO distance
     0.2 x the low's bounding-box diagonal, S in `AO_SAMPLES`;
   - `<case>_ao_high_<S>spp.png` (smooth cases): selected-to-active AO, high -> low: per low texel the high
     surface point the normal-bake ray finds, AO there about the high's normal (the low is not rendered);
   - `<case>_normal.png`: selected-to-active tangent-space normal map, 1 sample (the texel sample point);
   selected-to-active rays use cage extrusion = max ray distance / 2 = 2.5% of the low's diagonal, i.e. a
   window of 2.5% of the diagonal each way;
   - masks: `<case>_mask_raster.png` (texel sample point inside a low UV triangle) and
     `<case>_mask_hit.png` (additionally the selected-to-active ray hit the high mesh).

It also bakes selected-to-active AO on the shared Blender pairs (`pairs/<name>_high.glb` -> `_low.glb`, the
cage windows of `../shared/reference/blender/README.md` section 2a) as `pair_<name>_ao_high_1024spp.png`
with its masks.

Encoding (as the shared references, README "Conventions"): PNG row 0 = top = v_glb 0; values are
round(clamp(x, 0, 1) * 65535) of Blender's float bake buffer (Non-Color float image), 16-bit gray (AO) or
RGB (normals); masks 8-bit, 255 = in mask. Every bake uses margin 0 onto an image of alpha 0 without
clearing, so a texel's alpha says whether Cycles baked it: that is the mask. `index.json` records every
setting, mesh facts, Cycles seconds and the sha256 of each file.
"""

import bpy
import bmesh
import hashlib
import json
import os
import struct
import sys
import time
import zlib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
SHARED = os.environ.get("KILN_SHARED_DIR", os.path.join(REPO, "..", "shared"))
OUT = os.path.join(REPO, "fixtures", "coarse")

SIZE = 256
AO_SAMPLES = (1024, 256)
AO_HIGH_SAMPLES = 1024
AO_DISTANCE_FRACTION = 0.2
WINDOW_FRACTION = 0.025
THREADS = 2

# name: (fixture mesh, decimate ratio, shading)
CASES = {
    "spot_r10_smooth": ("spot", 0.10, "smooth"),
    "spot_r10_flat": ("spot", 0.10, "flat"),
    "bunny_r02_smooth": ("stanford-bunny", 0.02, "smooth"),
    "rocker_r05_smooth": ("rocker-arm", 0.05, "smooth"),
    "fandisk_r08_smooth": ("fandisk", 0.08, "smooth"),
    "cow_r10_flat": ("cow", 0.10, "flat"),
}

# Blender pairs for selected-to-active AO: (high glb, low glb, cage extrusion, max ray distance, AO distance).
PAIRS = {
    "monkey": ("monkey_high", "monkey_low", 0.05, 0.15, 1.0),
    "roundbox_smooth": ("roundbox_high", "roundbox_low_smooth", 0.05, 0.5, 1.0),
}


def write_png(path, pixels, bits):
    """pixels: (H, W) or (H, W, C) array of integer codes, row 0 = top."""
    a = np.asarray(pixels)
    if a.ndim == 2:
        a = a[:, :, None]
    h, w, c = a.shape
    color = {1: 0, 3: 2, 4: 6}[c]
    dtype = ">u2" if bits == 16 else "u1"
    raw = b"".join(b"\x00" + a[y].astype(dtype).tobytes() for y in range(h))

    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, bits, color, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    with open(path, "wb") as f:
        f.write(png)


def reset():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.use_adaptive_sampling = False
    scene.cycles.use_denoising = False
    scene.cycles.seed = 0
    scene.cycles.max_bounces = 0
    scene.render.threads_mode = "FIXED"
    scene.render.threads = THREADS
    if scene.world is None:
        scene.world = bpy.data.worlds.new("World")
    return scene


def select_only(objs, active):
    bpy.ops.object.select_all(action="DESELECT")
    for o in objs:
        o.select_set(True)
    bpy.context.view_layer.objects.active = active


def diagonal(obj):
    co = np.array([v.co for v in obj.data.vertices])
    m = np.array(obj.matrix_world)
    w = co @ m[:3, :3].T + m[:3, 3]
    return float(np.linalg.norm(w.max(0) - w.min(0)))


def import_obj(mesh_name):
    bpy.ops.wm.obj_import(filepath=os.path.join(SHARED, "fixtures", "meshes", mesh_name + ".obj"))
    obj = bpy.context.selected_objects[0]
    select_only([obj], obj)
    bpy.ops.object.transform_apply(location=True, rotation=True, scale=True)
    return obj


def shade(obj, mode):
    select_only([obj], obj)
    if mode == "smooth":
        bpy.ops.object.shade_smooth()
    else:
        bpy.ops.object.shade_flat()


def make_low(high, ratio, mode):
    select_only([high], high)
    bpy.ops.object.duplicate()
    low = bpy.context.active_object
    low.name = "low"
    # Drop the copied UV layers: the low gets its own unwrap.
    while low.data.uv_layers:
        low.data.uv_layers.remove(low.data.uv_layers[0])
    mod = low.modifiers.new("decimate", "DECIMATE")
    mod.decimate_type = "COLLAPSE"
    mod.ratio = ratio
    mod.use_collapse_triangulate = True
    bpy.ops.object.modifier_apply(modifier=mod.name)
    bm = bmesh.new()
    bm.from_mesh(low.data)
    bmesh.ops.triangulate(bm, faces=bm.faces[:], quad_method="FIXED", ngon_method="BEAUTY")
    bm.to_mesh(low.data)
    bm.free()
    low.data.uv_layers.new(name="UVMap")
    shade(low, mode)
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action="SELECT")
    bpy.ops.uv.smart_project(angle_limit=np.radians(66.0), island_margin=0.02, margin_method="SCALED")
    bpy.ops.object.mode_set(mode="OBJECT")
    return low


def export_glb(obj, path):
    select_only([obj], obj)
    bpy.ops.export_scene.gltf(
        filepath=path,
        export_format="GLB",
        use_selection=True,
        export_yup=True,
        export_texcoords=True,
        export_normals=True,
        export_tangents=True,
        export_materials="NONE",
        export_apply=True,
        export_attributes=False,
        export_extras=False,
        export_animations=False,
        export_skins=False,
        export_morph=False,
    )


def bake_image(low, name):
    img = bpy.data.images.new(name, SIZE, SIZE, alpha=True, float_buffer=True, is_data=True)
    img.colorspace_settings.name = "Non-Color"
    img.pixels.foreach_set(np.zeros(SIZE * SIZE * 4, dtype=np.float32))
    mat = low.data.materials[0] if low.data.materials else None
    if mat is None:
        mat = bpy.data.materials.new("bake")
        mat.use_nodes = True
        low.data.materials.append(mat)
    nodes = mat.node_tree.nodes
    for n in [n for n in nodes if n.type == "TEX_IMAGE"]:
        nodes.remove(n)
    node = nodes.new("ShaderNodeTexImage")
    node.image = img
    nodes.active = node
    node.select = True
    return img


def pixels(img):
    a = np.empty(SIZE * SIZE * 4, dtype=np.float32)
    img.pixels.foreach_get(a)
    return a.reshape(SIZE, SIZE, 4)[::-1]  # row 0 = top


def bake(scene, low, high, kind, samples, selected_to_active, window=None):
    """Bakes `kind` ('AO' or 'NORMAL') into a fresh image; returns (RGBA rows top first, seconds)."""
    scene.cycles.samples = samples
    img = bake_image(low, f"{kind}_{samples}_{selected_to_active}")
    b = scene.render.bake
    b.margin = 0
    b.use_clear = False
    b.use_selected_to_active = selected_to_active
    b.use_cage = False
    if selected_to_active:
        b.cage_extrusion, b.max_ray_distance = window
        high.hide_render = False
        select_only([high, low], low)
    else:
        high.hide_render = True
        select_only([low], low)
    kw = dict(type=kind, margin=0, use_clear=False, target="IMAGE_TEXTURES")
    if kind == "NORMAL":
        kw.update(normal_space="TANGENT", normal_r="POS_X", normal_g="POS_Y", normal_b="POS_Z")
    t0 = time.perf_counter()
    bpy.ops.object.bake(use_selected_to_active=selected_to_active, **kw)
    seconds = time.perf_counter() - t0
    high.hide_render = False
    return pixels(img), seconds


def save_gray16(path, rgba):
    write_png(path, np.round(np.clip(rgba[:, :, 0], 0, 1) * 65535), 16)


def save_rgb16(path, rgba):
    write_png(path, np.round(np.clip(rgba[:, :, :3], 0, 1) * 65535), 16)


def save_mask(path, rgba):
    write_png(path, np.where(rgba[:, :, 3] > 0.5, 255, 0), 8)


def mesh_facts(obj):
    me = obj.data
    return {"vertices": len(me.vertices), "triangles": len(me.polygons), "diagonal": diagonal(obj)}


def run_case(name, quick):
    mesh_name, ratio, mode = CASES[name]
    scene = reset()
    high = import_obj(mesh_name)
    high.name = "high"
    shade(high, "smooth")
    low = make_low(high, ratio, mode)
    export_glb(low, os.path.join(OUT, f"{name}_low.glb"))
    d = diagonal(low)
    window = (WINDOW_FRACTION * d, 2 * WINDOW_FRACTION * d)
    scene.world.light_settings.distance = AO_DISTANCE_FRACTION * d
    facts = {
        "mesh": mesh_name, "ratio": ratio, "shading": mode, "high": mesh_facts(high), "low": mesh_facts(low),
        "ao_distance": AO_DISTANCE_FRACTION * d, "cage_extrusion": window[0], "max_ray_distance": window[1],
        "seconds": {},
    }
    scale = 16 if quick else 1
    normal, s = bake(scene, low, high, "NORMAL", 1, True, window)
    facts["seconds"]["normal_1spp"] = s
    save_rgb16(os.path.join(OUT, f"{name}_normal.png"), normal)
    save_mask(os.path.join(OUT, f"{name}_mask_hit.png"), normal)
    for samples in AO_SAMPLES:
        ao, s = bake(scene, low, high, "AO", samples // scale, False)
        facts["seconds"][f"ao_{samples}spp"] = s
        save_gray16(os.path.join(OUT, f"{name}_ao_{samples}spp.png"), ao)
    save_mask(os.path.join(OUT, f"{name}_mask_raster.png"), ao)
    if mode == "smooth":
        ao, s = bake(scene, low, high, "AO", AO_HIGH_SAMPLES // scale, True, window)
        facts["seconds"][f"ao_high_{AO_HIGH_SAMPLES}spp"] = s
        save_gray16(os.path.join(OUT, f"{name}_ao_high_{AO_HIGH_SAMPLES}spp.png"), ao)
    facts["raster_texels"] = int((pixels_alpha(OUT, name, "raster")).sum())
    facts["hit_texels"] = int((pixels_alpha(OUT, name, "hit")).sum())
    return facts


def pixels_alpha(out, name, kind):
    # Re-read what was written (a tiny PNG reader for our own 8-bit gray masks).
    with open(os.path.join(out, f"{name}_mask_{kind}.png"), "rb") as f:
        data = f.read()
    idat = b"".join(data[i + 8:i + 8 + struct.unpack(">I", data[i:i + 4])[0]]
                    for i in _chunks(data) if data[i + 4:i + 8] == b"IDAT")
    raw = zlib.decompress(idat)
    rows = np.frombuffer(raw, dtype=np.uint8).reshape(SIZE, SIZE + 1)
    assert (rows[:, 0] == 0).all()
    return rows[:, 1:] > 127


def _chunks(data):
    i = 8
    while i < len(data):
        yield i
        i += 12 + struct.unpack(">I", data[i:i + 4])[0]


def import_glb(path):
    bpy.ops.import_scene.gltf(filepath=path)
    obj = bpy.context.selected_objects[0]
    return obj


def run_pair(name, quick):
    high_name, low_name, extrusion, max_dist, ao_distance = PAIRS[name]
    scene = reset()
    pairs = os.path.join(SHARED, "reference", "blender", "pairs")
    high = import_glb(os.path.join(pairs, f"{high_name}.glb"))
    low = import_glb(os.path.join(pairs, f"{low_name}.glb"))
    scene.world.light_settings.distance = ao_distance
    scale = 16 if quick else 1
    ao, s = bake(scene, low, high, "AO", AO_HIGH_SAMPLES // scale, True, (extrusion, max_dist))
    save_gray16(os.path.join(OUT, f"pair_{name}_ao_high_{AO_HIGH_SAMPLES}spp.png"), ao)
    save_mask(os.path.join(OUT, f"pair_{name}_mask_hit.png"), ao)
    return {"high": f"pairs/{high_name}.glb", "low": f"pairs/{low_name}.glb", "cage_extrusion": extrusion, "max_ray_distance": max_dist,
            "ao_distance": ao_distance, "seconds": {f"ao_high_{AO_HIGH_SAMPLES}spp": s},
            "hit_texels": int(pixels_alpha(OUT, f"pair_{name}", "hit").sum())}


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    quick = "--quick" in sys.argv
    os.makedirs(OUT, exist_ok=True)
    index_path = os.path.join(OUT, "index.json")
    index = json.load(open(index_path)) if os.path.exists(index_path) else {"cases": {}, "pairs": {}}
    names = args or list(CASES) + [f"pair:{p}" for p in PAIRS]
    for name in names:
        t0 = time.perf_counter()
        if name.startswith("pair:"):
            index["pairs"][name[5:]] = run_pair(name[5:], quick)
        else:
            index["cases"][name] = run_case(name, quick)
        print(f"{name}: {time.perf_counter() - t0:.1f} s", flush=True)
    index["settings"] = {
        "blender": bpy.app.version_string, "size": SIZE, "ao_samples": list(AO_SAMPLES),
        "ao_high_samples": AO_HIGH_SAMPLES, "ao_distance_fraction": AO_DISTANCE_FRACTION,
        "window_fraction": WINDOW_FRACTION, "threads": THREADS, "quick": quick,
        "texel_sample_point": "glb UV ((col + 0.501)/W, (row + 0.498)/H), row 0 = top",
    }
    index["sha256"] = {
        f: hashlib.sha256(open(os.path.join(OUT, f), "rb").read()).hexdigest()
        for f in sorted(os.listdir(OUT)) if f != "index.json"
    }
    with open(index_path, "w") as f:
        json.dump(index, f, indent=1, sort_keys=True)


if __name__ == "__main__":
    main()
