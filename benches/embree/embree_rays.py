#!/usr/bin/env python3
"""Embree 4 on workload (a) of benches/throughput.rs, on one thread, next to veach.

    python3 benches/embree/embree_rays.py [DIR]      # DIR defaults to target/veach-bench

Reads what `cargo bench --bench throughput` exported to DIR (little-endian, no header):

* sphere_triangles.f32   per triangle 9 f32: v0.xyz v1.xyz v2.xyz
* rays_closest.f32, rays_shadow.f32, rays_bounce.f32
                         per ray 7 f32: origin.xyz dir.xyz t_max (+inf = unbounded)
* veach_closest.hit, veach_bounce.hit
                         per ray: t (f32, +inf on a miss), triangle index (i32, -1 on a miss)
* veach_shadow.u8        per shadow ray: 1 if veach found it occluded
* veach_results.txt      veach's explicit numbers, `key value` per line

and times Embree through the `embreex` wheel (pip install embreex; Embree 4.x with TBB).
`EmbreeScene.run(origins, dirs, dists, query)` is a Cython loop that calls `rtcIntersect1`
(query 'INTERSECT': writes primID per ray) or `rtcOccluded1` (query 'OCCLUDED') once per ray, on
the calling thread, with tnear = 0 and tfar = dists (default 1e37); that batched call is what is
timed (best of 3), so the Python cost is one call per batch plus the loop's per-ray numpy
indexing. That per-ray wrapper overhead is measured separately on rays that miss the scene's
root box at once (origins at (1e6, 1e6, 1e6), direction +x) and reported; "net" rates subtract
it. The scene is EmbreeScene() (default flags, not RTC_SCENE_FLAG_ROBUST; build quality
default = medium), one TriangleMesh of the triangles as given, so primID is the triangle index.
The build (rtcCommitScene, done on the first run call) uses Embree's TBB threads (all cores);
traversal runs on this thread only (the process CPU time is checked against this thread's).

Exit status: 0 on success, 3 (with a one-line message) when numpy or embreex is missing, 1 on
errors. Writes DIR/embree_results.txt (`key value` lines).
"""

import os
import sys
import time

RUNS = 3


def skip(msg):
    print(msg)
    sys.exit(3)


try:
    import numpy as np
except ImportError:
    skip("numpy is not installed (pip install embreex brings it)")
try:
    from embreex import mesh_construction, rtcore_scene
except ImportError as e:
    skip(f"embreex is not installed ({e}); pip install embreex")


def embree_version():
    try:
        from importlib.metadata import version

        return "embreex " + version("embreex")
    except Exception:
        return "embreex (version unknown)"


def read_rays(path):
    a = np.fromfile(path, dtype="<f4").reshape(-1, 7)
    return (
        np.ascontiguousarray(a[:, 0:3]),
        np.ascontiguousarray(a[:, 3:6]),
        np.ascontiguousarray(a[:, 6]),
    )


def read_hits(path):
    a = np.fromfile(path, dtype=[("t", "<f4"), ("prim", "<i4")])
    return a["t"], a["prim"]


def read_kv(path):
    kv = {}
    try:
        with open(path) as f:
            for line in f:
                parts = line.split()
                if len(parts) == 2:
                    kv[parts[0]] = float(parts[1])
    except OSError:
        pass
    return kv


class Timing:
    """Best wall time and best on-CPU time of this thread (s) over RUNS runs, the ratio of the
    whole process's CPU time to this thread's in the best run (1.00 = no other thread worked),
    and the last result."""

    def __init__(self, fn):
        self.wall, self.cpu, self.procs, self.out = float("inf"), float("inf"), 0.0, None
        for _ in range(RUNS):
            p0, c0, t0 = time.process_time(), time.thread_time(), time.perf_counter()
            self.out = fn()
            t1, c1, p1 = time.perf_counter(), time.thread_time(), time.process_time()
            self.cpu = min(self.cpu, c1 - c0)
            if t1 - t0 < self.wall:
                self.wall = t1 - t0
                self.procs = (p1 - p0) / max(c1 - c0, 1e-12)


def loadavg():
    try:
        with open("/proc/loadavg") as f:
            return " ".join(f.read().split()[:3])
    except OSError:
        return "n/a"


def main():
    d = sys.argv[1] if len(sys.argv) > 1 else os.path.join("target", "veach-bench")
    p = lambda name: os.path.join(d, name)
    if not os.path.exists(p("sphere_triangles.f32")):
        print(f"{p('sphere_triangles.f32')} is missing: run `cargo bench --bench throughput` first")
        return 1
    tris = np.fromfile(p("sphere_triangles.f32"), dtype="<f4").reshape(-1, 3, 3)
    veach = read_kv(p("veach_results.txt"))
    out = {}
    lines = [f"{embree_version()}, numpy {np.__version__}, {len(tris)} triangles (loadavg {loadavg()})"]

    # Build: mesh upload + rtcCommitScene (lazy, on the first run call).
    t0 = time.perf_counter()
    scene = rtcore_scene.EmbreeScene()
    mesh_construction.TriangleMesh(scene, tris)
    scene.run(np.zeros((1, 3), np.float32), np.ones((1, 3), np.float32))
    build = time.perf_counter() - t0
    out["embree_build_s"] = build
    lines.append(f"build (TriangleMesh + rtcCommitScene, TBB all cores): {build:.3f} s")

    # Per-ray overhead of the Python/Cython loop: rays that miss the root box at once.
    n_over = 1_000_000
    o_far = np.full((n_over, 3), 1e6, np.float32)
    d_far = np.tile(np.array([[1.0, 0.0, 0.0]], np.float32), (n_over, 1))
    over_i = Timing(lambda: scene.run(o_far, d_far, query="INTERSECT"))
    t_far = np.full(n_over, 1e37, np.float32)
    over_o = Timing(lambda: scene.run(o_far, d_far, dists=t_far, query="OCCLUDED"))
    over_i_ns, over_o_ns = over_i.cpu / n_over * 1e9, over_o.cpu / n_over * 1e9
    out["embree_overhead_intersect_ns"] = over_i_ns
    out["embree_overhead_occluded_ns"] = over_o_ns
    lines.append(
        f"wrapper overhead (rays missing the root box), on-CPU: intersect {over_i_ns:.0f} ns/ray, "
        f"occluded {over_o_ns:.0f} ns/ray (wall {over_i.wall / n_over * 1e9:.0f}, "
        f"{over_o.wall / n_over * 1e9:.0f})"
    )

    rows = []

    def closest(name, rays_file, hits_file):
        o, dd, _ = read_rays(p(rays_file))
        n = len(o)
        load = loadavg()
        tm = Timing(lambda: scene.run(o, dd, query="INTERSECT"))
        prim = tm.out
        full = scene.run(o, dd, output=True)
        t_e, prim_e = full["tfar"], full["primID"]
        t_v, prim_v = read_hits(p(hits_file))
        hit_e, hit_v = prim_e >= 0, prim_v >= 0
        both = hit_e & hit_v
        same = both & (prim_e == prim_v)
        rel = np.abs(t_e[both] - t_v[both]) / np.maximum(np.abs(t_v[both]), 1e-30)
        raw, cpu = n / tm.wall / 1e6, n / tm.cpu / 1e6
        net = n / max(tm.cpu - n * over_i_ns * 1e-9, 1e-12) / 1e6
        out[f"embree_{name}_mrays"] = raw
        out[f"embree_{name}_cpu_mrays"] = cpu
        out[f"embree_{name}_net_mrays"] = net
        lines.append(
            f"{name}: rtcIntersect1 x {n}: {raw:.3f} Mrays/s ({tm.wall / n * 1e9:.0f} ns/ray), "
            f"on-CPU {cpu:.3f}, on-CPU net of wrapper overhead {net:.3f}; process/thread CPU "
            f"{tm.procs:.2f} (loadavg {load})"
        )
        lines.append(
            f"  agree: hits embree {hit_e.sum()} / veach {hit_v.sum()}; mean t embree "
            f"{t_e[hit_e].mean():.6f} / veach {t_v[hit_v].mean():.6f}; same triangle "
            f"{same.sum()}/{both.sum()}; max rel |dt| {rel.max() if len(rel) else 0:.2e}, "
            f"rays with rel |dt| > 1e-4: {(rel > 1e-4).sum()}"
        )
        rows.append((name, veach.get(f"sphere_{name}_mrays"), raw, veach.get(f"sphere_{name}_cpu_mrays"), cpu, net))
        return prim

    closest("closest", "rays_closest.f32", "veach_closest.hit")
    closest("bounce", "rays_bounce.f32", "veach_bounce.hit")

    o, dd, tmax = read_rays(p("rays_shadow.f32"))
    n = len(o)
    load = loadavg()
    tm = Timing(lambda: scene.run(o, dd, dists=tmax, query="OCCLUDED"))
    occ_e = tm.out >= 0
    occ_v = np.fromfile(p("veach_shadow.u8"), dtype=np.uint8).astype(bool)
    raw, cpu = n / tm.wall / 1e6, n / tm.cpu / 1e6
    net = n / max(tm.cpu - n * over_o_ns * 1e-9, 1e-12) / 1e6
    out["embree_shadow_mrays"] = raw
    out["embree_shadow_cpu_mrays"] = cpu
    out["embree_shadow_net_mrays"] = net
    lines.append(
        f"shadow (0.99 t_hit): rtcOccluded1 x {n}: {raw:.3f} Mrays/s ({tm.wall / n * 1e9:.0f} ns/ray), "
        f"on-CPU {cpu:.3f}, on-CPU net of wrapper overhead {net:.3f}; process/thread CPU "
        f"{tm.procs:.2f} (loadavg {load})"
    )
    lines.append(
        f"  agree: occluded embree {occ_e.sum()} / veach {occ_v.sum()}; "
        f"disagreeing rays {(occ_e != occ_v).sum()}"
    )
    rows.append(("shadow", veach.get("sphere_shadow_mrays"), raw, veach.get("sphere_shadow_cpu_mrays"), cpu, net))

    o, dd, _ = read_rays(p("rays_closest.f32"))
    load = loadavg()
    tm = Timing(lambda: scene.run(o, dd, query="OCCLUDED"))
    raw, cpu = len(o) / tm.wall / 1e6, len(o) / tm.cpu / 1e6
    net = len(o) / max(tm.cpu - len(o) * over_o_ns * 1e-9, 1e-12) / 1e6
    out["embree_occluded_inf_mrays"] = raw
    out["embree_occluded_inf_cpu_mrays"] = cpu
    out["embree_occluded_inf_net_mrays"] = net
    lines.append(
        f"occluded_inf: rtcOccluded1 x {len(o)}: {raw:.3f} Mrays/s, on-CPU {cpu:.3f}, net {net:.3f}; "
        f"{(tm.out >= 0).sum()} occluded (loadavg {load})"
    )
    rows.append(("occluded_inf", veach.get("sphere_occluded_inf_mrays"), raw, veach.get("sphere_occluded_inf_cpu_mrays"), cpu, net))

    lines.append("veach vs Embree, Mrays/s on one thread (ratio = veach / Embree):")
    lines.append(
        f"  {'workload':<13} {'wall: veach':>11} {'embree':>7} {'ratio':>6}  "
        f"{'on-CPU: veach':>13} {'embree':>7} {'ratio':>6}  {'embree net':>10} {'ratio':>6}"
    )
    fmt = lambda x: "n/a" if x is None else f"{x:.3f}"
    for name, v, e, vc, ec, en in rows:
        r = lambda a, b: "n/a" if a is None else f"{a / b:.3f}"
        lines.append(
            f"  {name:<13} {fmt(v):>11} {e:7.3f} {r(v, e):>6}  {fmt(vc):>13} {ec:7.3f} "
            f"{r(vc, ec):>6}  {en:10.3f} {r(vc, en):>6}"
        )
        if v is not None:
            out[f"ratio_{name}"] = v / e
        if vc is not None:
            out[f"ratio_{name}_cpu"] = vc / ec
            out[f"ratio_{name}_net"] = vc / en

    with open(p("embree_results.txt"), "w") as f:
        for k, v in out.items():
            f.write(f"{k} {v}\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
