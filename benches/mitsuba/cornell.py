#!/usr/bin/env python3
"""The Cornell box against Mitsuba 3 (issue 14, deliverable 4).

    python3 benches/mitsuba/cornell.py reference [--spp 4096] [--size 128]
        Mitsuba's `path` integrator (max_depth -1: unbounded; Russian roulette from depth 5,
        Mitsuba's default), independent sampler, passes of 256 spp averaged, on cornell.xml
        → benches/mitsuba/cornell-mitsuba-ref.exr (the committed reference).
    python3 benches/mitsuba/cornell.py direct-check [--spp 2048] [--size 128]
        Verifies the twin itself (materials, emitter, camera, box filter) where veach can
        already render it: veach's direct lighting (`--mis power`, 1 + 1) on cornell.toml
        against Mitsuba's `direct` integrator (1 + 1, power heuristic) on cornell.xml, both at
        --spp (as two independent halves, whose difference gives each block's standard error
        and z-score), compared by compare.py (image mean within 1 %, 16 × 16 block means
        within 3 %).
    python3 benches/mitsuba/cornell.py check VEACH.exr
        compare.py of a veach render (e.g. of the path tracer:
        `veach render benches/mitsuba/cornell.toml --width 128 --height 128 --spp 1024
        --integrator path -o VEACH.exr`) against cornell-mitsuba-ref.exr.

The twin (make_scenes.py): every MTL material of CornellBox-Original has Ks = 0, which veach's
OBJ loader maps to Lambert with albedo Kd (crates/scene/src/obj_loader.rs: Ward only if Ks > 0),
so every Mitsuba material is a `diffuse` with reflectance Kd, wrapped in `twosided` because
veach's surfaces reflect on both sides; the light quad (Ke 17 12 4, one-sided, facing down as
its winding says) is an `area` emitter of radiance Ke on a diffuse Kd = 0.78 surface, as veach
has it. The groups are fan-triangulated as tobj (veach's OBJ parser) does. Camera: eye
(0, 1, 3.9) toward (0, 1, 0), +Y up, vertical fov 39.3°, square image (cornell.toml / .xml).
"""

import argparse
import os
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import compare  # noqa: E402
import mitsuba_env  # noqa: E402

HERE = mitsuba_env.HERE
ROOT = mitsuba_env.ROOT
XML = os.path.join(HERE, "cornell.xml")
TOML = os.path.join(HERE, "cornell.toml")
REF = os.path.join(HERE, "cornell-mitsuba-ref.exr")
OUT = os.path.join(ROOT, "target", "mitsuba-bench")
PASS = 256


def mitsuba_render(mi, size, spp, integrator=None, seed0=0):
    scene = mi.load_file(XML, spp=min(spp, PASS), width=size, height=size)
    n = max(1, spp // PASS)
    acc = None
    for k in range(n):
        img = np.array(mi.render(scene, integrator=integrator, seed=seed0 + k), dtype=np.float64)
        acc = img if acc is None else acc + img
    return acc / n


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("reference")
    r.add_argument("--spp", type=int, default=4096)
    r.add_argument("--size", type=int, default=128)
    r.add_argument("--threads", type=int, default=2)
    d = sub.add_parser("direct-check")
    d.add_argument("--spp", type=int, default=2048)
    d.add_argument("--size", type=int, default=128)
    d.add_argument("--threads", type=int, default=2)
    d.add_argument("--veach", default=os.path.join(ROOT, "target", "release", "veach"))
    c = sub.add_parser("check")
    c.add_argument("veach_exr")
    args = p.parse_args()

    if args.cmd == "check":
        res = compare.compare(compare.read_exr(args.veach_exr), compare.read_exr(REF))
        print(compare.report(res, args.veach_exr, "Mitsuba path reference"))
        sys.exit(0 if res["ok"] else 1)

    mi, dr = mitsuba_env.load("llvm_ad_rgb", threads=args.threads)
    if args.cmd == "reference":
        t0 = time.perf_counter()
        img = mitsuba_render(mi, args.size, args.spp, seed0=0)
        mi.Bitmap(img.astype(np.float32)).write(REF)
        print(f"wrote {REF}: Mitsuba {mi.__version__} path (max_depth -1), {args.size}x{args.size}, "
              f"{args.spp} spp, {time.perf_counter() - t0:.1f} s; image mean {img.mean():.6g}")
        return

    os.makedirs(OUT, exist_ok=True)
    # Each renderer renders two independent halves of --spp: their mean is compared, and their
    # difference estimates each pixel's variance, for the block z-scores.
    half = max(1, args.spp // 2)
    vh, mh = [], []
    for k, seed in enumerate((1, 2)):
        vpath = os.path.join(OUT, f"cornell-veach-direct-{args.size}-{half}spp-seed{seed}.exr")
        cmd = [args.veach, "render", TOML, "--width", str(args.size), "--height",
               str(args.size), "--spp", str(half), "--light-samples", "1", "--bsdf-samples", "1",
               "--mis", "power", "--threads", str(args.threads), "--seed", str(seed), "-o",
               vpath, "-q"]
        print(" ".join(os.path.relpath(x, ROOT) if x.startswith(ROOT) else x for x in cmd),
              flush=True)
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True)
        print(f"  veach: {time.perf_counter() - t0:.1f} s", flush=True)
        vh.append(compare.read_exr(vpath))
    direct = mi.load_dict({"type": "direct", "emitter_samples": 1, "bsdf_samples": 1})
    for k in range(2):
        t0 = time.perf_counter()
        img = mitsuba_render(mi, args.size, half, integrator=direct, seed0=1000 + 100 * k)
        mi.Bitmap(img.astype(np.float32)).write(
            os.path.join(OUT, f"cornell-mitsuba-direct-{args.size}-{half}spp-{k}.exr"))
        print(f"  Mitsuba direct, {half} spp: {time.perf_counter() - t0:.1f} s", flush=True)
        mh.append(img)
    v, m = 0.5 * (vh[0] + vh[1]), 0.5 * (mh[0] + mh[1])
    res = compare.compare(v, m, var_a=0.25 * (vh[0] - vh[1]) ** 2,
                          var_b=0.25 * (mh[0] - mh[1]) ** 2)
    print(compare.report(res, f"veach direct {args.spp} spp", f"Mitsuba direct {args.spp} spp"))
    sys.exit(0 if res["ok"] else 1)


if __name__ == "__main__":
    main()
