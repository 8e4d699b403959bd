//! Helpers shared by the integration tests: exact (f64) ray intersection with the test lights,
//! so that a pdf closure can find the `p_light` that `pdf_li` needs, and f64 reference solid
//! angles.

#![allow(dead_code)]

use glam::{DVec3, Vec3};
use veach_lights::{Light, LightSample, ShadingPoint};

/// The nearest hit t > 0 of the ray `o + t w` with the triangle `v` (Möller–Trumbore in f64,
/// both faces), or `None`.
pub fn ray_triangle(o: Vec3, w: Vec3, v: &[Vec3; 3]) -> Option<Vec3> {
    let (o, w) = (o.as_dvec3(), w.as_dvec3());
    let (v0, v1, v2) = (v[0].as_dvec3(), v[1].as_dvec3(), v[2].as_dvec3());
    let e1 = v1 - v0;
    let e2 = v2 - v0;
    let s1 = w.cross(e2);
    let det = s1.dot(e1);
    if det == 0.0 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - v0;
    let b1 = s.dot(s1) * inv;
    let s2 = s.cross(e1);
    let b2 = w.dot(s2) * inv;
    let t = e2.dot(s2) * inv;
    if b1 < 0.0 || b2 < 0.0 || b1 + b2 > 1.0 || t <= 0.0 {
        return None;
    }
    Some((o + w * t).as_vec3())
}

/// The nearest hit t > 0 of the ray `o + t w` with the sphere (f64), or `None`.
pub fn ray_sphere(o: Vec3, w: Vec3, center: Vec3, radius: f32) -> Option<Vec3> {
    let (o, w) = (o.as_dvec3(), w.as_dvec3().normalize());
    let c = center.as_dvec3();
    let r = radius as f64;
    // Numerically careful form (pbrt-v4): the squared distance from the centre to the line.
    let oc = o - c;
    let b = oc.dot(w);
    let perp = oc - w * b;
    let disc = r * r - perp.length_squared();
    if disc < 0.0 {
        return None;
    }
    let root = disc.sqrt();
    let (t0, t1) = (-b - root, -b + root);
    let t = if t0 > 0.0 {
        t0
    } else if t1 > 0.0 {
        t1
    } else {
        return None;
    };
    Some((o + w * t).as_vec3())
}

/// Where the ray from `sp` along `w` hits `light` (for lights at infinity: a far point).
pub fn hit(light: &Light, sp: &ShadingPoint, w: Vec3) -> Option<Vec3> {
    match light {
        Light::Triangle(t) => ray_triangle(sp.p, w, t.vertices()),
        Light::Sphere(s) => ray_sphere(sp.p, w, s.center(), s.radius()),
        Light::Environment(_) => Some(sp.p + w * 1e3),
        _ => None,
    }
}

/// The solid-angle pdf of `light.sample_li` at `w`, found as an integrator would: intersect,
/// then `pdf_li`; 0 where the ray misses.
pub fn pdf_of(light: &Light, sp: &ShadingPoint, w: Vec3) -> f64 {
    match hit(light, sp, w) {
        Some(p) => light.pdf_li(sp, w, p).value() as f64,
        None => 0.0,
    }
}

/// Van Oosterom & Strackee's solid angle in f64 (the reference).
pub fn triangle_solid_angle_f64(p: Vec3, v: &[Vec3; 3]) -> f64 {
    let p = p.as_dvec3();
    let a = (v[0].as_dvec3() - p).normalize();
    let b = (v[1].as_dvec3() - p).normalize();
    let c = (v[2].as_dvec3() - p).normalize();
    let num = a.dot(b.cross(c)).abs();
    let den = 1.0 + a.dot(b) + b.dot(c) + c.dot(a);
    2.0 * num.atan2(den)
}

/// The exact solid angle of a sphere seen from outside, `2π (1 − cos θmax)`, with
/// `1 − cos θmax = sin²θmax / (1 + cos θmax)` in f64.
pub fn sphere_solid_angle_f64(p: Vec3, center: Vec3, radius: f32) -> f64 {
    let d = (center.as_dvec3() - p.as_dvec3()).length();
    let s2 = (radius as f64 / d).powi(2);
    2.0 * std::f64::consts::PI * s2 / (1.0 + (1.0 - s2).sqrt())
}

/// Angle (rad) between unit-ish vectors, accurate for tiny angles.
pub fn angle_between(a: DVec3, b: DVec3) -> f64 {
    let (a, b) = (a.normalize(), b.normalize());
    a.cross(b).length().atan2(a.dot(b))
}

/// True when every field of the sample is finite (distance may be +∞ for lights at infinity)
/// and its density, if any, is positive and finite.
pub fn sample_is_sane(s: &LightSample) -> bool {
    let pdf_ok = match s.pdf {
        veach_lights::LightPdf::SolidAngle(p) => p.is_positive(),
        veach_lights::LightPdf::Delta => true,
    };
    s.wi.is_finite()
        && (s.wi.length() - 1.0).abs() < 1e-4
        && (s.distance.is_finite() || s.distance == f32::INFINITY)
        && s.distance > 0.0
        && s.p.is_finite()
        && s.n.is_finite()
        && s.li.is_finite()
        && s.li.min_element() >= 0.0
        && pdf_ok
}
