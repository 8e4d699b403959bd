//! The veach-mis scene: four sphere lights of equal power and very different radii, and four
//! plates each tilted so that the camera sees every light reflected in it.

mod common;

use common::*;
use glam::Vec3;
use veach_scene::{Light, LoadOptions, MaterialModel};

/// Ray–parallelogram intersection distance (corner c, edges e1, e2).
fn hit_quad(o: Vec3, d: Vec3, c: Vec3, e1: Vec3, e2: Vec3) -> Option<f32> {
    let n = e1.cross(e2);
    let den = d.dot(n);
    if den.abs() < 1e-9 {
        return None;
    }
    let t = (c - o).dot(n) / den;
    if t <= 1e-4 {
        return None;
    }
    let p = o + d * t - c;
    let (u, v) = (
        p.dot(e1) / e1.length_squared(),
        p.dot(e2) / e2.length_squared(),
    );
    ((0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v)).then_some(t)
}

#[test]
fn veach_mis_scene() {
    let s = load(&asset("veach-mis/scene.toml"), &LoadOptions::default());
    println!("veach-mis/scene.toml:\n{}", s.summary());

    // Four sphere lights, equal power, radii spanning at least 25×.
    let spheres: Vec<_> = s
        .lights
        .iter()
        .filter_map(|l| match l {
            Light::Sphere(x) => Some(x),
            _ => None,
        })
        .collect();
    assert_eq!(spheres.len(), 4);
    assert_eq!(s.lights.len(), 4);
    let p0 = spheres[0].power();
    for l in &spheres {
        assert!((l.power() - p0).abs() <= 1e-5 * p0, "{} vs {p0}", l.power());
    }
    let rmin = spheres
        .iter()
        .map(|l| l.radius())
        .fold(f32::INFINITY, f32::min);
    let rmax = spheres.iter().map(|l| l.radius()).fold(0.0, f32::max);
    assert!(rmax / rmin >= 25.0);
    // The light spheres are visible geometry.
    assert_eq!(s.spheres.len(), 4);
    assert!(s.spheres.iter().all(|sp| sp.light.is_some()));

    // The plates: Ward quads (two triangles each), with α 0.2, 0.05, 0.01, 0.005.
    let cam = &s.cameras[0];
    let mut plates = Vec::new();
    for pair in s.triangles.chunks(2).zip(s.triangle_info.chunks(2)) {
        let (t, info) = pair;
        if let MaterialModel::Ward { alpha_x, .. } = s.materials[info[0].material as usize].model {
            // Triangles (c, c+e1, c+e1+e2), (c, c+e1+e2, c+e2).
            let c = t[0][0];
            let e1 = t[0][1] - c;
            let e2 = t[1][2] - c;
            plates.push((alpha_x, c, e1, e2));
        }
    }
    let mut alphas: Vec<f32> = plates.iter().map(|p| p.0).collect();
    alphas.sort_by(f32::total_cmp);
    assert_eq!(alphas, vec![0.005, 0.01, 0.05, 0.2]);

    let row_y = spheres[0].center().y;
    let row_z = spheres[0].center().z;
    assert!(
        spheres
            .iter()
            .all(|l| l.center().y == row_y && l.center().z == row_z)
    );
    for &(alpha, c, e1, e2) in &plates {
        let center = c + 0.5 * (e1 + e2);
        let n = e1.cross(e2).normalize();
        // The camera sees the plate's front face.
        let d = (center - cam.position).normalize();
        assert!(
            d.dot(n) < 0.0,
            "α={alpha}: plate faces away from the camera"
        );
        // Its mirror direction from the camera passes through the light row (the x-parallel
        // line y = row_y, z = row_z).
        let r = d - 2.0 * d.dot(n) * n;
        let t = -((center.y - row_y) * r.y + (center.z - row_z) * r.z) / (r.y * r.y + r.z * r.z);
        let q = center + r * t;
        assert!(
            t > 0.0 && (q.y - row_y).abs() < 1e-3 && (q.z - row_z).abs() < 1e-3,
            "α={alpha}: mirror ray passes at {q}"
        );
        // Each light's mirror image: where the ray from the mirrored camera to the light
        // crosses the plate lies inside the plate, and nothing blocks the camera → plate →
        // light path.
        let cm = cam.position - 2.0 * (cam.position - center).dot(n) * n;
        for l in &spheres {
            let dl = l.center() - cm;
            let tt = (center - cm).dot(n) / dl.dot(n);
            let hit = cm + dl * tt;
            let lp = hit - c;
            let (u, v) = (
                lp.dot(e1) / e1.length_squared(),
                lp.dot(e2) / e2.length_squared(),
            );
            assert!(
                (0.05..=0.95).contains(&u) && (0.0..=1.0).contains(&v),
                "α={alpha}: light at {} reflects at u={u}, v={v}",
                l.center()
            );
            let to_hit = hit - cam.position;
            let to_light = l.center() - hit;
            for &(other, oc, oe1, oe2) in &plates {
                if other == alpha {
                    continue;
                }
                if let Some(th) = hit_quad(cam.position, to_hit.normalize(), oc, oe1, oe2) {
                    assert!(
                        th > to_hit.length(),
                        "camera ray to α={alpha} blocked by α={other}"
                    );
                }
                if let Some(th) = hit_quad(hit, to_light.normalize(), oc, oe1, oe2) {
                    assert!(
                        th > to_light.length(),
                        "α={alpha} → light blocked by α={other}"
                    );
                }
            }
            // ... and it projects into the image.
            let ndc = |p: Vec3| {
                let v = p - cam.position;
                let z = v.dot(cam.forward);
                let tn = (0.5 * cam.yfov).tan();
                (
                    v.dot(cam.right()) / (z * tn * cam.aspect_or(1.0)),
                    v.dot(cam.up) / (z * tn),
                )
            };
            let (x, y) = ndc(hit);
            assert!(
                x.abs() < 1.0 && y.abs() < 1.0,
                "reflection off-screen at ({x}, {y})"
            );
            let (x, y) = ndc(l.center());
            assert!(
                x.abs() < 1.0 && y.abs() < 1.0,
                "light off-screen at ({x}, {y})"
            );
        }
    }
}
