#!/usr/bin/env python3
"""Checks the plate model of the twin: Mitsuba's roughconductor (ggx, material none,
specular_reflectance 0.8) against an independent closed form of veach's GGX plate
(crates/bsdf/src/ggx.rs with metallic 0, base colour 0, specular 0.8, specular colour 25:
f = 0.8 D(h) G2(ωo, ωi) / (4 cos θo cos θi), G2 the height-correlated Smith term), at the
scene's own directions (camera → plate centre, plate centre → each light centre).

    python3 benches/mitsuba/check_bsdf.py

Prints, per plate and light, Mitsuba's f·cos θi, the closed form with Mitsuba's separable
G1·G1 (must agree to float precision: that checks D, the Fresnel factor 1 × 0.8 and the α
convention) and the ratio veach/Mitsuba = G2 / (G1 G1) (the one known difference).
Exit status 1 if the separable closed form and Mitsuba differ by more than 10⁻⁴ (relative).
"""

import math
import os
import sys
import tomllib

import mitsuba as mi

mi.set_variant("scalar_rgb")

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def norm(v):
    n = math.sqrt(sum(x * x for x in v))
    return [x / n for x in v]


def sub(a, b):
    return [x - y for x, y in zip(a, b)]


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def ggx_d(alpha, cos_h):
    c2 = cos_h * cos_h
    t = c2 * (alpha * alpha - 1) + 1
    return alpha * alpha / (math.pi * t * t)


def ggx_lambda(alpha, cos_t):
    t2 = (1 - cos_t * cos_t) / (cos_t * cos_t)
    return 0.5 * (-1 + math.sqrt(1 + alpha * alpha * t2))


def main():
    with open(os.path.join(ROOT, "assets", "veach-mis", "scene.toml"), "rb") as f:
        src = tomllib.load(f)
    eye = src["camera"]["eye"]
    worst = 0.0
    for q in src["shapes"]:
        m = src["materials"][q["material"]]
        if m["type"] != "ward":
            continue
        alpha = m["alpha"]
        n = norm(q["normal"])
        t = norm(sub(q["tangent"], [x * dot(q["tangent"], n) for x in n]))
        b = cross(n, t)
        to_local = lambda v: mi.Vector3f(dot(v, t), dot(v, b), dot(v, n))  # noqa: E731
        bsdf = mi.load_dict({"type": "roughconductor", "distribution": "ggx", "alpha": alpha,
                             "material": "none", "specular_reflectance": 0.8})
        si = mi.SurfaceInteraction3f()
        si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
        wo = norm(sub(eye, q["center"]))
        si.wi = to_local(wo)
        for light in src["lights"]:
            wi = norm(sub(light["center"], q["center"]))
            wl = to_local(wi)
            val = bsdf.eval(mi.BSDFContext(), si, wl)[0]  # f · cos θi
            co, ci = si.wi.z, wl.z
            h = norm([si.wi.x + wl.x, si.wi.y + wl.y, si.wi.z + wl.z])
            d = ggx_d(alpha, h[2])
            lo, li = ggx_lambda(alpha, co), ggx_lambda(alpha, ci)
            sep = 0.8 * d / ((1 + lo) * (1 + li)) / (4 * co * ci) * ci
            hc = 0.8 * d / (1 + lo + li) / (4 * co * ci) * ci
            err = abs(val / sep - 1)
            worst = max(worst, err)
            print(f"plate alpha {alpha:<6} light r {light['radius']:<5}: Mitsuba {val:.6e}, "
                  f"closed form (G1 G1) {sep:.6e} (rel {err:.1e}), veach/Mitsuba = "
                  f"G2/(G1 G1) = {hc / sep:.6f}")
    print(f"worst Mitsuba vs separable closed form: {worst:.2e}")
    sys.exit(0 if worst < 1e-4 else 1)


if __name__ == "__main__":
    main()
