#!/usr/bin/env python3
"""Low-discrepancy samplers of veach and Mitsuba 3 on the same plates (issue 12).

    bash benches/mitsuba/install.sh            # once
    cargo build --release --bin veach
    python3 benches/mitsuba/samplers.py [--rows ward,ggx] [--width 320] [--height 180]
                                        [--spp 64] [--seeds 8] [--ref-spp 4096]
                                        [--mitsuba-ref-spp 16384] [--out target/mitsuba-samplers]

Issue 12 asks for Sobol ≤ 0.25× independent's relMSE on `assets/veach-mis` at 64 spp, quoting
Mitsuba's `ldsampler` at 0.24× with a Ward plugin. Mitsuba 3 ships no Ward model, so
`ward.py` is veach's Ward as a Mitsuba plugin, and this script measures both renderers' samplers
on the same two scenes:

* `ward`: the lecture's scene itself, `assets/veach-mis/scene.toml` / `veach-mis-ward.xml`
  (Ward plates through the plugin);
* `ggx`: the GGX twin, `veach-mis-ggx.toml` / `veach-mis-ggx.xml` (the bench's `mis` row).

Each renderer: 1 light + 1 BSDF sample, the power heuristic (Mitsuba `direct`'s), 2 threads,
`--spp` spp, seeds 1 … `--seeds`; veach with `--sampler independent` and `sobol` (and its
default light selection, the light BVH; plus `--light-sampler uniform`, Mitsuba's uniform
choice among the emitters; plus uniform with `--emitter-splats off`, which leaves the lamps seen
directly to the camera rays alone, as Mitsuba's `direct` does); Mitsuba with `independent`,
`ldsampler` and `multijitter` (on the Ward row also `ldsampler` with the plugin's polar warp).
relMSE (compare.py's: mean over pixels and channels of (x − r)²/(r² + 0.01)) against the
renderer's own converged reference: veach at `--ref-spp` with Sobol (seed 1000), Mitsuba at
`--mitsuba-ref-spp` with `independent` in passes of 256 spp (seeds 1000 + k; `bench.py`'s
`mitsuba_ref`, whose two halves give the reference's own error, printed) — neither is a prefix
of a render measured. The references also pass the twin check (image mean within 1 %,
16 × 16 blocks within 3 %), so both renderers integrate the same image.

Printed per row: median relMSE over the seeds of each configuration, the ratio of each
low-discrepancy sampler to its renderer's independent (medians), and the same ratio per
horizontal band of the image (the plates are horizontal bands: the median over the seeds of the
band's relMSE), so the two renderers' gains can be compared plate by plate.

Also printed: where the error is (the variance bench's "pixels of rare events", issue 12). A
pixel's relative per-sample variance ρ = mean over channels of σ²/(r² + 0.01) is measured once,
by a veach render with `--sampler independent --aov variance` at `--ref-spp`/4 spp (seed 1001,
independent of every render measured), r veach's reference; the pixels with ρ > N/8 and ρ > N/2
(N = `--spp`) are those whose value comes from events rarer than about 8/N and 2/N per sample,
which no arrangement of N points can stratify. For each configuration: the share of its summed
error in those pixels, and each ratio's value there and elsewhere (summed errors over the
seeds). The same pixels classify both renderers' images (the twins share the camera).
Writes `--out`/samplers.json and `--out`/samplers-table.md.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench  # noqa: E402
import compare  # noqa: E402
import mitsuba_env  # noqa: E402
import ward  # noqa: E402

HERE = mitsuba_env.HERE
ROOT = mitsuba_env.ROOT

ROWS = {
    "ward": ("the lecture's scene (Ward plates)", os.path.join(ROOT, "assets", "veach-mis",
                                                               "scene.toml"),
             os.path.join(HERE, "veach-mis-ward.xml")),
    "ggx": ("its GGX twin", os.path.join(HERE, "veach-mis-ggx.toml"),
            os.path.join(HERE, "veach-mis-ggx.xml")),
}
VEACH_CONFIGS = [
    ("veach independent", ["--sampler", "independent"]),
    ("veach sobol", ["--sampler", "sobol"]),
    ("veach independent, uniform selection", ["--sampler", "independent",
                                               "--light-sampler", "uniform"]),
    ("veach sobol, uniform selection", ["--sampler", "sobol", "--light-sampler", "uniform"]),
    ("veach independent, uniform, splats off", ["--sampler", "independent", "--light-sampler",
                                                "uniform", "--emitter-splats", "off"]),
    ("veach sobol, uniform, splats off", ["--sampler", "sobol", "--light-sampler", "uniform",
                                          "--emitter-splats", "off"]),
]
# (name, sampler, extra scene parameters): the Ward row also renders ldsampler with Walter's
# polar warp of the half vector (`ward.py`), to show what the warp does in Mitsuba too.
MITSUBA_CONFIGS = [
    ("Mitsuba independent", "independent", {}),
    ("Mitsuba ldsampler", "ldsampler", {}),
    ("Mitsuba multijitter", "multijitter", {}),
    ("Mitsuba ldsampler, polar Ward warp", "ldsampler", {"ward_warp": "polar"}),
]
# (low-discrepancy configuration, its independent baseline)
RATIOS = [
    ("veach sobol", "veach independent"),
    ("veach sobol, uniform selection", "veach independent, uniform selection"),
    ("veach sobol, uniform, splats off", "veach independent, uniform, splats off"),
    ("Mitsuba ldsampler", "Mitsuba independent"),
    ("Mitsuba multijitter", "Mitsuba independent"),
    ("Mitsuba ldsampler, polar Ward warp", "Mitsuba independent"),
]
BANDS = 10
# Thresholds of the relative per-sample variance, as fractions of the spp (see the docstring).
RARE_THRESHOLDS = (0.125, 0.5)


def veach_render(args, toml, spp, seed, out, extra):
    cmd = [args.veach, "render", toml, "--spp", str(spp), "--width", str(args.width),
           "--height", str(args.height), "--threads", "2", "--light-samples", "1",
           "--bsdf-samples", "1", "--mis", "power", "--seed", str(seed), "-o", out, "-q", *extra]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"veach failed ({r.returncode}): {r.stderr.strip()}")
    return compare.read_exr(out)


def relative_sample_variance(args, toml, key, size, vref):
    """ρ per pixel from an independent-sampler veach render with the variance layer."""
    spp = max(16, args.ref_spp // 4)
    path = os.path.join(args.out, f"var-veach-{key}-{size}-{spp}.exr")
    if not os.path.exists(path):
        print(f"[{key}] veach per-sample variance, independent, {spp} spp ...", flush=True)
        veach_render(args, toml, spp, 1001, path, ["--sampler", "independent", "--aov",
                                                  "variance"])
    var = compare.read_exr(path, layer="variance")
    return (var * spp / (vref * vref + 0.01)).mean(axis=2)


def rel_mse_map(x, r):
    return ((x - r) ** 2 / (r * r + 0.01)).mean(axis=2)


def band_means(m):
    edges = np.linspace(0, m.shape[0], BANDS + 1).round().astype(int)
    return [float(m[a:b].mean()) for a, b in zip(edges[:-1], edges[1:])]


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--rows", default="ward,ggx")
    p.add_argument("--width", type=int, default=320)
    p.add_argument("--height", type=int, default=180)
    p.add_argument("--spp", type=int, default=64)
    p.add_argument("--seeds", type=int, default=8)
    p.add_argument("--ref-spp", type=int, default=4096)
    p.add_argument("--mitsuba-ref-spp", type=int, default=16384)
    p.add_argument("--out", default=os.path.join(ROOT, "target", "mitsuba-samplers"))
    p.add_argument("--veach", default=os.path.join(ROOT, "target", "release", "veach"))
    args = p.parse_args()
    rows = mitsuba_env.rows_and_binary(args.rows, ROWS, args.veach)
    os.makedirs(args.out, exist_ok=True)
    mi, dr = mitsuba_env.load("llvm_ad_rgb", threads=2)
    ward.register(mi, dr)
    size = f"{args.width}x{args.height}"
    load_before = os.getloadavg()
    t_start = time.perf_counter()

    report = {"args": vars(args), "rows": {}}
    lines = []
    for key in rows:
        what, toml, xml = ROWS[key]
        # References.
        vkey = bench.digest(toml, extra=f"{size} {args.ref_spp} sobol 1000")
        vref_p = os.path.join(args.out, f"ref-veach-{key}-{size}-{args.ref_spp}-{vkey}.exr")
        if not os.path.exists(vref_p):
            print(f"[{key}] veach reference, {args.ref_spp} spp ...", flush=True)
            veach_render(args, toml, args.ref_spp, 1000, vref_p, ["--sampler", "sobol"])
        # The plugin is part of the Mitsuba scene: a change to it re-renders the reference.
        mkey = bench.digest(xml, os.path.join(HERE, "ward.py"),
                            extra=f"{size} {args.mitsuba_ref_spp} independent halves")
        mref_p = os.path.join(args.out,
                              f"ref-mitsuba-{key}-{size}-{args.mitsuba_ref_spp}-{mkey}.exr")
        if not os.path.exists(mref_p + ".half2.exr"):
            print(f"[{key}] Mitsuba reference, {args.mitsuba_ref_spp} spp ...", flush=True)
            bench.mitsuba_ref(mi, xml, args, args.mitsuba_ref_spp, mref_p)
        vref = compare.read_exr(vref_p)
        halves = [compare.read_exr(mref_p + s) for s in (".half1.exr", ".half2.exr")]
        mref = 0.5 * (halves[0] + halves[1])
        print(f"[{key}] Mitsuba reference's own relMSE (from its halves): "
              f"{bench.ref_noise(*halves):.2e}", flush=True)
        twin = compare.compare(vref, mref)
        print(f"[{key}] twin check (veach {args.ref_spp} spp vs Mitsuba "
              f"{args.mitsuba_ref_spp} spp):\n"
              + compare.report(twin, "veach", "Mitsuba").split("\n", 1)[1], flush=True)

        # Measured renders.
        maps = {}
        for name, extra in VEACH_CONFIGS:
            out = os.path.join(args.out, "veach-tmp.exr")
            maps[name] = [rel_mse_map(veach_render(args, toml, args.spp, seed, out, extra), vref)
                          for seed in range(1, args.seeds + 1)]
            print(f"[{key}] {name}: median relMSE "
                  f"{statistics.median(m.mean() for m in maps[name]):.4g}", flush=True)
        for name, sampler, params in MITSUBA_CONFIGS:
            if params and key != "ward":
                continue
            s = mi.load_file(xml, spp=args.spp, width=args.width, height=args.height,
                             sampler=sampler, **params)
            maps[name] = [rel_mse_map(np.array(mi.render(s, seed=seed), dtype=np.float64), mref)
                          for seed in range(1, args.seeds + 1)]
            print(f"[{key}] {name}: median relMSE "
                  f"{statistics.median(m.mean() for m in maps[name]):.4g}", flush=True)

        rho = relative_sample_variance(args, toml, key, size, vref)
        rare = {f: rho > f * args.spp for f in RARE_THRESHOLDS}
        med = {n: statistics.median(float(m.mean()) for m in ms) for n, ms in maps.items()}
        bands = {n: [statistics.median(b[i] for b in (band_means(m) for m in ms))
                     for i in range(BANDS)] for n, ms in maps.items()}
        row = {"twin": {k: v for k, v in twin.items() if k != "worst_blocks"},
               "median_rel_mse": med,
               "per_seed": {n: [float(m.mean()) for m in ms] for n, ms in maps.items()},
               "bands": bands}
        report["rows"][key] = row

        ok = "passes" if twin.get("ok") else "FAILS"
        lines.append(f"### {key}: {what}, {size}, {args.spp} spp, {args.seeds} seeds "
                     f"(twin check {ok})\n")
        lines.append("| configuration | median relMSE |")
        lines.append("|---|---:|")
        for n in med:
            lines.append(f"| {n} | {med[n]:.3e} |")
        lines.append("")
        lines.append("| ratio | whole image | " + " | ".join(f"band {i + 1}" for i in range(BANDS))
                     + " |")
        lines.append("|---|---:|" + "---:|" * BANDS)
        for lo, base in RATIOS:
            if lo not in med:
                continue
            per = " | ".join(f"{bands[lo][i] / bands[base][i]:.2f}" for i in range(BANDS))
            lines.append(f"| {lo} / {base} | **{med[lo] / med[base]:.3f}** | {per} |")
        lines.append("")
        lines.append("Where the error is (pixels of rare events, ρ > threshold; summed errors "
                     "over the seeds):\n")
        lines.append("| ratio | ρ > | pixels | share of the baseline's error | share of the "
                     "sampler's | ratio there | ratio elsewhere |")
        lines.append("|---|---:|---:|---:|---:|---:|---:|")
        row["rare"] = {}

        def summed(name, where):
            return sum(float(m[where].sum()) for m in maps[name])

        for lo, base in RATIOS:
            if lo not in maps:
                continue
            for f, mask in rare.items():
                lo_in, lo_all = summed(lo, mask), summed(lo, slice(None))
                base_in, base_all = summed(base, mask), summed(base, slice(None))
                ratio_in = lo_in / base_in if base_in > 0 else float("nan")
                ratio_out = (lo_all - lo_in) / (base_all - base_in)
                row["rare"].setdefault(lo, {})[str(f * args.spp)] = {
                    "pixels": int(mask.sum()), "share_base": base_in / base_all,
                    "share": lo_in / lo_all, "ratio_in": ratio_in, "ratio_out": ratio_out}
                lines.append(f"| {lo} / {base} | {f * args.spp:g} | {int(mask.sum())} | "
                             f"{base_in / base_all:.3f} | {lo_in / lo_all:.3f} | "
                             f"{ratio_in:.3f} | {ratio_out:.3f} |")
        lines.append("")

    load_after = os.getloadavg()
    lines.append(f"Bands are the image's rows cut into {BANDS} equal parts, top to bottom. "
                 f"2 threads; load {load_before[0]:.2f} -> {load_after[0]:.2f}; "
                 f"{time.perf_counter() - t_start:.0f} s.")
    table = "\n".join(lines)
    print("\n" + table)
    with open(os.path.join(args.out, "samplers-table.md"), "w") as f:
        f.write(table + "\n")
    with open(os.path.join(args.out, "samplers.json"), "w") as f:
        json.dump(report, f, indent=1)


if __name__ == "__main__":
    main()
