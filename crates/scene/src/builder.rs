//! The accumulator the loaders write into, and the step that turns it into a [`Scene`].

use std::time::Instant;

use glam::{Mat3, Mat4, Vec2, Vec3};
use veach_lights::{ConstantEnvironment, DirectionalLight, Light, SphereLight, TriangleLight};

use crate::{
    Camera, LoadOptions, LoadStats, Material, Scene, SceneError, Sphere, Texture, TriangleInfo,
};

/// The most triangles a scene may have (about 13 GiB of triangle data): a bound on what a
/// file can make the loader allocate.
pub(crate) const MAX_TRIANGLES: usize = 1 << 27;

/// An affine transform with what is needed to carry positions, normals and winding.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Xform {
    /// Object to world.
    pub m: Mat4,
    /// Inverse transpose of the linear part (for normals).
    pub normal: Mat3,
    /// True if the linear part has a negative determinant (winding must be flipped so that
    /// counter-clockwise stays the front face).
    pub flips: bool,
}

impl Xform {
    pub(crate) const IDENTITY: Xform = Xform {
        m: Mat4::IDENTITY,
        normal: Mat3::IDENTITY,
        flips: false,
    };

    /// The transform `m` (its inverse-transpose is the zero matrix if `m` is singular, so
    /// that normals fall back to the face normal).
    pub(crate) fn new(m: Mat4) -> Self {
        let lin = Mat3::from_mat4(m);
        let det = lin.determinant();
        let normal = if det != 0.0 && det.is_finite() {
            lin.inverse().transpose()
        } else {
            Mat3::ZERO
        };
        Xform {
            m,
            normal,
            flips: det < 0.0,
        }
    }

    #[inline]
    pub(crate) fn point(&self, p: Vec3) -> Vec3 {
        self.m.transform_point3(p)
    }

    #[inline]
    pub(crate) fn normal(&self, n: Vec3) -> Vec3 {
        self.normal * n
    }
}

/// One triangle as a loader hands it over, in object space.
pub(crate) struct RawTriangle {
    pub p: [Vec3; 3],
    pub n: Option<[Vec3; 3]>,
    pub uv: [[Vec2; 3]; 2],
}

/// What the loaders accumulate.
pub(crate) struct Builder<'o> {
    pub options: &'o LoadOptions,
    pub triangles: Vec<[Vec3; 3]>,
    pub info: Vec<TriangleInfo>,
    /// Per triangle: emitted radiance and whether both faces emit.
    pub emission: Vec<(Vec3, bool)>,
    pub spheres: Vec<Sphere>,
    /// Per sphere: emitted radiance.
    pub sphere_emission: Vec<Vec3>,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    /// Lights that need nothing from the rest of the scene (point, spot).
    pub lights: Vec<Light>,
    /// Directional lights (direction of travel, irradiance): they need the scene radius.
    pub directional: Vec<(Vec3, Vec3)>,
    /// Constant environments (radiance): they need the scene radius.
    pub environments: Vec<Vec3>,
    /// The scene file's environment map (TOML `[environment]`): it needs the scene radius.
    pub environment_map: Option<crate::EnvironmentOptions>,
    pub cameras: Vec<Camera>,
    pub degenerate: usize,
    /// Triangles the loaders have processed, kept or dropped ([`Builder::count_work`]).
    processed: usize,
    pub skipped_primitives: usize,
    pub warnings: Vec<String>,
    default_material: Option<u32>,
    emitter_material: Option<u32>,
}

impl<'o> Builder<'o> {
    pub(crate) fn new(options: &'o LoadOptions) -> Self {
        Builder {
            options,
            triangles: Vec::new(),
            info: Vec::new(),
            emission: Vec::new(),
            spheres: Vec::new(),
            sphere_emission: Vec::new(),
            materials: Vec::new(),
            textures: Vec::new(),
            lights: Vec::new(),
            directional: Vec::new(),
            environments: Vec::new(),
            environment_map: None,
            cameras: Vec::new(),
            degenerate: 0,
            processed: 0,
            skipped_primitives: 0,
            warnings: Vec::new(),
            default_material: None,
            emitter_material: None,
        }
    }

    /// Records a warning (prefixed by the file it is about).
    pub(crate) fn warn(&mut self, path: &str, message: impl AsRef<str>) {
        let w = format!("{path}: {}", message.as_ref());
        if !self.warnings.contains(&w) {
            self.warnings.push(w);
        }
    }

    pub(crate) fn add_material(&mut self, m: Material) -> u32 {
        self.materials.push(m);
        (self.materials.len() - 1) as u32
    }

    /// The shared grey Lambertian material.
    pub(crate) fn default_material(&mut self) -> u32 {
        if let Some(i) = self.default_material {
            return i;
        }
        let i = self.add_material(Material::default_grey());
        self.default_material = Some(i);
        i
    }

    /// The shared black material of declared emitters.
    pub(crate) fn emitter_material(&mut self) -> u32 {
        if let Some(i) = self.emitter_material {
            return i;
        }
        let i = self.add_material(Material::black_emitter());
        self.emitter_material = Some(i);
        i
    }

    /// An error unless `extra` more triangles fit under [`MAX_TRIANGLES`].
    pub(crate) fn check_capacity(&self, path: &str, extra: usize) -> Result<(), SceneError> {
        if self.triangles.len().saturating_add(extra) > MAX_TRIANGLES {
            return Err(SceneError::invalid(
                path,
                format!("more than {MAX_TRIANGLES} triangles"),
            ));
        }
        Ok(())
    }

    /// Counts `extra` triangles that a loader is about to process, kept or dropped as
    /// degenerate, and fails once a file has made it process more than [`MAX_TRIANGLES`]. This
    /// bounds the work of a file, which [`Builder::check_capacity`] alone does not: a small glTF
    /// file can instantiate a large mesh of degenerate triangles (all dropped, so never
    /// counted there) from many nodes or instances.
    pub(crate) fn count_work(&mut self, path: &str, extra: usize) -> Result<(), SceneError> {
        self.processed = self.processed.saturating_add(extra);
        if self.processed > MAX_TRIANGLES {
            return Err(SceneError::invalid(
                path,
                format!(
                    "more than {MAX_TRIANGLES} triangles (counting the instances of each mesh \
                     and the degenerate triangles that would be dropped)"
                ),
            ));
        }
        Ok(())
    }

    /// Transforms and adds a triangle; drops (and counts) it if it is degenerate or not
    /// finite. Returns the index of the added triangle.
    ///
    /// Shading normals: the transformed file normals, normalised; any that are missing, zero
    /// or not finite become the flat face normal. `emission` is cleaned (negative and
    /// non-finite channels → 0).
    pub(crate) fn push_triangle(
        &mut self,
        xf: &Xform,
        t: &RawTriangle,
        material: u32,
        emission: Vec3,
        two_sided: bool,
    ) -> Option<usize> {
        let mut p = t.p.map(|v| xf.point(v));
        let mut n = t.n.map(|ns| ns.map(|v| xf.normal(v)));
        let mut uv = t.uv;
        if xf.flips {
            p.swap(1, 2);
            if let Some(ns) = n.as_mut() {
                ns.swap(1, 2);
            }
            for set in uv.iter_mut() {
                set.swap(1, 2);
            }
        }
        let Some(face) = face_normal(&p) else {
            self.degenerate += 1;
            return None;
        };
        let normals = match n {
            Some(ns) => ns.map(|v| match v.try_normalize() {
                Some(u) => u,
                None => face,
            }),
            None => [face; 3],
        };
        let uv = uv.map(|set| set.map(|c| if c.is_finite() { c } else { Vec2::ZERO }));
        let clean = |x: f32| if x.is_finite() && x > 0.0 { x } else { 0.0 };
        let emission = Vec3::new(clean(emission.x), clean(emission.y), clean(emission.z));
        self.triangles.push(p);
        self.info.push(TriangleInfo {
            normals,
            uvs: uv,
            material,
            light: None,
        });
        self.emission.push((emission, two_sided));
        Some(self.triangles.len() - 1)
    }

    /// Adds an analytic sphere (dropped and counted if its centre or radius is not finite or
    /// the radius not positive). Returns its index.
    pub(crate) fn push_sphere(
        &mut self,
        center: Vec3,
        radius: f32,
        material: u32,
        emission: Vec3,
    ) -> Option<usize> {
        if !(center.is_finite() && radius > 0.0 && radius.is_finite()) {
            self.degenerate += 1;
            return None;
        }
        self.spheres.push(Sphere {
            center,
            radius,
            material,
            light: None,
        });
        self.sphere_emission.push(emission);
        Some(self.spheres.len() - 1)
    }

    /// Bounding box of the geometry; `None` for a scene without geometry.
    fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for t in &self.triangles {
            for v in t {
                lo = lo.min(*v);
                hi = hi.max(*v);
            }
        }
        for s in &self.spheres {
            lo = lo.min(s.center - Vec3::splat(s.radius));
            hi = hi.max(s.center + Vec3::splat(s.radius));
        }
        (lo.cmple(hi).all() && lo.is_finite() && hi.is_finite()).then_some((lo, hi))
    }

    /// Builds the scene: creates the lights of emissive triangles and spheres and those that
    /// need the scene's extent, adds the sky of [`LoadOptions::sky`], frames a camera if there
    /// is none, and warns if nothing lights the scene.
    pub(crate) fn finish(mut self, path: &str, start: Instant) -> Result<Scene, SceneError> {
        let bounds = self.bounds();
        let scene_radius = crate::scene_radius(bounds.unwrap_or((Vec3::ZERO, Vec3::ZERO)));
        // A light whose power overflows f32 (finite intensity or radiance, but huge, or over a
        // huge area) would never be chosen by power-proportional light sampling: it is dropped
        // with a warning instead of being kept as a light that silently does nothing.
        let finite = |l: &Light| l.power().is_finite();
        let mut overflowing = 0usize;
        let mut lights = Vec::new();
        let mut warnings = Vec::new();
        let environment_map = crate::env_map::choose(
            self.options,
            self.environment_map.take(),
            &mut self.environments,
            path,
            &mut |w| warnings.push(w),
        )?;
        for w in warnings {
            self.warn(path, w);
        }
        if let Some(env) = environment_map {
            let l = Light::from(crate::load_environment_map(&env, scene_radius)?);
            if finite(&l) {
                lights.push(l);
            } else {
                overflowing += 1;
            }
        }
        let declared = std::mem::take(&mut self.lights)
            .into_iter()
            .chain(
                std::mem::take(&mut self.directional)
                    .into_iter()
                    .map(|(dir, e)| DirectionalLight::new(dir, e, scene_radius).into()),
            )
            .chain(
                std::mem::take(&mut self.environments)
                    .into_iter()
                    .map(|l| ConstantEnvironment::new(l, scene_radius).into()),
            );
        for l in declared {
            if finite(&l) {
                lights.push(l);
            } else {
                overflowing += 1;
            }
        }
        for (s, e) in self.spheres.iter_mut().zip(&self.sphere_emission) {
            if let Some(l) = SphereLight::new(s.center, s.radius, *e) {
                let l = Light::from(l);
                if finite(&l) {
                    s.light = Some(lights.len() as u32);
                    lights.push(l);
                } else {
                    overflowing += 1;
                }
            }
        }
        let sampling = self.options.triangle_sampling;
        for ((t, info), (e, two_sided)) in self
            .triangles
            .iter()
            .zip(&mut self.info)
            .zip(&self.emission)
        {
            if e.max_element() > 0.0 {
                if let Some(l) = TriangleLight::new(*t, *e, *two_sided, sampling) {
                    let l = Light::from(l);
                    if finite(&l) {
                        info.light = Some(lights.len() as u32);
                        lights.push(l);
                    } else {
                        overflowing += 1;
                    }
                }
            }
        }
        if overflowing > 0 {
            self.warn(
                path,
                format!("dropped {overflowing} light(s) whose power overflows f32"),
            );
        }
        let bounds = bounds.unwrap_or((Vec3::ZERO, Vec3::ZERO));
        if self.cameras.is_empty() {
            self.cameras
                .push(Camera::frame_bounds(bounds, self.options.default_aspect));
        }
        if self.degenerate > 0 {
            let n = self.degenerate;
            self.warn(
                path,
                format!("dropped {n} degenerate or non-finite primitive(s)"),
            );
        }
        let mut scene = Scene {
            triangles: self.triangles,
            triangle_info: self.info,
            spheres: self.spheres,
            materials: self.materials,
            textures: self.textures,
            lights,
            cameras: self.cameras,
            bounds,
            stats: LoadStats {
                degenerate_triangles: self.degenerate,
                skipped_primitives: self.skipped_primitives,
                load_time: start.elapsed(),
                warnings: self.warnings,
            },
        };
        if let Some(sky) = self.options.sky {
            scene.add_sky(sky);
        }
        if !scene.has_lights() {
            scene.stats.warnings.push(format!(
                "{path}: the scene has no light source (nothing in it emits light)"
            ));
        }
        Ok(scene)
    }
}

/// Unit normal `(v1 − v0) × (v2 − v0)` of a triangle; `None` if a vertex is not finite or the
/// triangle is degenerate (twice its area at most 10⁻⁷ times its longest edge squared, i.e. the
/// sine of its largest angle is below ~10⁻⁷, the resolution of f32).
pub(crate) fn face_normal(p: &[Vec3; 3]) -> Option<Vec3> {
    if !p.iter().all(|v| v.is_finite()) {
        return None;
    }
    let e1 = p[1] - p[0];
    let e2 = p[2] - p[0];
    let e3 = p[2] - p[1];
    let c = e1.cross(e2);
    let area2 = c.length();
    let longest = e1
        .length_squared()
        .max(e2.length_squared())
        .max(e3.length_squared());
    if !(area2.is_finite() && longest.is_finite() && area2 > 1e-7 * longest && area2 > 0.0) {
        return None;
    }
    c.try_normalize()
}
