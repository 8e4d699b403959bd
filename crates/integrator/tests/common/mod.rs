//! A small analytic scene (rectangles, spheres, triangles) implementing `DirectScene`, so the
//! estimators are tested against closed forms without the loaders or the BVH.
#![allow(dead_code)]

use glam::{Vec2, Vec3};
use veach_bsdf::{Bsdf, Lambert};
use veach_integrator::{DirectScene, Film, SurfaceHit, SurfaceMaterial};
use veach_lights::{Light, LightSampler, SphereLight, TriangleLight, TriangleSampling};
use veach_sampling::stats::z_two_sided;

/// A shape of the test scene.
#[derive(Clone, Debug)]
pub enum Shape {
    /// The rectangle `center + a u + b v`, |a|, |b| ≤ 1 (u ⟂ v), normal u × v.
    Rect {
        center: Vec3,
        u: Vec3,
        v: Vec3,
        material: usize,
    },
    /// A sphere; emissive if `light` is set.
    Sphere {
        center: Vec3,
        radius: f32,
        light: Option<u32>,
        material: usize,
    },
    /// A triangle; emissive if `light` is set.
    Triangle {
        v: [Vec3; 3],
        light: Option<u32>,
        material: usize,
    },
}

/// The analytic scene.
pub struct TestScene {
    pub shapes: Vec<Shape>,
    pub materials: Vec<Bsdf>,
    pub lights: Vec<Light>,
    pub sampler: LightSampler,
    pub environment: Option<u32>,
}

impl TestScene {
    pub fn new(materials: Vec<Bsdf>) -> Self {
        TestScene {
            shapes: Vec::new(),
            materials: if materials.is_empty() {
                vec![Lambert::new(Vec3::ZERO).into()]
            } else {
                materials
            },
            lights: Vec::new(),
            sampler: LightSampler::uniform(1).unwrap(),
            environment: None,
        }
    }

    pub fn add_rect(&mut self, center: Vec3, u: Vec3, v: Vec3, material: usize) {
        self.shapes.push(Shape::Rect {
            center,
            u,
            v,
            material,
        });
    }

    pub fn add_sphere_light(&mut self, center: Vec3, radius: f32, radiance: Vec3) {
        let l = self.lights.len() as u32;
        self.lights
            .push(SphereLight::new(center, radius, radiance).unwrap().into());
        self.shapes.push(Shape::Sphere {
            center,
            radius,
            light: Some(l),
            material: 0,
        });
    }

    /// A one-sided quad light `corner + s e1 + t e2` emitting toward e1 × e2.
    pub fn add_quad_light(
        &mut self,
        corner: Vec3,
        e1: Vec3,
        e2: Vec3,
        radiance: Vec3,
        sampling: TriangleSampling,
    ) {
        let tris = [
            [corner, corner + e1, corner + e1 + e2],
            [corner, corner + e1 + e2, corner + e2],
        ];
        for v in tris {
            self.add_triangle_light(v, radiance, sampling);
        }
    }

    /// A one-sided triangle light emitting toward (v₁ − v₀) × (v₂ − v₀).
    pub fn add_triangle_light(&mut self, v: [Vec3; 3], radiance: Vec3, sampling: TriangleSampling) {
        let l = self.lights.len() as u32;
        self.lights.push(
            TriangleLight::new(v, radiance, false, sampling)
                .unwrap()
                .into(),
        );
        self.shapes.push(Shape::Triangle {
            v,
            light: Some(l),
            material: 0,
        });
    }

    pub fn add_light(&mut self, light: Light) {
        if light.is_environment() {
            self.environment = Some(self.lights.len() as u32);
        }
        self.lights.push(light);
    }

    /// Call after adding lights: power-proportional selection.
    pub fn finish(mut self) -> Self {
        self.sampler = LightSampler::power(&self.lights).expect("a light");
        self
    }

    /// The hit of the ray with shape `index` alone, ignoring every other shape (e.g. to shade a
    /// point of a plane that lies inside or under an emitter).
    pub fn intersect_shape(&self, index: usize, origin: Vec3, dir: Vec3) -> Option<SurfaceHit> {
        self.hit_shape(index, origin, dir)
    }

    fn hit_shape(&self, index: usize, o: Vec3, d: Vec3) -> Option<SurfaceHit> {
        match &self.shapes[index] {
            Shape::Rect { center, u, v, .. } => {
                let n = u.cross(*v).normalize();
                let denom = d.dot(n);
                if denom == 0.0 {
                    return None;
                }
                let t = (*center - o).dot(n) / denom;
                if !(t > 0.0) {
                    return None;
                }
                let p = o + t * d;
                let a = (p - *center).dot(*u) / u.length_squared();
                let b = (p - *center).dot(*v) / v.length_squared();
                (a.abs() <= 1.0 && b.abs() <= 1.0).then_some(SurfaceHit {
                    t,
                    p,
                    ng: n,
                    light: None,
                    primitive: index as u32,
                    uv: Vec2::new(a, b),
                })
            }
            Shape::Sphere {
                center,
                radius,
                light,
                ..
            } => {
                // Numerically careful ray–sphere (pbrt-v4 / Ray Tracing Gems ch. 7).
                let f = o - *center;
                let b = -f.dot(d);
                let c = f.length_squared() - radius * radius;
                let l = f + b * d;
                let disc = radius * radius - l.length_squared();
                if disc < 0.0 {
                    return None;
                }
                let q = b + b.signum() * disc.sqrt();
                let (t0, t1) = if q == 0.0 { (0.0, 0.0) } else { (c / q, q) };
                let (t0, t1) = if t0 > t1 { (t1, t0) } else { (t0, t1) };
                let t = if t0 > 0.0 {
                    t0
                } else if t1 > 0.0 {
                    t1
                } else {
                    return None;
                };
                let p = o + t * d;
                let n = (p - *center).normalize();
                Some(SurfaceHit {
                    t,
                    p: *center + n * *radius,
                    ng: n,
                    light: *light,
                    primitive: index as u32,
                    uv: Vec2::ZERO,
                })
            }
            Shape::Triangle { v, light, .. } => {
                let (e1, e2) = (v[1] - v[0], v[2] - v[0]);
                let pv = d.cross(e2);
                let det = e1.dot(pv);
                if det == 0.0 {
                    return None;
                }
                let s = o - v[0];
                let b1 = s.dot(pv) / det;
                let q = s.cross(e1);
                let b2 = d.dot(q) / det;
                let t = e2.dot(q) / det;
                if b1 < 0.0 || b2 < 0.0 || b1 + b2 > 1.0 || !(t > 0.0) {
                    return None;
                }
                let p = v[0] * (1.0 - b1 - b2) + v[1] * b1 + v[2] * b2;
                Some(SurfaceHit {
                    t,
                    p,
                    ng: e1.cross(e2).normalize(),
                    light: *light,
                    primitive: index as u32,
                    uv: Vec2::new(b1, b2),
                })
            }
        }
    }
}

impl DirectScene for TestScene {
    fn intersect(&self, origin: Vec3, dir: Vec3) -> Option<SurfaceHit> {
        (0..self.shapes.len())
            .filter_map(|i| self.hit_shape(i, origin, dir))
            .min_by(|a, b| a.t.total_cmp(&b.t))
    }

    fn occluded(&self, origin: Vec3, dir: Vec3, t_max: f32) -> bool {
        (0..self.shapes.len()).any(|i| self.hit_shape(i, origin, dir).is_some_and(|h| h.t < t_max))
    }

    fn lights(&self) -> &[Light] {
        &self.lights
    }

    fn light_sampler(&self) -> &LightSampler {
        &self.sampler
    }

    fn environment(&self) -> Option<u32> {
        self.environment
    }

    fn surface(&self, hit: &SurfaceHit) -> SurfaceMaterial {
        let m = match &self.shapes[hit.primitive as usize] {
            Shape::Rect { material, .. }
            | Shape::Sphere { material, .. }
            | Shape::Triangle { material, .. } => *material,
        };
        SurfaceMaterial {
            bsdf: self.materials[m],
            ns: hit.ng,
        }
    }
}

/// The luminance of an estimate as the f64 the tests' statistics run on
/// ([`veach_sampling::luminance`], the one definition, widened).
pub fn lum(c: Vec3) -> f64 {
    veach_sampling::luminance(c) as f64
}

/// Means of `block × block` pixel blocks of a film (luminance) and their standard errors.
pub fn blocks(f: &Film, block: u32) -> Vec<(f64, f64)> {
    let (w, h) = (f.width, f.height);
    let mut out = Vec::new();
    for by in 0..h / block {
        for bx in 0..w / block {
            let (mut m, mut v) = (0.0, 0.0);
            for y in by * block..(by + 1) * block {
                for x in bx * block..(bx + 1) * block {
                    let p = f.pixel(x, y);
                    m += lum(p.mean);
                    v += lum(p.variance_of_mean());
                }
            }
            let n = (block * block) as f64;
            out.push((m / n, v.sqrt() / n));
        }
    }
    out
}

/// The largest |z| between two films' block means ([`blocks`]), and its block.
pub fn worst_z(test: &Film, reference: &Film, block: u32) -> (f64, usize) {
    let (t, r) = (blocks(test, block), blocks(reference, block));
    let mut worst = (0.0, 0);
    for (i, ((mt, st), (mr, sr))) in t.iter().zip(&r).enumerate() {
        // A rounding allowance of 1e-6 (matters only for blocks without variance).
        let z = z_two_sided(mt - mr, (st * st + sr * sr).sqrt(), 1e-6);
        if z > worst.0 {
            worst = (z, i);
        }
    }
    worst
}
