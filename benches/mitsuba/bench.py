#!/usr/bin/env python3
"""veach against Mitsuba 3 on the lecture's scene, side by side (issue 11, deliverable 1).

    bash benches/mitsuba/install.sh                  # once: mitsuba 3.9.1, numpy, libllvm19
    cargo build --release --bin veach
    python3 benches/mitsuba/bench.py [--runs 5] [--spp 64] [--width 320] [--height 240]
                                     [--threads 2] [--ref-spp 4096] [--mitsuba-ref-factor 4]
                                     [--rows mis,tess] [--out target/mitsuba-bench]
                                     [--check-only]

Rows (both scenes are written by make_scenes.py from assets/veach-mis/scene.toml):
* `mis`:  the lecture's layout, 4 analytic sphere lights, 12 triangles, GGX plates
          (veach-mis-ggx.toml / veach-mis-ggx.xml);
* `tess`: the same with 1280-triangle icosphere emitters (veach-mis-tess-ggx.toml / .xml).

What runs, all in this one process, on the same images (W × H, `--spp`, 1 light + 1 BSDF
sample, the power heuristic in both — Mitsuba's `direct` integrator uses the power heuristic
with β = 2 (src/integrators/direct.cpp: mis_weight squares both densities), so veach runs with
`--mis power`):
* veach: the release binary, `veach render SCENE --spp N --width W --height H --threads T
  --light-samples 1 --bsdf-samples 1 --mis power --seed S -o out.exr -q`, timed from process
  start to exit (scene load, BVH build and EXR write included). On the tess row also with
  `--triangle-sampling area`, the technique Mitsuba uses for mesh emitters (pick by area, then
  uniform on the triangle; veach's default samples each triangle's solid angle). On both rows
  also with `--emitter-splats off`: veach's default adds emitter splats (points on the emitters
  in view traced to the camera, README "Emitters seen directly"), work Mitsuba's `direct`
  does not do; this row shows what they cost per sample and what they buy in relMSE.
* Mitsuba 3.9.1, `llvm_ad_rgb`, Dr.Jit's pool at T threads, with the `independent` and the
  `ldsampler` sampler: the scene is loaded once per sampler, one warm-up render (the JIT
  compile; Dr.Jit caches the kernel, and the seed is not baked into it) is excluded, then
  each timed render is `mi.render(scene, seed=S)` up to the finished numpy image.
* The runs are interleaved: run k renders every configuration of every row once (seed 1 + k),
  then run k + 1 begins. `--runs` ≥ 5; the table shows medians.

Per configuration: M samples/s = W·H·spp / seconds; relMSE against the renderer's OWN converged
reference, mean over pixels and channels of (x − r)² / (r² + 0.01); efficiency 1/(relMSE · s).
References (cached in `--out`, keyed by the scene file's content, size and spp): veach at
`--ref-spp` as two halves (seeds 1000 and 1001, its default triangle sampling), Mitsuba with
the independent sampler at `--mitsuba-ref-factor` (4) × `--ref-spp` in passes of 256 spp
(seeds 1000 + k; even and odd passes are its halves). A reference's own noise adds to every relMSE measured against it; the
halves estimate it (E[(h1 − h2)²] = 4 Var(ref)) and it is subtracted: the table's relMSE is
the measured one minus that term (both are in results.json).

The twin check comes first: for each row, veach's reference against Mitsuba's (compare.py:
image mean within 1 %, 16 × 16-pixel block means within 3 %; with the standard error and
z-score of each block's difference, from the halves, to tell noise from a real difference). A
row whose twins disagree is flagged in the table: its ratios do not count.

Writes `--out`/results.json and `--out`/table.md; prints the table and `uptime`.
"""

import argparse
import hashlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import compare  # noqa: E402
import mitsuba_env  # noqa: E402

HERE = mitsuba_env.HERE
ROOT = mitsuba_env.ROOT

ROWS = {
    "mis": ("the lecture's layout, 4 analytic sphere lights, 12 triangles",
            "veach-mis-ggx.toml", "veach-mis-ggx.xml"),
    "tess": ("the same layout with 1280-triangle icosphere emitters",
             "veach-mis-tess-ggx.toml", "veach-mis-tess-ggx.xml"),
}
MITSUBA_REF_PASS = 256


def digest(*paths, extra=""):
    h = hashlib.sha256(extra.encode())
    for p in paths:
        with open(p, "rb") as f:
            h.update(f.read())
    return h.hexdigest()[:16]


def uptime():
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    except OSError:
        return "uptime unavailable"


class Veach:
    def __init__(self, binary, args):
        self.binary = binary
        self.args = args

    def cmd(self, scene, spp, seed, out, extra=()):
        a = self.args
        return [self.binary, "render", scene, "--spp", str(spp), "--width", str(a.width),
                "--height", str(a.height), "--threads", str(a.threads), "--light-samples", "1",
                "--bsdf-samples", "1", "--mis", "power", "--seed", str(seed), "-o", out,
                "-q", *extra]

    def render(self, scene, spp, seed, out, extra=()):
        t0 = time.perf_counter()
        r = subprocess.run(self.cmd(scene, spp, seed, out, extra), capture_output=True, text=True)
        dt = time.perf_counter() - t0
        if r.returncode != 0:
            raise RuntimeError(f"veach failed ({r.returncode}): {r.stderr.strip()}")
        return dt


def ref_noise(h1, h2):
    """The relMSE that a reference's own noise adds: the reference is (h1 + h2)/2 of two
    independent halves, so E[(h1 − h2)²] = 4 Var(ref) and the term is mean((h1 − h2)²/4 /
    (r² + 0.01)) with r the reference."""
    r = 0.5 * (h1 + h2)
    return float(np.mean((h1 - h2) ** 2 / 4.0 / (r * r + 0.01)))


def mitsuba_ref(mi, xml, args, spp_total, path):
    """Mitsuba's converged image: independent sampler, passes of MITSUBA_REF_PASS spp (seeds
    1000 + k); the even and the odd passes are the two halves."""
    n = max(2, spp_total // MITSUBA_REF_PASS)
    n += n % 2
    scene = mi.load_file(xml, spp=MITSUBA_REF_PASS, width=args.width, height=args.height,
                         sampler="independent")
    halves = [None, None]
    for k in range(n):
        img = np.array(mi.render(scene, seed=1000 + k), dtype=np.float64)
        h = k % 2
        halves[h] = img if halves[h] is None else halves[h] + img
    h1, h2 = (x / (n // 2) for x in halves)
    for x, suffix in ((h1, ".half1.exr"), (h2, ".half2.exr")):
        mi.Bitmap(x.astype(np.float32)).write(path + suffix)
    mi.Bitmap((0.5 * (h1 + h2)).astype(np.float32)).write(path)


def veach_ref(veach, toml, spp_total, path):
    """veach's converged image: two halves of spp_total/2 (seeds 1000, 1001), averaged."""
    half = max(1, spp_total // 2)
    for seed, suffix in ((1000, ".half1.exr"), (1001, ".half2.exr")):
        t = veach.render(toml, half, seed, path + suffix)
        print(f"    half ({half} spp, seed {seed}): {t:.1f} s", flush=True)
    h1, h2 = compare.read_exr(path + ".half1.exr"), compare.read_exr(path + ".half2.exr")
    return h1, h2


def references(mi, veach, args, rows):
    """Per row: (veach ref, Mitsuba ref, veach ref noise, Mitsuba ref noise), cached in
    args.out (file names carry a digest of the scene file, the size and the spp)."""
    os.makedirs(args.out, exist_ok=True)
    refs = {}
    for key in rows:
        _, toml, xml = ROWS[key]
        toml_p, xml_p = os.path.join(HERE, toml), os.path.join(HERE, xml)
        size = f"{args.width}x{args.height}"
        vspp, mspp = args.ref_spp, args.mitsuba_ref_factor * args.ref_spp
        vkey = digest(toml_p, extra=f"veach {size} {vspp} power seeds1000,1001")
        mkey = digest(xml_p, extra=f"mitsuba {size} {mspp} independent pass{MITSUBA_REF_PASS}")
        vpath = os.path.join(args.out, f"ref-veach-{key}-{size}-{vspp}spp-{vkey}.exr")
        mpath = os.path.join(args.out, f"ref-mitsuba-{key}-{size}-{mspp}spp-{mkey}.exr")
        if not os.path.exists(vpath + ".half2.exr"):
            print(f"[{key}] veach reference, {vspp} spp ...", flush=True)
            veach_ref(veach, toml_p, vspp, vpath)
        if not os.path.exists(mpath):
            print(f"[{key}] Mitsuba reference, {mspp} spp ...", flush=True)
            t0 = time.perf_counter()
            mitsuba_ref(mi, xml_p, args, mspp, mpath)
            print(f"[{key}]   {time.perf_counter() - t0:.1f} s", flush=True)
        vh = [compare.read_exr(vpath + s) for s in (".half1.exr", ".half2.exr")]
        mh = [compare.read_exr(mpath + s) for s in (".half1.exr", ".half2.exr")]
        refs[key] = (0.5 * (vh[0] + vh[1]), 0.5 * (mh[0] + mh[1]),
                     ref_noise(*vh), ref_noise(*mh),
                     0.25 * (vh[0] - vh[1]) ** 2, 0.25 * (mh[0] - mh[1]) ** 2)
    return refs


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--spp", type=int, default=64)
    p.add_argument("--width", type=int, default=320)
    p.add_argument("--height", type=int, default=240)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--ref-spp", type=int, default=4096, help="veach's reference spp")
    p.add_argument("--mitsuba-ref-factor", type=int, default=4,
                   help="Mitsuba's reference spp = this x --ref-spp")
    p.add_argument("--rows", default="mis,tess")
    p.add_argument("--out", default=os.path.join(ROOT, "target", "mitsuba-bench"))
    p.add_argument("--veach", default=os.path.join(ROOT, "target", "release", "veach"))
    p.add_argument("--check-only", action="store_true",
                   help="only the references and the twin check")
    args = p.parse_args()
    rows = mitsuba_env.rows_and_binary(args.rows, ROWS, args.veach)

    mi, dr = mitsuba_env.load("llvm_ad_rgb", threads=args.threads)
    veach = Veach(args.veach, args)
    print(f"load before: {uptime()}", flush=True)

    refs = references(mi, veach, args, rows)
    twin = {}
    for key in rows:
        v, m, vn, mn, vvar, mvar = refs[key]
        res = compare.compare(v, m, var_a=vvar, var_b=mvar)
        res["ref_noise_veach"], res["ref_noise_mitsuba"] = vn, mn
        twin[key] = res
        print(f"[{key}] twin check, {args.width}x{args.height}, veach {args.ref_spp} spp vs "
              f"Mitsuba {args.mitsuba_ref_factor * args.ref_spp} spp:\n"
              + compare.report(res, "veach", "Mitsuba").split("\n", 1)[1]
              + f"\n  the references' own noise (relMSE): veach {vn:.2e}, Mitsuba {mn:.2e}",
              flush=True)
    with open(os.path.join(args.out, f"twin-{args.width}x{args.height}-{args.ref_spp}.json"),
              "w") as f:
        json.dump(twin, f, indent=1)
    if args.check_only:
        return

    # configurations: (row, name, renderer, payload)
    configs = []
    mitsuba_scenes = {}
    for key in rows:
        _, toml, xml = ROWS[key]
        configs.append((key, "veach", "veach", ()))
        # Mitsuba's `direct` has no emitter splats: this row is veach doing Mitsuba's work per
        # sample, so the splats' cost (and their gain in relMSE) is measured, not assumed.
        configs.append((key, "veach --emitter-splats off", "veach", ("--emitter-splats", "off")))
        if key == "tess":
            configs.append((key, "veach --triangle-sampling area", "veach",
                            ("--triangle-sampling", "area")))
        for sampler in ("independent", "ldsampler"):
            s = mi.load_file(os.path.join(HERE, xml), spp=args.spp, width=args.width,
                             height=args.height, sampler=sampler)
            t0 = time.perf_counter()
            np.array(mi.render(s, seed=0))  # warm-up: JIT compile, excluded
            print(f"[{key}] Mitsuba {sampler}: warm-up render {time.perf_counter() - t0:.1f} s",
                  flush=True)
            mitsuba_scenes[(key, sampler)] = s
            configs.append((key, f"Mitsuba {sampler}", "mitsuba", sampler))

    samples = args.width * args.height * args.spp
    results = {c[:2]: [] for c in configs}
    with tempfile.TemporaryDirectory() as tmp:
        for run in range(args.runs):
            seed = 1 + run
            for key, name, kind, payload in configs:
                _, toml, _ = ROWS[key]
                if kind == "veach":
                    out = os.path.join(tmp, "veach.exr")
                    dt = veach.render(os.path.join(HERE, toml), args.spp, seed, out, payload)
                    img = compare.read_exr(out)
                    ref, noise = refs[key][0], refs[key][2]
                else:
                    s = mitsuba_scenes[(key, payload)]
                    t0 = time.perf_counter()
                    img = np.array(mi.render(s, seed=seed), dtype=np.float64)
                    dt = time.perf_counter() - t0
                    ref, noise = refs[key][1], refs[key][3]
                raw = compare.rel_mse(img, ref)
                e = raw - noise
                results[(key, name)].append((dt, e, raw))
                print(f"run {run + 1}/{args.runs} [{key}] {name}: {dt:.3f} s, "
                      f"{samples / dt / 1e6:.2f} M samples/s, relMSE {e:.4g} "
                      f"(raw {raw:.4g})", flush=True)

    load_after = uptime()
    table = summarise(args, rows, configs, results, twin, samples)
    print()
    print(table)
    print(f"\nload after: {load_after}")
    with open(os.path.join(args.out, "table.md"), "w") as f:
        f.write(table + f"\n\nload after: {load_after}\n")
    with open(os.path.join(args.out, "results.json"), "w") as f:
        json.dump({
            "args": vars(args),
            "twin": {k: {kk: vv for kk, vv in v.items() if kk != "worst_blocks"}
                     for k, v in twin.items()},
            "runs": {f"{k[0]}/{k[1]}": v for k, v in results.items()},
            "load_after": load_after,
        }, f, indent=1)


def summarise(args, rows, configs, results, twin, samples):
    med = {}
    for (key, name), runs in results.items():
        s = statistics.median(r[0] for r in runs)
        e = statistics.median(r[1] for r in runs)
        eff = statistics.median(1.0 / (r[1] * r[0]) for r in runs)
        med[(key, name)] = (samples / s / 1e6, e, eff, s)
    lines = [
        f"{args.width}x{args.height}, {args.spp} spp, 1 light + 1 BSDF sample, power heuristic, "
        f"{args.threads} threads; medians of {args.runs} interleaved runs; relMSE against each "
        f"renderer's own reference (veach {args.ref_spp} spp, Mitsuba {args.mitsuba_ref_factor * args.ref_spp} spp), "
        "minus that reference's own noise (estimated from its two halves)",
        "",
        "| scene | renderer | M samples/s | relMSE | efficiency 1/(relMSE·s) | veach / this: samples/s | veach / this: efficiency |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for key in rows:
        desc = ROWS[key][0]
        t = twin[key]
        flag = "" if t["ok"] else " (TWIN CHECK FAILED: ratios do not count)"
        vs = med[(key, "veach")]
        for k, name in [c[:2] for c in configs if c[0] == key]:
            m = med[(k, name)]
            ratio_s = f"{vs[0] / m[0]:.2f}" if name.startswith("Mitsuba") else ""
            ratio_e = f"{vs[2] / m[2]:.2f}" if name.startswith("Mitsuba") else ""
            lines.append(f"| {desc}{flag} | {name} | {m[0]:.2f} | {m[1]:.4g} | {m[2]:.4g} | "
                         f"{ratio_s} | {ratio_e} |")
    lines.append("")
    for key in rows:
        t = twin[key]
        lines.append(f"twin check [{key}]: image mean {100 * t['mean_rel']:+.3f} %, max 16x16 block "
                     f"{100 * t['max_block_rel']:.3f} % ({'ok' if t['ok'] else 'FAIL'})")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
