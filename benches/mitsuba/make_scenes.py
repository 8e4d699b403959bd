#!/usr/bin/env python3
"""Writes the veach/Mitsuba twins of the lecture's scene and of the Cornell box.

    python3 benches/mitsuba/make_scenes.py

Everything is derived from the committed sources, so the twins cannot drift apart:

* `assets/veach-mis/scene.toml` (camera, quads, sphere lights) gives
  - `assets/veach-mis-tess/icosphere.obj`: an icosahedron subdivided 3 times (1280 faces, 642
    vertices), wound counter-clockwise seen from outside (so every face normal
    (v1 − v0) × (v2 − v0) points outward: veach's and Mitsuba's front face), scaled so that its
    AREA is 4π: scaled by r it has the area of the sphere of radius r, hence with the sphere's
    radiance also the sphere's power;
  - `assets/veach-mis-tess/scene.toml`: the lecture's scene (Ward plates) with each sphere light
    replaced by that icosphere, one-sided, the same radiance (= the same power, 40 W);
  - `benches/mitsuba/veach-mis-ggx.toml`, `veach-mis-tess-ggx.toml`: the same two scenes with
    GGX plates (below), for veach;
  - `benches/mitsuba/veach-mis-ggx.xml`, `veach-mis-tess-ggx.xml` (+ `meshes/*.obj`): their
    Mitsuba 3 twins.
* `assets/cornell-box/CornellBox-Original.{obj,mtl}` gives `benches/mitsuba/cornell.toml` (the
  OBJ with an explicit camera, for veach) and `benches/mitsuba/cornell.xml` (+ `meshes/cornell_*.obj`).

The plate model both renderers have: GGX with a constant Fresnel factor F = 0.8 and no diffuse
lobe, α = the Ward plate's α (0.2, 0.05, 0.01, 0.005).
  veach:   type = "ggx", metallic = 0, base_color = 0, specular = 0.8, specular_color = 25
           → the glTF dielectric with f0 = min(0.04 · 25, 1) = 1, so Schlick's F = 1 at every
           angle, times specularFactor 0.8; base colour 0 removes the diffuse lobe;
           roughness = √α (veach's α = roughness²).
  Mitsuba: roughconductor, distribution ggx, alpha = α, material "none" (η = 0, k = 1, for
           which Mitsuba's conductor Fresnel is exactly 1), specular_reflectance = 0.8.
Both: f = 0.8 · D(h) G / (4 cos θo cos θi), sampled through visible normals. The one
difference: veach's G is the height-correlated Smith G2 = 1/(1 + Λo + Λi), Mitsuba's the
separable G1(ωo) G1(ωi) = 1/((1 + Λo)(1 + Λi)); they differ by the factor
1 + Λo Λi/(1 + Λo + Λi), below 10⁻³ at these α and angles (`check_bsdf.py` prints it).

Every veach surface reflects on both sides; Mitsuba's BSDFs are one-sided, so each is wrapped in
`twosided`. veach's sphere lights and the icosphere emitters are black (veach's emitter
material); in Mitsuba they get a black `diffuse` (its default would be grey 0.5).
"""

import math
import os
import tomllib

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
HERE = os.path.join(ROOT, "benches", "mitsuba")
MESHES = os.path.join(HERE, "meshes")
TESS = os.path.join(ROOT, "assets", "veach-mis-tess")

# GGX twin of the Ward plates: GGX α = Ward α, constant F = 0.8.
PLATE_F = 0.8


def sub(a, b):
    return [x - y for x, y in zip(a, b)]


def add(a, b):
    return [x + y for x, y in zip(a, b)]


def scale(a, s):
    return [x * s for x in a]


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def normalize(a):
    n = math.sqrt(dot(a, a))
    return [x / n for x in a]


def fmt(x):
    return f"{x:.9g}"


def vec(v):
    return ", ".join(fmt(x) for x in v)


def tvec(v):
    return "[" + ", ".join(fmt(x) for x in v) + "]"


# --- the lecture's scene ------------------------------------------------------------------


def quad_corners(q):
    """The four corners of a veach quad, in veach's order (corner, +e1, +e1+e2, +e2), computed
    as crates/scene/src/toml_format.rs does: e1 = t·w, e2 = (n × t)·h, corner = c − e1/2 − e2/2.
    veach splits it into the triangles (0, 1, 2) and (0, 2, 3)."""
    if "corner" in q:
        c, e1, e2 = q["corner"], q["edge1"], q["edge2"]
    else:
        n = normalize(q["normal"])
        t = q["tangent"]
        t = normalize(sub(t, scale(n, dot(t, n))))
        bt = cross(n, t)
        w, h = q["size"]
        e1, e2 = scale(t, w), scale(bt, h)
        c = sub(sub(q["center"], scale(e1, 0.5)), scale(e2, 0.5))
    return [c, add(c, e1), add(add(c, e1), e2), add(c, e2)]


def write_obj(path, verts, faces, header):
    with open(path, "w", newline="\n") as f:
        for line in header:
            f.write(f"# {line}\n")
        for v in verts:
            f.write("v " + " ".join(fmt(x) for x in v) + "\n")
        for t in faces:
            f.write("f " + " ".join(str(i + 1) for i in t) + "\n")


def icosphere(levels):
    """Vertices (unit sphere) and CCW-from-outside faces of an icosahedron subdivided `levels`
    times (each triangle into 4, new vertices projected onto the sphere)."""
    p = (1 + math.sqrt(5)) / 2
    verts = [normalize(v) for v in [
        [-1, p, 0], [1, p, 0], [-1, -p, 0], [1, -p, 0],
        [0, -1, p], [0, 1, p], [0, -1, -p], [0, 1, -p],
        [p, 0, -1], [p, 0, 1], [-p, 0, -1], [-p, 0, 1],
    ]]
    faces = [
        [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
        [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
        [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
        [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
    ]
    for _ in range(levels):
        cache = {}

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                verts.append(normalize(scale(add(verts[a], verts[b]), 0.5)))
                cache[key] = len(verts) - 1
            return cache[key]

        new = []
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        faces = new
    return verts, faces


def tri_area(a, b, c):
    x = cross(sub(b, a), sub(c, a))
    return 0.5 * math.sqrt(dot(x, x))


def make_icosphere():
    verts, faces = icosphere(3)
    assert len(faces) == 1280 and len(verts) == 642
    for a, b, c in faces:  # outward winding
        n = cross(sub(verts[b], verts[a]), sub(verts[c], verts[a]))
        centroid = scale(add(add(verts[a], verts[b]), verts[c]), 1 / 3)
        assert dot(n, centroid) > 0
    area = sum(tri_area(*(verts[i] for i in t)) for t in faces)
    s = math.sqrt(4 * math.pi / area)  # scaled so that the area is 4π
    verts = [scale(v, s) for v in verts]
    area_scaled = sum(tri_area(*(verts[i] for i in t)) for t in faces)
    os.makedirs(TESS, exist_ok=True)
    write_obj(
        os.path.join(TESS, "icosphere.obj"),
        verts,
        faces,
        [
            "Icosphere: an icosahedron subdivided 3 times (1280 faces, 642 vertices), written by",
            "benches/mitsuba/make_scenes.py. Faces are counter-clockwise seen from outside (the",
            "face normal (v1 - v0) x (v2 - v0) points outward). Circumradius "
            f"{fmt(s)}, chosen so that the",
            f"area is 4*pi = {fmt(area_scaled)}: scaled by r, it has the area of the sphere of radius r.",
        ],
    )
    return s


def sphere_radiance(light):
    """veach's radiance of a sphere light given by `power` (toml_format.rs: L = P / (4π² r²),
    colour white, luminance 1), or its `radiance`."""
    if "radiance" in light:
        return light["radiance"]
    r = light["radius"]
    L = light["power"] / (4 * math.pi * math.pi * r * r)
    return [L, L, L]


def toml_camera(cam):
    s = "[camera]\n"
    for k in ("eye", "target", "up"):
        s += f"{k} = {tvec(cam[k])}\n"
    s += f"yfov_deg = {fmt(cam['yfov_deg'])}\n"
    if "aspect" in cam:
        s += f"aspect = {fmt(cam['aspect'])}\n"
    return s


def toml_scene(src, header, plate_model, tess_obj):
    """veach TOML of the lecture's scene; `plate_model` 'ward' (the source's materials) or 'ggx';
    `tess_obj` None (sphere lights) or the path of the icosphere OBJ relative to the file."""
    out = ["# " + line if line else "#" for line in header]
    out.append("")
    out.append(toml_camera(src["camera"]))
    for name, m in src["materials"].items():
        out.append(f"[materials.{name}]")
        if m["type"] == "ward" and plate_model == "ggx":
            a = m["alpha"]
            out.append('type = "ggx"                   # constant Fresnel 0.8, no diffuse lobe')
            out.append("base_color = [0, 0, 0]")
            out.append("metallic = 0")
            out.append(f"roughness = {fmt(math.sqrt(a))}        # GGX alpha = roughness^2 = {fmt(a)}")
            out.append(f"specular = {fmt(PLATE_F)}")
            out.append("specular_color = [25, 25, 25]  # f0 = min(0.04 * 25, 1) = 1: F = 1 at every angle")
        else:
            for k, v in m.items():
                out.append(f'{k} = "{v}"' if isinstance(v, str) else
                           f"{k} = {tvec(v) if isinstance(v, list) else fmt(v)}")
        out.append("")
    if tess_obj is not None:
        out.append("[materials.emitter_black]        # what veach gives its sphere lights")
        out.append('type = "lambert"')
        out.append("albedo = [0, 0, 0]")
        out.append("")
    for q in src["shapes"]:
        out.append("[[shapes]]")
        for k, v in q.items():
            out.append(f'{k} = "{v}"' if isinstance(v, str) else f"{k} = {tvec(v)}")
        out.append("")
    for light in src["lights"]:
        assert light["type"] == "sphere"
        L = sphere_radiance(light)
        r = light["radius"]
        if tess_obj is None:
            out.append("[[lights]]")
            out.append('type = "sphere"')
            out.append(f"center = {tvec(light['center'])}")
            out.append(f"radius = {fmt(r)}")
            out.append(f"radiance = {tvec(L)}     # = {fmt(light.get('power', 0))} W / (4 pi^2 r^2)")
        else:
            out.append("[[shapes]]                       # the sphere light of radius "
                       f"{fmt(r)}, tessellated, one-sided")
            out.append('type = "mesh"')
            out.append(f'file = "{tess_obj}"')
            out.append('material = "emitter_black"')
            out.append(f"emission = {tvec(L)}")
            out.append(f"transform = {{ scale = {fmt(r)}, translate = {tvec(light['center'])} }}")
        out.append("")
    return "\n".join(out)


def lookat_xml(cam):
    return (f'<lookat origin="{vec(cam["eye"])}" target="{vec(cam["target"])}" '
            f'up="{vec(cam.get("up", [0, 1, 0]))}"/>')


def sensor_xml(cam, width, height):
    return f"""    <sensor type="perspective">
        <float name="fov" value="{fmt(cam['yfov_deg'])}"/>
        <string name="fov_axis" value="y"/>
        <transform name="to_world">
            {lookat_xml(cam)}
        </transform>
        <sampler type="$sampler">
            <integer name="sample_count" value="$spp"/>
            <integer name="seed" value="$seed"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$width"/>
            <integer name="height" value="$height"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>
"""


def xml_header(comment, integrator, width, height, spp):
    return f"""<?xml version="1.0" encoding="utf-8"?>
<!--
{comment}
Written by benches/mitsuba/make_scenes.py; do not edit.
-->
<scene version="3.0.0">
    <default name="spp" value="{spp}"/>
    <default name="seed" value="0"/>
    <default name="sampler" value="independent"/>
    <default name="width" value="{width}"/>
    <default name="height" value="{height}"/>
{integrator}"""


def mis_xml(src, tess_obj_from_xml, plate_model="ggx"):
    """Mitsuba XML body of the lecture's scene; `plate_model` 'ggx' (roughconductor, the model
    both renderers ship) or 'ward' (`ward_veach`, the plugin of `ward.py`, which the script that
    loads the file registers)."""
    plates = {}
    lines = []
    direct = """    <integrator type="direct">
        <integer name="emitter_samples" value="1"/>
        <integer name="bsdf_samples" value="1"/>
    </integrator>
"""
    for name, m in src["materials"].items():
        if m["type"] == "ward" and plate_model == "ward":
            assert len(set(m["rho_d"])) == 1 and len(set(m["rho_s"])) == 1, "grey plates only"
            plates[name] = m["alpha"]
            lines.append(f"""    <bsdf type="twosided" id="{name}">
        <bsdf type="ward_veach">
            <float name="alpha" value="{fmt(m['alpha'])}"/>
            <float name="rho_d" value="{fmt(m['rho_d'][0])}"/>
            <float name="rho_s" value="{fmt(m['rho_s'][0])}"/>
            <string name="warp" value="$ward_warp"/>
        </bsdf>
    </bsdf>
""")
        elif m["type"] == "ward":
            plates[name] = m["alpha"]
            lines.append(f"""    <bsdf type="twosided" id="{name}">
        <bsdf type="roughconductor">
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="{fmt(m['alpha'])}"/>
            <string name="material" value="none"/>
            <rgb name="specular_reflectance" value="{fmt(PLATE_F)}"/>
        </bsdf>
    </bsdf>
""")
        else:
            assert m["type"] == "lambert"
            lines.append(f"""    <bsdf type="twosided" id="{name}">
        <bsdf type="diffuse">
            <rgb name="reflectance" value="{vec(m['albedo'])}"/>
        </bsdf>
    </bsdf>
""")
    lines.append("""    <bsdf type="diffuse" id="emitter_black">
        <rgb name="reflectance" value="0"/>
    </bsdf>
""")
    os.makedirs(MESHES, exist_ok=True)
    for i, q in enumerate(src["shapes"]):
        assert q["type"] == "quad"
        p = quad_corners(q)
        fname = f"mis_quad{i}_{q['material']}.obj"
        write_obj(os.path.join(MESHES, fname), p, [[0, 1, 2], [0, 2, 3]],
                  [f"quad {i} of assets/veach-mis/scene.toml, split as veach splits it "
                   "(make_scenes.py)"])
        lines.append(f"""    <shape type="obj">
        <string name="filename" value="meshes/{fname}"/>
        <boolean name="face_normals" value="true"/>
        <ref id="{q['material']}"/>
    </shape>
""")
    for light in src["lights"]:
        L = sphere_radiance(light)
        c, r = light["center"], light["radius"]
        if tess_obj_from_xml is None:
            lines.append(f"""    <shape type="sphere">
        <point name="center" value="{vec(c)}"/>
        <float name="radius" value="{fmt(r)}"/>
        <ref id="emitter_black"/>
        <emitter type="area">
            <rgb name="radiance" value="{vec(L)}"/>
        </emitter>
    </shape>
""")
        else:
            lines.append(f"""    <shape type="obj">
        <string name="filename" value="{tess_obj_from_xml}"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale value="{fmt(r)}"/>
            <translate value="{vec(c)}"/>
        </transform>
        <ref id="emitter_black"/>
        <emitter type="area">
            <rgb name="radiance" value="{vec(L)}"/>
        </emitter>
    </shape>
""")
    return direct, "".join(lines)


def make_mis():
    src_path = os.path.join(ROOT, "assets", "veach-mis", "scene.toml")
    with open(src_path, "rb") as f:
        src = tomllib.load(f)
    make_icosphere()
    cam = src["camera"]

    common = [
        "Generated by benches/mitsuba/make_scenes.py from assets/veach-mis/scene.toml; do not edit.",
    ]
    tess_header = [
        "The lecture's scene (assets/veach-mis/scene.toml: Ward plates, backdrop, camera) with",
        "tessellated emitters: each of the four sphere lights (radii 0.03, 0.1, 0.3, 0.9; 40 W",
        "each) is replaced by icosphere.obj (an icosahedron subdivided 3 times, 1280 one-sided",
        "outward-facing triangles, area 4*pi) scaled by its radius, with the sphere's radiance",
        "40 / (4 pi^2 r^2): the same area, so the same power, 40 W each (4 x 1280 = 5120",
        "emissive triangles). About half of each light's triangles face away from any point.",
        "",
    ] + common
    with open(os.path.join(TESS, "scene.toml"), "w", newline="\n") as f:
        f.write(toml_scene(src, tess_header, "ward", "icosphere.obj"))

    ggx_note = [
        "Plates: GGX with alpha = the Ward plate's alpha and a constant Fresnel factor 0.8, no diffuse",
        "lobe (the model Mitsuba 3 also has: roughconductor, material none, specular_reflectance",
        "0.8). The Mitsuba twin is the .xml of the same name. See benches/mitsuba/README.md.",
        "",
    ] + common
    with open(os.path.join(HERE, "veach-mis-ggx.toml"), "w", newline="\n") as f:
        f.write(toml_scene(src, ["The lecture's scene, four analytic sphere lights, GGX plates."]
                           + ggx_note, "ggx", None))
    with open(os.path.join(HERE, "veach-mis-tess-ggx.toml"), "w", newline="\n") as f:
        f.write(toml_scene(src, ["The lecture's scene with 1280-triangle icosphere emitters "
                                 "(assets/veach-mis-tess), GGX plates."] + ggx_note,
                           "ggx", "../../assets/veach-mis-tess/icosphere.obj"))

    w, h, spp = 320, 240, 64
    for name, tess, what in [
        ("veach-mis-ggx.xml", None, "four analytic sphere lights"),
        ("veach-mis-tess-ggx.xml", "../../assets/veach-mis-tess/icosphere.obj",
         "1280-triangle icosphere emitters"),
    ]:
        direct, body = mis_xml(src, tess)
        comment = (f"Mitsuba 3 twin of benches/mitsuba/{name[:-4]}.toml: the lecture's scene, {what},\n"
                   "GGX plates (roughconductor, F = 0.8 constant), box filter, direct 1 + 1 (power heuristic).")
        with open(os.path.join(HERE, name), "w", newline="\n") as f:
            f.write(xml_header(comment, direct, w, h, spp))
            f.write(sensor_xml(cam, w, h))
            f.write(body)
            f.write("</scene>\n")

    # The lecture's scene itself (Ward plates) for Mitsuba, through the ward_veach plugin.
    direct, body = mis_xml(src, None, "ward")
    comment = ("Mitsuba 3 twin of assets/veach-mis/scene.toml itself: four analytic sphere lights,\n"
               "Ward plates (the ward_veach plugin of benches/mitsuba/ward.py: register it before\n"
               "loading), box filter, direct 1 + 1 (power heuristic).")
    with open(os.path.join(HERE, "veach-mis-ward.xml"), "w", newline="\n") as f:
        f.write(xml_header(comment, '    <default name="ward_warp" value="concentric"/>\n' + direct,
                           w, h, spp))
        f.write(sensor_xml(cam, w, h))
        f.write(body)
        f.write("</scene>\n")


# --- the Cornell box ------------------------------------------------------------------------

CORNELL_CAMERA = {"eye": [0, 1, 3.9], "target": [0, 1, 0], "up": [0, 1, 0],
                  "yfov_deg": 39.3, "aspect": 1.0}


def parse_mtl(path):
    mats, cur = {}, None
    with open(path) as f:
        for raw in f:
            line = raw.split("#", 1)[0].strip()
            if not line:
                continue
            key, *rest = line.split()
            if key == "newmtl":
                cur = mats.setdefault(rest[0], {})
            elif cur is not None and key in ("Kd", "Ks", "Ke"):
                cur[key] = [float(x) for x in rest[:3]]
            elif cur is not None and key == "Ns":
                cur[key] = float(rest[0])
    return mats


def parse_obj_groups(path):
    """Fan-triangulated faces per `usemtl` material, as tobj (veach's OBJ parser) does."""
    verts, groups, cur = [], {}, None
    with open(path) as f:
        for raw in f:
            line = raw.split("#", 1)[0].strip()
            if not line:
                continue
            key, *rest = line.split()
            if key == "v":
                verts.append([float(x) for x in rest[:3]])
            elif key == "usemtl":
                cur = rest[0]
                groups.setdefault(cur, [])
            elif key == "f":
                idx = []
                for tok in rest:
                    i = int(tok.split("/")[0])
                    idx.append(i - 1 if i > 0 else len(verts) + i)
                for k in range(1, len(idx) - 1):
                    groups[cur].append([verts[idx[0]], verts[idx[k]], verts[idx[k + 1]]])
    return groups


def make_cornell():
    base = os.path.join(ROOT, "assets", "cornell-box")
    mats = parse_mtl(os.path.join(base, "CornellBox-Original.mtl"))
    groups = parse_obj_groups(os.path.join(base, "CornellBox-Original.obj"))
    for name, m in mats.items():
        # veach's OBJ mapping (crates/scene/src/obj_loader.rs): Ks > 0 → Ward, else Lambert Kd.
        assert max(m.get("Ks", [0, 0, 0])) == 0, f"{name} is not diffuse; the twin assumes so"

    with open(os.path.join(HERE, "cornell.toml"), "w", newline="\n") as f:
        f.write("# The Cornell box (assets/cornell-box/CornellBox-Original.obj, unchanged) with the\n"
                "# camera of assets/cornell-box/scene.toml made explicit here, so that this file and\n"
                "# its Mitsuba twin cornell.xml pin the same camera. Generated by make_scenes.py.\n\n")
        f.write(toml_camera(CORNELL_CAMERA))
        f.write('\n[[shapes]]\ntype = "mesh"\nfile = "../../assets/cornell-box/CornellBox-Original.obj"\n')

    lines = []
    for name, tris in groups.items():
        m = mats[name]
        verts, faces = [], []
        for t in tris:
            faces.append([len(verts), len(verts) + 1, len(verts) + 2])
            verts += t
        fname = f"cornell_{name}.obj"
        write_obj(os.path.join(MESHES, fname), verts, faces,
                  [f"group '{name}' of assets/cornell-box/CornellBox-Original.obj, fan-triangulated "
                   "as tobj does (make_scenes.py)"])
        emit = ""
        ke = m.get("Ke", [0, 0, 0])
        if max(ke) > 0:
            emit = f"""        <emitter type="area">
            <rgb name="radiance" value="{vec(ke)}"/>
        </emitter>
"""
        lines.append(f"""    <shape type="obj">
        <string name="filename" value="meshes/{fname}"/>
        <boolean name="face_normals" value="true"/>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <rgb name="reflectance" value="{vec(m['Kd'])}"/>
            </bsdf>
        </bsdf>
{emit}    </shape>
""")
    integrator = """    <default name="max_depth" value="-1"/>
    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
    </integrator>
"""
    comment = ("Mitsuba 3 twin of benches/mitsuba/cornell.toml (McGuire's CornellBox-Original, every\n"
               "material the MTL's Kd as a two-sided diffuse, the light's Ke as a one-sided area\n"
               "emitter on the light quad), box filter. The path integrator (max_depth -1: unbounded,\n"
               "Russian roulette from depth 5, Mitsuba's default); cornell.py passes the direct\n"
               "integrator to mi.render for the direct-lighting check.")
    with open(os.path.join(HERE, "cornell.xml"), "w", newline="\n") as f:
        f.write(xml_header(comment, integrator, 128, 128, 1024))
        f.write(sensor_xml(CORNELL_CAMERA, 128, 128))
        f.write("".join(lines))
        f.write("</scene>\n")


if __name__ == "__main__":
    make_mis()
    make_cornell()
    print("wrote assets/veach-mis-tess/, benches/mitsuba/*.toml, *.xml, meshes/")
