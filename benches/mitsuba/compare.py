#!/usr/bin/env python3
"""Do two renders of the same scene agree? (the twin check of benches/mitsuba/)

    python3 benches/mitsuba/compare.py A.exr B.exr [--block 16] [--mean-tol 0.01]
                                       [--block-tol 0.03] [--json]

A and B are linear RGB EXRs of equal size (veach writes them with `-o x.exr`, Mitsuba with
`Bitmap.write`; extra layers such as veach's AOVs are ignored: the first three channels R, G, B
are compared). B is the reference the relative differences are taken against.

Criteria (issue 11 / issue 14):
* image mean: |mean(A) / mean(B) − 1| ≤ mean-tol (1 %), the mean over all pixels and channels;
* block means: the image is cut into blocks of `block` × `block` pixels (16 × 16; edge blocks
  may be smaller), and in every block and every channel |mean_A / mean_B − 1| ≤ block-tol (3 %).
  A block whose reference mean is below 10⁻³ of the image's mean in that channel (no light
  reaches it: e.g. the ceiling of a direct-lit Cornell box) is judged by its absolute difference
  instead, which must then be ≤ block-tol · 10⁻³ · that image mean: it is reported separately
  and is not silently skipped.
Also printed: the relMSE of A against B, mean over pixels and channels of (a − b)² / (b² + 0.01)
(the bench's metric), and the worst blocks (position in pixels, both means).

Exit status: 0 if both criteria hold, 1 if not, 2 on bad input.
"""

import argparse
import json
import sys

import numpy as np


def _read_openexr(path, names):
    """The channels `names` of an EXR as float64 (H, W, len(names)), through OpenEXR."""
    import OpenEXR  # noqa: F401  (pip install OpenEXR)
    import Imath

    f = OpenEXR.InputFile(path)
    dw = f.header()["dataWindow"]
    w, h = dw.max.x - dw.min.x + 1, dw.max.y - dw.min.y + 1
    pt = Imath.PixelType(Imath.PixelType.FLOAT)
    chans = [np.frombuffer(f.channel(c, pt), dtype=np.float32).reshape(h, w) for c in names]
    return np.stack(chans, axis=-1).astype(np.float64)


def read_exr(path, layer=None):
    """The first three channels of an EXR as float64 (H, W, 3), or with `layer` the channels
    `layer`.R, .G, .B (a veach AOV such as "variance", read through OpenEXR). Uses Mitsuba's
    Bitmap (which benches/mitsuba/install.sh installs); OpenEXR as a fallback."""
    if layer is not None:
        return _read_openexr(path, [f"{layer}.{c}" for c in "RGB"])
    try:
        import mitsuba as mi

        if mi.variant() is None:
            mi.set_variant("scalar_rgb")
        bmp = mi.Bitmap(path)
        names = [f.name for f in bmp.struct_()]
        a = np.array(bmp, dtype=np.float64)
        if a.ndim == 2:
            a = a[:, :, None]
        if all(c in names for c in ("R", "G", "B")):
            return a[:, :, [names.index("R"), names.index("G"), names.index("B")]]
        if a.shape[2] < 3:
            raise ValueError(f"{path}: no R, G, B channels (has {', '.join(names)})")
        return a[:, :, :3]
    except ImportError:
        pass
    return _read_openexr(path, "RGB")


def rel_mse(x, r):
    """Mean over pixels and channels of (x − r)² / (r² + 0.01)."""
    return float(np.mean((x - r) ** 2 / (r * r + 0.01)))


def block_means(img, block):
    h, w, c = img.shape
    ny, nx = -(-h // block), -(-w // block)
    out = np.zeros((ny, nx, c))
    for j in range(ny):
        for i in range(nx):
            out[j, i] = img[j * block:(j + 1) * block, i * block:(i + 1) * block].mean(axis=(0, 1))
    return out


def block_counts(shape, block):
    h, w = shape[:2]
    ny, nx = -(-h // block), -(-w // block)
    c = np.zeros((ny, nx, 1))
    for j in range(ny):
        for i in range(nx):
            c[j, i] = min(block, h - j * block) * min(block, w - i * block)
    return c


def compare(a, b, block=16, mean_tol=0.01, block_tol=0.03, var_a=None, var_b=None):
    """The criteria of the module docs. `var_a`, `var_b` (optional, per pixel and channel): the
    variance of each pixel's estimate, e.g. ((h1 − h2)/2)² from two independent halves; with
    them each block's difference also gets its standard error and a z-score (information: how
    much of a difference is noise; the pass/fail criteria do not use them)."""
    if a.shape != b.shape:
        raise ValueError(f"sizes differ: {a.shape[1]}x{a.shape[0]} vs {b.shape[1]}x{b.shape[0]}")
    for name, x in (("A", a), ("B", b)):
        if not np.all(np.isfinite(x)):
            raise ValueError(f"{name} has non-finite pixels")
    mean_a, mean_b = float(a.mean()), float(b.mean())
    mean_rel = mean_a / mean_b - 1.0 if mean_b != 0 else float("inf")
    ba, bb = block_means(a, block), block_means(b, block)
    chan_mean = b.mean(axis=(0, 1))  # per channel
    dark_floor = 1e-3 * chan_mean
    dark = bb < dark_floor[None, None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(dark, 0.0, ba / bb - 1.0)
    abs_dark = np.where(dark, np.abs(ba - bb), 0.0)
    dark_ok = bool(np.all(abs_dark <= block_tol * dark_floor[None, None, :]))
    worst = np.argsort(-np.abs(rel).max(axis=2), axis=None)[:5]
    worst_blocks = []
    for k in worst:
        j, i = np.unravel_index(k, rel.shape[:2])
        worst_blocks.append({
            "x": int(i * block), "y": int(j * block),
            "a": [round(float(v), 6) for v in ba[j, i]],
            "b": [round(float(v), 6) for v in bb[j, i]],
            "rel": [round(float(v), 5) for v in rel[j, i]],
        })
    max_block = float(np.abs(rel).max())
    res = {
        "width": a.shape[1], "height": a.shape[0], "block": block,
        "mean_a": mean_a, "mean_b": mean_b, "mean_rel": mean_rel,
        "blocks": int(rel.shape[0] * rel.shape[1]),
        "dark_block_channels": int(dark.sum()),
        "max_block_rel": max_block,
        "p95_block_rel": float(np.percentile(np.abs(rel[~dark]), 95)) if np.any(~dark) else 0.0,
        "rel_mse_a_vs_b": rel_mse(a, b),
        "worst_blocks": worst_blocks,
        "mean_ok": abs(mean_rel) <= mean_tol,
        "blocks_ok": max_block <= block_tol and dark_ok,
        "dark_ok": dark_ok,
    }
    if var_a is not None and var_b is not None:
        n = block_counts(a.shape, block)
        se = np.sqrt((block_means(var_a, block) + block_means(var_b, block)) / n)
        with np.errstate(divide="ignore", invalid="ignore"):
            z = np.where(se > 0, (ba - bb) / se, 0.0)
            se_rel = np.where(dark, 0.0, se / bb)
        res["max_abs_z"] = float(np.abs(z).max())
        res["blocks_abs_z_gt_3"] = int((np.abs(z) > 3).sum())
        res["max_block_se_rel"] = float(se_rel.max())
        res["median_block_se_rel"] = float(np.median(se_rel[~dark])) if np.any(~dark) else 0.0
        for w in worst_blocks:
            j, i = w["y"] // block, w["x"] // block
            w["z"] = [round(float(v), 2) for v in z[j, i]]
            w["se_rel"] = [round(float(v), 5) for v in se_rel[j, i]]
    res["ok"] = res["mean_ok"] and res["blocks_ok"]
    return res


def report(res, name_a="A", name_b="B", mean_tol=0.01, block_tol=0.03):
    ok = lambda b: "ok" if b else "FAIL"  # noqa: E731
    lines = [
        f"{name_a} vs {name_b} ({res['width']}x{res['height']}):",
        f"  image mean {res['mean_a']:.6g} vs {res['mean_b']:.6g}: {100 * res['mean_rel']:+.3f} % "
        f"(tolerance {100 * mean_tol:g} %) {ok(res['mean_ok'])}",
        f"  {res['block']}x{res['block']} block means, {res['blocks']} blocks x 3 channels: "
        f"max |rel| {100 * res['max_block_rel']:.3f} %, 95th percentile "
        f"{100 * res['p95_block_rel']:.3f} % (tolerance {100 * block_tol:g} %) {ok(res['blocks_ok'])}"
        + (f"; {res['dark_block_channels']} unlit block channels compared absolutely "
           f"{ok(res['dark_ok'])}" if res["dark_block_channels"] else ""),
        f"  relMSE of {name_a} against {name_b}: {res['rel_mse_a_vs_b']:.3e}",
        "  worst blocks (x, y: A / B, rel" + (", z" if "max_abs_z" in res else "") + "): "
        + "; ".join(
            f"({w['x']},{w['y']}): {w['a'][0]:.4g}/{w['b'][0]:.4g} {100 * max(w['rel'], key=abs):+.2f} %"
            + (f", z {max(w['z'], key=abs):+.1f}" if "z" in w else "")
            for w in res["worst_blocks"][:3]),
    ]
    if "max_abs_z" in res:
        lines.append(
            f"  noise of the block differences (from the halves): standard error median "
            f"{100 * res['median_block_se_rel']:.2f} %, max {100 * res['max_block_se_rel']:.2f} %; "
            f"max |z| {res['max_abs_z']:.2f}, {res['blocks_abs_z_gt_3']} block channels with |z| > 3")
    return "\n".join(lines)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("a")
    p.add_argument("b")
    p.add_argument("--block", type=int, default=16)
    p.add_argument("--mean-tol", type=float, default=0.01)
    p.add_argument("--block-tol", type=float, default=0.03)
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    try:
        a, b = read_exr(args.a), read_exr(args.b)
        res = compare(a, b, args.block, args.mean_tol, args.block_tol)
    except Exception as e:  # bad input: a clear message, exit 2
        print(f"compare.py: {e}", file=sys.stderr)
        sys.exit(2)
    if args.json:
        print(json.dumps(res, indent=1))
    else:
        print(report(res, args.a, args.b, args.mean_tol, args.block_tol))
    sys.exit(0 if res["ok"] else 1)


if __name__ == "__main__":
    main()
