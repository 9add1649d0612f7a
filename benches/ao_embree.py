"""Embree and kiln on exactly the same rays, interleaved: the peer for kiln's ray-throughput target.

`cargo run --release -p kiln-bake --example ao_bench -- --dump-rays DIR --rays-only` writes, per case, the
rays of every 16th texel of a 256-spp AO bake (DIR/<case>.rays: little-endian f32 ox oy oz dx dy dz tmax)
and the scene's triangles (DIR/<case>.tris: f32 x 9 per triangle); `ray_bench gen MESH DIR NAME` writes
AO-like (NAME_ao) and normal-bake-like (NAME_nbake) ray sets for any mesh. For every ray set in DIR this
script alternates, `--reps` times (the order flipped every other repetition): kiln
(`target/release/examples/ray_bench time`, one process per measurement, one thread) and Embree 4 through
embreex (tnear 0, one thread: embreex's run() is a serial loop), any-hit (`OCCLUDED`) and, with
`--closest`, closest hit (`output=1`). Throughput is Mrays per CPU-second of the tracing thread
(`time.thread_time()`; kiln: /proc/thread-self/schedstat); the table has medians, the agreement of the
answers (any: hit flags; closest: hit triangle ids), kiln / Embree, and build times (least wall ms of 3:
kiln's `Scene::new` on one thread, embreex's `TriangleMesh` + first query with TBB on every core).

    python3 -m venv .venv && .venv/bin/pip install embreex==4.4.0.post1 numpy
    cargo build --release -p kiln-bake --example ray_bench
    .venv/bin/python benches/ao_embree.py target/ao-bench/rays [--reps 5] [--closest] [--cases spot,monkey]
"""

import argparse
import json
import statistics
import subprocess
import time
from pathlib import Path

import numpy as np
from embreex import rtcore_scene as rtcs
from embreex.mesh_construction import TriangleMesh

KILN = Path(__file__).resolve().parent.parent / "target/release/examples/ray_bench"


def kiln_run(kiln: Path, folder: Path, case: str, query: str) -> dict:
    out = subprocess.run([str(kiln), "time", str(folder), case, query], check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def embree_scene(tris: np.ndarray):
    t0 = time.perf_counter()
    scene = rtcs.EmbreeScene()
    vertices = tris.reshape(-1, 3).astype(np.float32)
    faces = np.arange(len(vertices), dtype=np.int32).reshape(-1, 3)
    TriangleMesh(scene, vertices, faces)
    # The BVH is built at the first query.
    scene.run(np.zeros((1, 3), np.float32), np.ones((1, 3), np.float32), dists=np.ones(1, np.float32), query="OCCLUDED")
    return scene, (time.perf_counter() - t0) * 1e3


def embree_run(scene, rays: np.ndarray, query: str):
    origins = np.ascontiguousarray(rays[:, 0:3])
    dirs = np.ascontiguousarray(rays[:, 3:6])
    tmax = np.ascontiguousarray(rays[:, 6])
    t0 = time.thread_time()
    if query == "any":
        res = scene.run(origins, dirs, dists=tmax.copy(), query="OCCLUDED")
        seconds = time.thread_time() - t0
        answer = np.asarray(res) != -1
    else:
        res = scene.run(origins, dirs, dists=tmax.copy(), output=1)
        seconds = time.thread_time() - t0
        answer = np.asarray(res["primID"]).astype(np.int32)
    return len(rays) / seconds / 1e6, answer


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("folder", nargs="?", default="target/ao-bench/rays", type=Path)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--closest", action="store_true", help="also time closest-hit queries")
    ap.add_argument("--cases", help="comma-separated ray sets (default: every *.rays in the folder)")
    ap.add_argument("--kiln", type=Path, default=KILN, help="the ray_bench binary")
    args = ap.parse_args()
    cases = sorted(p.stem for p in args.folder.glob("*.rays"))
    if args.cases:
        cases = [c for c in cases if c in args.cases.split(",")]
    queries = ["any", "closest"] if args.closest else ["any"]
    print(
        "| ray set | triangles | rays | query | hit % | agreement | Embree (embreex) Mrays/CPU-s | kiln Mrays/CPU-s "
        "| **kiln / Embree** | kiln / Embree per rep (min–max) | build wall ms kiln (1 thread) / embreex (TBB) |"
    )
    print("|---|---:|---:|---|---:|---:|---:|---:|---:|---|---|")
    for case in cases:
        rays = np.fromfile(args.folder / f"{case}.rays", dtype="<f4").reshape(-1, 7)
        tris = np.fromfile(args.folder / f"{case}.tris", dtype="<f4").reshape(-1, 3, 3)
        builds_e = [embree_scene(tris) for _ in range(3)]
        scene, embree_build = builds_e[-1][0], min(b[1] for b in builds_e)
        for query in queries:
            kiln, embree, ratios, builds = [], [], [], []
            e_answer = None
            for rep in range(args.reps):
                if rep % 2 == 0:
                    k = kiln_run(args.kiln, args.folder, case, query)
                    e, e_answer = embree_run(scene, rays, query)
                else:
                    e, e_answer = embree_run(scene, rays, query)
                    k = kiln_run(args.kiln, args.folder, case, query)
                kiln.append(k["mrays"])
                embree.append(e)
                ratios.append(k["mrays"] / e)
                builds.append(k.get("build_wall_ms_min", k["build_ms"]))
            if query == "any":
                k_answer = np.fromfile(args.folder / f"{case}.any.kiln", dtype=np.uint8).astype(bool)
                hit = e_answer.mean()
            else:
                k_answer = np.fromfile(args.folder / f"{case}.closest.kiln", dtype="<i4")
                hit = (e_answer != -1).mean()
            agree = float(np.mean(k_answer == e_answer))
            km, em = statistics.median(kiln), statistics.median(embree)
            print(
                f"| {case} | {len(tris)} | {len(rays)} | {query} | {100 * hit:.2f} | {100 * agree:.4f}% | {em:.2f} | "
                f"{km:.2f} | **{km / em:.2f}** | {min(ratios):.2f}–{max(ratios):.2f} | "
                f"{statistics.median(builds):.1f} / {embree_build:.1f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
