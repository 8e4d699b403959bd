//! An image-based environment: radiance at infinity from an equirectangular (latitude–longitude)
//! RGB image, importance-sampled by a piecewise-constant 2-D distribution over its texels
//! (pbrt-v3's `InfiniteAreaLight`: Pharr, Jakob & Humphreys, *Physically Based Rendering*, 3rd
//! ed., §14.2.4 "Infinite Area Lights").
//!
//! ## Direction convention
//! veach's world is glTF's: right-handed, +Y up. For an image `W × H` texels, column 0 at the
//! left and row 0 at the top (the order in which `.hdr` and `.exr` files store their scanlines),
//! image coordinates `u = (x + ½)/W`, `v = (y + ½)/H` for texel (x, y) map to the direction
//!
//! ```text
//! θ = π v              (polar angle from +Y: the top row looks up)
//! φ = 2π (u − ½)       (azimuth from +X toward +Z)
//! d = (sin θ cos φ, cos θ, sin θ sin φ)
//! ```
//!
//! so that **the centre of the image looks along +X**, the point a quarter of the width from
//! the left along −Z (where a default glTF camera looks), three quarters along +Z, and the left
//! and right edges along −X; moving left in the image is a positive (right-handed) rotation
//! about +Y. This is three.js's `equirectUv` (`u = atan2(z, x)/2π + ½`,
//! `v = asin(y)/π + ½` with its `flipY` textures, i.e. the top row is up), used for every
//! equirectangular `scene.background` and `scene.environment`; and it is Blender's: Cycles'
//! `direction_to_equirectangular` (`u = ½ − atan2(y, x)/2π` in Blender's Z-up frame, top row up)
//! puts the image centre at Blender +X and the quarter-width point at Blender +Y, which the glTF
//! exporter's axis change (Blender (x, y, z) → glTF (x, z, −y)) turns into +X and −Z. It is also
//! the convention the Khronos glTF IBL guidelines propose (KhronosGroup/glTF PR 1761: "the
//! center of the image is where the +X axis points, the top of the image is where the +Y axis
//! points, and moving left in the image is equivalent to a positive rotation about the Y axis").
//!
//! **Rotation** by α degrees turns the environment about +Y, right-handed (counter-clockwise
//! seen from above): what the unrotated map shows along d is seen along `R_y(α) d`. three.js's
//! `scene.backgroundRotation.y = α` (radians) and Blender's Mapping node of type *Texture* with
//! Z rotation α on the environment's vector input rotate the same way.
//!
//! ## Lookup
//! Nearest texel (box reconstruction): `Le(d)` is the texel whose cell holds `d`'s (u, v), the
//! same cell whose probability the density uses. Bilinear interpolation is not offered: it
//! would spread radiance into cells of zero probability next to bright ones (and change the
//! radiance within each cell), so that light sampling would no longer cover the whole of `Le`,
//! and its density would not be proportional to what it samples.
//!
//! ## Sampling and density
//! Texel (x, y) has weight `w = Y(L) · s̄_y`, with `Y` the Rec. 709 luminance and
//! `s̄_y = (cos θ₀ − cos θ₁) / (θ₁ − θ₀)` the mean of sin θ over the texel's row (θ₀ = π y/H,
//! θ₁ = π (y+1)/H): so `w ∝ Y(L) Ω` with Ω the texel's exact solid angle, and the polar rows,
//! whose centre pbrt-v3 weights by sin θ, keep their true share. (u, v) is drawn from the
//! [`PiecewiseConstant2D`] of these weights (a row by the marginal, then a column), uniform
//! within the texel, and turned into a direction by the mapping above, whose Jacobian is
//! `dω = sin θ dθ dφ = 2π² sin θ du dv`. The density with respect to solid angle is therefore
//!
//! ```text
//! p(ω) = p(u, v) / (2π² sin θ)
//! ```
//!
//! and 0 where sin θ = 0 (the two poles, a set of measure zero, where the mapping is singular:
//! such a sample is dropped). The density is positive wherever `Le` is not black (the weight
//! of a texel is 0 exactly when its luminance is, since the luminance of a non-negative colour
//! vanishes only for black), up to texels whose share of the total rounds to zero in the f32
//! CDF.

use crate::{LightPdf, LightSample, ShadingPoint, far_point, luminance, sanitize_radius};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;
use std::fmt;
use std::sync::Arc;
use veach_sampling::{PdfSolidAngle, PiecewiseConstant2D};

/// Why an [`EnvironmentMap`] could not be made.
#[derive(Clone, Debug, PartialEq)]
pub enum EnvironmentMapError {
    /// The image has no texel.
    Empty,
    /// `texels.len()` is not `width × height`.
    SizeMismatch {
        /// `width × height`.
        expected: usize,
        /// The number of texels given.
        got: usize,
    },
    /// A texel is NaN, infinite or negative (before or after scaling by the intensity).
    BadTexel {
        /// Column (0 = left).
        x: usize,
        /// Row (0 = top).
        y: usize,
        /// The texel's value.
        value: [f32; 3],
        /// "NaN", "infinite" or "negative".
        why: &'static str,
    },
    /// The intensity scale is negative or not finite.
    BadIntensity(f32),
    /// The rotation is not finite.
    BadRotation(f32),
}

impl fmt::Display for EnvironmentMapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EnvironmentMapError::Empty => write!(f, "the environment map has no texel"),
            EnvironmentMapError::SizeMismatch { expected, got } => {
                write!(f, "{got} texels given for an image of {expected}")
            }
            EnvironmentMapError::BadTexel { x, y, value, why } => write!(
                f,
                "texel ({x}, {y}) (column, row from the top left) is {why}: ({}, {}, {})",
                value[0], value[1], value[2]
            ),
            EnvironmentMapError::BadIntensity(s) => write!(
                f,
                "environment intensity {s} is not a finite non-negative number"
            ),
            EnvironmentMapError::BadRotation(r) => {
                write!(
                    f,
                    "environment rotation {r} is not a finite number of degrees"
                )
            }
        }
    }
}

impl std::error::Error for EnvironmentMapError {}

/// The image and its sampling distribution, shared between clones.
#[derive(PartialEq)]
struct MapData {
    width: usize,
    height: usize,
    /// Row-major, row 0 at the top (+Y), already scaled by the intensity.
    texels: Vec<Vec3>,
    /// `None` for a black map, which emits nothing and cannot be sampled.
    distribution: Option<PiecewiseConstant2D>,
    /// `∫ Y(Le(ω)) dω` over the sphere (sr · W m⁻² sr⁻¹).
    luminance_integral: f64,
}

/// Radiance at infinity from an equirectangular image, importance-sampled in proportion to
/// luminance × solid angle. See the [module documentation](self) for the direction convention,
/// the lookup and the density.
#[derive(Clone, PartialEq)]
pub struct EnvironmentMap {
    data: Arc<MapData>,
    rotation_degrees: f32,
    cos_rotation: f32,
    sin_rotation: f32,
    scene_radius: f32,
}

impl fmt::Debug for EnvironmentMap {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("EnvironmentMap")
            .field("width", &self.data.width)
            .field("height", &self.data.height)
            .field("rotation_degrees", &self.rotation_degrees)
            .field("scene_radius", &self.scene_radius)
            .field("luminance_integral", &self.data.luminance_integral)
            .finish_non_exhaustive()
    }
}

/// The polar-angle bounds (θ₀, θ₁) of row `y` of `height`.
#[inline]
fn row_theta(y: usize, height: usize) -> (f64, f64) {
    let h = height as f64;
    (
        std::f64::consts::PI * y as f64 / h,
        std::f64::consts::PI * (y + 1) as f64 / h,
    )
}

/// `cos θ₀ − cos θ₁ = 2 sin((θ₀+θ₁)/2) sin((θ₁−θ₀)/2)`, without cancellation.
#[inline]
fn cos_difference(t0: f64, t1: f64) -> f64 {
    2.0 * (0.5 * (t0 + t1)).sin() * (0.5 * (t1 - t0)).sin()
}

impl EnvironmentMap {
    /// The environment of the `width × height` image `texels` (row-major, row 0 at the top),
    /// each multiplied by `intensity`, turned by `rotation_degrees` about +Y. `scene_radius`
    /// (radius of the scene's bounding sphere; 1 if not positive and finite) is used for the
    /// power and the stand-in sample position. Any size is accepted (a lat-long image is 2:1;
    /// the loaders check that). A map that is black everywhere is valid: it emits nothing and
    /// [`EnvironmentMap::sample_li`] returns `None`.
    ///
    /// Fails for an empty image, a texel count that is not `width × height`, a NaN, infinite or
    /// negative texel (also after scaling), a negative or non-finite intensity, or a non-finite
    /// rotation.
    pub fn new(
        width: usize,
        height: usize,
        mut texels: Vec<Vec3>,
        rotation_degrees: f32,
        intensity: f32,
        scene_radius: f32,
    ) -> Result<Self, EnvironmentMapError> {
        if width == 0 || height == 0 {
            return Err(EnvironmentMapError::Empty);
        }
        let expected = width.saturating_mul(height);
        if texels.len() != expected {
            return Err(EnvironmentMapError::SizeMismatch {
                expected,
                got: texels.len(),
            });
        }
        if !(intensity.is_finite() && intensity >= 0.0) {
            return Err(EnvironmentMapError::BadIntensity(intensity));
        }
        if !rotation_degrees.is_finite() {
            return Err(EnvironmentMapError::BadRotation(rotation_degrees));
        }
        let check = |i: usize, c: Vec3, scaled: bool| -> Result<(), EnvironmentMapError> {
            let why = if c.is_nan() {
                "NaN"
            } else if !c.is_finite() {
                if scaled {
                    "infinite after scaling by the intensity"
                } else {
                    "infinite"
                }
            } else if c.min_element() < 0.0 {
                "negative"
            } else {
                return Ok(());
            };
            Err(EnvironmentMapError::BadTexel {
                x: i % width,
                y: i / width,
                value: c.to_array(),
                why,
            })
        };
        for (i, t) in texels.iter_mut().enumerate() {
            check(i, *t, false)?;
            *t *= intensity;
            check(i, *t, true)?;
            // −0 components would compare as non-negative but print oddly: make them +0.
            *t = t.max(Vec3::ZERO);
        }
        let mut weights = Vec::with_capacity(texels.len());
        let mut luminance_integral = 0.0f64;
        let d_phi = 2.0 * std::f64::consts::PI / width as f64;
        for (y, row) in texels.chunks_exact(width).enumerate() {
            let (t0, t1) = row_theta(y, height);
            let dcos = cos_difference(t0, t1);
            let mean_sin = (dcos / (t1 - t0)) as f32;
            for t in row {
                let lum = luminance(*t);
                weights.push(lum * mean_sin);
                luminance_integral += lum as f64 * d_phi * dcos;
            }
        }
        let distribution = PiecewiseConstant2D::new(&weights, width, height);
        let rad = rotation_degrees.to_radians();
        Ok(EnvironmentMap {
            data: Arc::new(MapData {
                width,
                height,
                texels,
                distribution,
                luminance_integral,
            }),
            rotation_degrees,
            cos_rotation: rad.cos(),
            sin_rotation: rad.sin(),
            scene_radius: sanitize_radius(scene_radius),
        })
    }

    /// Image width (texels along u, the azimuth).
    #[inline]
    pub fn width(&self) -> usize {
        self.data.width
    }

    /// Image height (texels along v, the polar angle).
    #[inline]
    pub fn height(&self) -> usize {
        self.data.height
    }

    /// The rotation about +Y, in degrees.
    #[inline]
    pub fn rotation_degrees(&self) -> f32 {
        self.rotation_degrees
    }

    /// The (intensity-scaled) texel in column `x`, row `y` (0 = top); black out of range.
    #[inline]
    pub fn texel(&self, x: usize, y: usize) -> Vec3 {
        if x < self.data.width && y < self.data.height {
            self.data.texels[y * self.data.width + x]
        } else {
            Vec3::ZERO
        }
    }

    /// `∫ Y(Le(ω)) dω` over the sphere: the luminance-weighted irradiance-like total, exact for
    /// the box-reconstructed image (Σ Y(texel) × its solid angle).
    #[inline]
    pub fn luminance_integral(&self) -> f64 {
        self.data.luminance_integral
    }

    /// World direction `R_y(α) d`, from the map's own frame.
    #[inline]
    fn to_world(&self, d: Vec3) -> Vec3 {
        let (c, s) = (self.cos_rotation, self.sin_rotation);
        Vec3::new(c * d.x + s * d.z, d.y, -s * d.x + c * d.z)
    }

    /// The map's own frame, `R_y(−α) w`, from a world direction.
    #[inline]
    fn to_map(&self, w: Vec3) -> Vec3 {
        let (c, s) = (self.cos_rotation, self.sin_rotation);
        Vec3::new(c * w.x - s * w.z, w.y, s * w.x + c * w.z)
    }

    /// The world direction (unit) of image point `uv` ∈ [0, 1]² (u from the left edge, v from
    /// the top), rotation included: `θ = π v`, `φ = 2π (u − ½)`,
    /// `d = (sin θ cos φ, cos θ, sin θ sin φ)`, then turned by the rotation.
    #[inline]
    pub fn direction_of(&self, uv: Vec2) -> Vec3 {
        let (st, ct) = (PI * uv.y).sin_cos();
        let (sp, cp) = (2.0 * PI * (uv.x - 0.5)).sin_cos();
        self.to_world(Vec3::new(st * cp, ct, st * sp))
    }

    /// The image point (u, v) ∈ [0, 1]² of world direction `w` (any length, non-zero) and sin θ
    /// of its polar angle in the map's frame; `None` for a zero or non-finite `w`.
    #[inline]
    pub fn uv_of(&self, w: Vec3) -> Option<(Vec2, f32)> {
        let d = self.to_map(w);
        let len = d.length();
        if !(len > 0.0 && len.is_finite()) {
            return None;
        }
        let rho = d.x.hypot(d.z);
        let theta = rho.atan2(d.y);
        let phi = d.z.atan2(d.x);
        let uv = Vec2::new(
            (phi * (0.5 / PI) + 0.5).clamp(0.0, 1.0),
            (theta * (1.0 / PI)).clamp(0.0, 1.0),
        );
        Some((uv, rho / len))
    }

    /// The texel (column, row) whose cell holds `uv`.
    #[inline]
    fn cell_of(&self, uv: Vec2) -> (usize, usize) {
        let (w, h) = (self.data.width, self.data.height);
        (
            ((uv.x * w as f32) as usize).min(w - 1),
            ((uv.y * h as f32) as usize).min(h - 1),
        )
    }

    /// Radiance and solid-angle density along world direction `w` (toward the environment):
    /// the one cell both use, `p = p(u, v) / (2π² sin θ)`, 0 where sin θ = 0 or the map is
    /// black.
    #[inline]
    fn radiance_and_pdf(&self, w: Vec3) -> (Vec3, f32) {
        let Some((uv, sin_theta)) = self.uv_of(w) else {
            return (Vec3::ZERO, 0.0);
        };
        let (x, y) = self.cell_of(uv);
        let radiance = self.data.texels[y * self.data.width + x];
        let pdf = match &self.data.distribution {
            Some(dist) if sin_theta > 0.0 => {
                let p = dist.cell_pdf(x, y) / (2.0 * PI * PI * sin_theta);
                if p.is_finite() { p } else { 0.0 }
            }
            _ => 0.0,
        };
        (radiance, pdf)
    }

    /// Draws (u, v) from the texel distribution, turns it into a world direction, and returns
    /// it with `li = Le` of its texel and density `p(u, v) / (2π² sin θ)` — both evaluated from
    /// the direction, exactly as [`EnvironmentMap::pdf_li`] and [`EnvironmentMap::le`] do —
    /// at infinite distance, `p = sp.p + 2R wi`. `None` for a black map, a non-finite shading
    /// point, or a sample on a pole (sin θ = 0).
    pub fn sample_li(&self, sp: &ShadingPoint, u: Vec2) -> Option<LightSample> {
        let dist = self.data.distribution.as_ref()?;
        if !sp.p.is_finite() {
            return None;
        }
        let (uv, _, _) = dist.sample(u);
        let wi = self.direction_of(uv);
        let (li, pdf) = self.radiance_and_pdf(wi);
        if !(pdf > 0.0) || li == Vec3::ZERO {
            return None;
        }
        Some(LightSample {
            wi,
            distance: f32::INFINITY,
            p: far_point(sp.p, wi, self.scene_radius),
            n: Vec3::ZERO,
            li,
            pdf: LightPdf::SolidAngle(PdfSolidAngle(pdf)),
        })
    }

    /// `p(ω) = p(u, v) / (2π² sin θ)` for the direction `wi` (toward the environment;
    /// `p_light` is ignored); 0 on the poles and for a black map.
    #[inline]
    pub fn pdf_li(&self, _sp: &ShadingPoint, wi: Vec3, _p_light: Vec3) -> PdfSolidAngle {
        PdfSolidAngle(self.radiance_and_pdf(wi).1)
    }

    /// The radiance arriving along `-w`, i.e. the texel seen in direction `-w`.
    #[inline]
    pub fn le(&self, _p_light: Vec3, _n_light: Vec3, w: Vec3) -> Vec3 {
        self.radiance_and_pdf(-w).0
    }

    /// Power through the scene's bounding sphere, `π R² ∫ Y(Le) dω` (for a constant map
    /// `4π² R² Y(L)`, as [`crate::ConstantEnvironment::power`]).
    #[inline]
    pub fn power(&self) -> f32 {
        let r = self.scene_radius as f64;
        (std::f64::consts::PI * r * r * self.data.luminance_integral) as f32
    }
}
