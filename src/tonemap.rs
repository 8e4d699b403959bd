//! Tone mapping: from the linear radiance of a render to the display values of a PNG.
//!
//! A PNG pixel is `encode(curve(2^stops · x))`: the exposure scales the linear radiance `x`,
//! the [`ToneMap`] curve maps it to display-linear values in [0, 1], and the sRGB transfer
//! function ([`image_io::linear_to_srgb`]) encodes them to 8 bits. The EXR output is never tone
//! mapped.
//!
//! * [`ToneMap::Clamp`]: `min(x, 1)` per channel — exact for values below 1, a hard clip above
//!   (emitters and highlights blow out to flat white or to a saturated primary).
//! * [`ToneMap::Aces`]: Krzysztof Narkowicz's fit of the ACES reference rendering transform
//!   with its sRGB output transform ("ACES Filmic Tone Mapping Curve", 2015), applied per
//!   channel to `0.6 x` (his pre-exposure that matches the reference's brightness).
//! * [`ToneMap::Agx`]: Troy Sobotka's AgX (the default view transform of Blender 4), in Benjamin
//!   Wrensch's minimal form ("Minimal AgX Implementation", iolite engine blog, 2023): an inset
//!   matrix, a log2 encoding over [−12.47, +4.03] stops around 0.18, a 6th-order polynomial fit
//!   of AgX's default-contrast sigmoid, the inverse matrix (outset) and a 2.2 display gamma.
//!   Bright, saturated colours desaturate toward white instead of clipping to a primary.
//!
//! [`Exposure::Auto`] scales the image so that its log-average luminance becomes the key 0.18
//! (Reinhard, Stark, Shirley & Ferwerda 2002, "Photographic Tone Reproduction for Digital
//! Images", eqs. 1–2: `L̄w = exp(mean log(δ + Lw))`, `scale = a / L̄w`, `a = 0.18`).
//!
//! **The default is AgX at exposure 0.** Measured on Khronos samples (240 × 180, 8 spp, the
//! brightest 8-bit pixel of each emitter): the five emitters of `EmissiveStrengthTest`
//! (strengths 1, 2, 4, 8, 16 of one blue-cyan colour) come out under clamp as (89, 188, 243) for
//! strength 1 and with green and blue clipped to 255 for all four others, which differ only in
//! red; under ACES as (69, 177, 209) … (230, 253, 255) and under AgX as (120, 176, 200) …
//! (231, 248, 254), all five distinct. The lamp of `LightsPunctualLamp` needed `--exposure -3`
//! under clamp. Of the two filmic curves, ACES keeps more saturation in dim emitters and
//! clips channel by channel near white; AgX maps greys to greys (its inset matrix has unit row
//! sums) and desaturates bright colours toward white, which is Blender's reason for its
//! default. Automatic exposure is not the default because it makes the brightness of a model's
//! PNG depend on what else is in the frame; `--exposure auto` is there when a scene's scale is
//! unknown.

use crate::image_io::{self, ImageError};
use glam::{Mat3, Vec3};
use std::path::Path;
use std::str::FromStr;

/// The curve from exposed linear radiance to display-linear values in [0, 1].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ToneMap {
    /// `min(x, 1)` per channel.
    Clamp,
    /// Narkowicz's 2015 fit of ACES (RRT + sRGB ODT), per channel.
    Aces,
    /// Sobotka's AgX, Wrensch's minimal fit (the default; see the [module docs](self)).
    #[default]
    Agx,
}

impl FromStr for ToneMap {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "clamp" => Ok(ToneMap::Clamp),
            "aces" => Ok(ToneMap::Aces),
            "agx" => Ok(ToneMap::Agx),
            _ => Err(format!("'{s}': expected clamp, aces or agx")),
        }
    }
}

impl std::fmt::Display for ToneMap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ToneMap::Clamp => "clamp",
            ToneMap::Aces => "aces",
            ToneMap::Agx => "agx",
        })
    }
}

/// How the linear radiance is scaled before the curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Exposure {
    /// Multiply by `2^stops`.
    Stops(f32),
    /// Scale the log-average luminance to 0.18 ([`auto_exposure`]).
    Auto,
}

impl Default for Exposure {
    /// 0 stops (no scaling).
    fn default() -> Self {
        Exposure::Stops(0.0)
    }
}

impl FromStr for Exposure {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s.eq_ignore_ascii_case("auto") {
            return Ok(Exposure::Auto);
        }
        match s.trim().parse::<f32>() {
            Ok(v) if v.is_finite() && v.abs() <= 64.0 => Ok(Exposure::Stops(v)),
            _ => Err(format!(
                "'{s}': expected a number of stops in [-64, 64] or 'auto'"
            )),
        }
    }
}

/// A tone curve and an exposure: everything that turns linear radiance into a PNG.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Display {
    /// The curve.
    pub tonemap: ToneMap,
    /// The exposure.
    pub exposure: Exposure,
}

impl Display {
    /// The exposure in stops for `pixels`: the given stops, or [`auto_exposure`]'s.
    pub fn stops(&self, pixels: &[Vec3]) -> f32 {
        match self.exposure {
            Exposure::Stops(s) => s,
            Exposure::Auto => auto_exposure(pixels),
        }
    }

    /// Display-linear values in [0, 1] (before the sRGB encoding) of `pixels`, and the stops of
    /// exposure that were applied.
    pub fn map(&self, pixels: &[Vec3]) -> (Vec<Vec3>, f32) {
        let stops = self.stops(pixels);
        let scale = stops.exp2();
        let out = pixels
            .iter()
            .map(|p| self.tonemap.apply(*p * scale))
            .collect();
        (out, stops)
    }
}

/// Rec. 709 relative luminance.
#[inline]
fn luminance(c: Vec3) -> f32 {
    c.dot(Vec3::new(0.2126, 0.7152, 0.0722))
}

/// The key (target log-average luminance) of [`auto_exposure`]: Reinhard et al.'s "normal key".
pub const AUTO_KEY: f32 = 0.18;

/// Reinhard et al. 2002's δ, which keeps black pixels out of `log 0`.
const AUTO_DELTA: f64 = 1e-4;

/// The exposure (stops) that maps the log-average luminance `exp(mean log(δ + L))` of `pixels`
/// to [`AUTO_KEY`] (Reinhard et al. 2002, eqs. 1–2; δ = 10⁻⁴). Non-finite pixels are skipped;
/// the result is clamped to ±20 stops. An all-black image gets log2(0.18 / δ) ≈ 10.8 stops and
/// stays black.
pub fn auto_exposure(pixels: &[Vec3]) -> f32 {
    let (mut sum, mut n) = (0.0f64, 0usize);
    for p in pixels {
        let l = luminance(*p);
        if l.is_finite() {
            sum += (AUTO_DELTA + f64::from(l.max(0.0))).ln();
            n += 1;
        }
    }
    if n == 0 {
        return 0.0;
    }
    let log_avg = (sum / n as f64).exp();
    ((f64::from(AUTO_KEY) / log_avg).log2() as f32).clamp(-20.0, 20.0)
}

impl ToneMap {
    /// Maps exposed linear radiance to display-linear values in [0, 1]. Negative and
    /// non-finite channels map to 0.
    pub fn apply(self, x: Vec3) -> Vec3 {
        let x = Vec3::new(clean(x.x), clean(x.y), clean(x.z));
        let y = match self {
            ToneMap::Clamp => x,
            ToneMap::Aces => Vec3::new(aces(x.x), aces(x.y), aces(x.z)),
            ToneMap::Agx => agx(x),
        };
        y.clamp(Vec3::ZERO, Vec3::ONE)
    }
}

/// Negative and non-finite values become 0; +∞ is kept (the curves map it to white).
#[inline]
fn clean(v: f32) -> f32 {
    if v > 0.0 { v } else { 0.0 }
}

/// Narkowicz 2015: `x (a x + b) / (x (c x + d) + e)` with a = 2.51, b = 0.03, c = 2.43,
/// d = 0.59, e = 0.14, on the pre-exposed `0.6 x`.
#[inline]
fn aces(x: f32) -> f32 {
    if x == f32::INFINITY {
        return 1.0;
    }
    let x = 0.6 * x;
    let (a, b, c, d, e) = (2.51, 0.03, 2.43, 0.59, 0.14);
    (x * (a * x + b)) / (x * (c * x + d) + e)
}

/// AgX's log2 range: stops below and above 0.18 that map to 0 and 1 before the sigmoid.
const AGX_MIN_EV: f32 = -12.473_93;
const AGX_MAX_EV: f32 = 4.026_069;

/// Wrensch's 6th-order fit of AgX's default-contrast sigmoid on [0, 1] (mean squared error
/// 3.7 × 10⁻⁶ per his post); increasing on [0, 1].
#[inline]
fn agx_sigmoid(x: f32) -> f32 {
    let x2 = x * x;
    let x4 = x2 * x2;
    15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x
        - 0.00232
}

fn agx(x: Vec3) -> Vec3 {
    // Columns as in Wrensch's GLSL `mat3(...)` (column-major).
    let inset = Mat3::from_cols(
        Vec3::new(0.842_479_06, 0.042_328_242, 0.042_375_655),
        Vec3::new(0.078_433_6, 0.878_468_6, 0.078_433_6),
        Vec3::new(0.079_223_745, 0.079_166_13, 0.879_143),
    );
    let outset = Mat3::from_cols(
        Vec3::new(1.196_879, -0.052_896_85, -0.052_971_635),
        Vec3::new(-0.098_020_88, 1.151_903_1, -0.098_043_45),
        Vec3::new(-0.099_029_74, -0.098_961_18, 1.151_073_7),
    );
    let v = inset * x;
    let encode = |c: f32| {
        let ev = if c > 0.0 { c.log2() } else { AGX_MIN_EV };
        let t = (ev.clamp(AGX_MIN_EV, AGX_MAX_EV) - AGX_MIN_EV) / (AGX_MAX_EV - AGX_MIN_EV);
        agx_sigmoid(t)
    };
    let s = Vec3::new(encode(v.x), encode(v.y), encode(v.z));
    let o = (outset * s).clamp(Vec3::ZERO, Vec3::ONE);
    Vec3::new(o.x.powf(2.2), o.y.powf(2.2), o.z.powf(2.2))
}

/// Writes an 8-bit sRGB PNG of the `width` × `height` linear image `pixels` (row-major, top row
/// first) through `display` (via [`image_io::write_png`], which encodes the display-linear
/// values with the sRGB transfer function). Returns the exposure in stops that was applied
/// (useful with [`Exposure::Auto`]).
pub fn write_png(
    path: &Path,
    width: usize,
    height: usize,
    pixels: &[Vec3],
    display: &Display,
) -> Result<f32, ImageError> {
    let (mapped, stops) = display.map(pixels);
    image_io::write_png(path, width, height, &mapped, 0.0)?;
    Ok(stops)
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [ToneMap; 3] = [ToneMap::Clamp, ToneMap::Aces, ToneMap::Agx];

    fn grey(t: ToneMap, g: f32) -> f32 {
        t.apply(Vec3::splat(g)).x
    }

    #[test]
    fn black_maps_to_black_and_bad_values_do_not_escape() {
        for t in ALL {
            assert_eq!(t.apply(Vec3::ZERO), Vec3::ZERO, "{t}");
            for bad in [f32::NAN, f32::NEG_INFINITY, -3.0] {
                assert_eq!(t.apply(Vec3::splat(bad)), Vec3::ZERO, "{t} {bad}");
            }
            let inf = t.apply(Vec3::splat(f32::INFINITY));
            assert!(inf.is_finite() && inf.min_element() > 0.99, "{t}: {inf}");
        }
    }

    #[test]
    fn curves_are_monotone_and_stay_in_the_unit_range() {
        for t in ALL {
            let mut prev = Vec3::ZERO;
            // 0 … 2^8 in 1/64-stop steps, and each channel alone.
            for k in 0..=(64 * 20) {
                let x = (k as f32 / 64.0 - 12.0).exp2();
                for c in [
                    Vec3::splat(x),
                    Vec3::new(x, 0.0, 0.0),
                    Vec3::new(0.0, 0.0, x),
                ] {
                    let y = t.apply(c);
                    assert!(y.cmpge(Vec3::ZERO).all() && y.cmple(Vec3::ONE).all(), "{t}");
                }
                let y = t.apply(Vec3::splat(x));
                assert!(
                    y.cmpge(prev - Vec3::splat(1e-6)).all(),
                    "{t} not monotone at {x}: {prev} then {y}"
                );
                prev = y;
            }
        }
    }

    #[test]
    fn known_values() {
        // Clamp is exact below 1 and clips above.
        assert_eq!(grey(ToneMap::Clamp, 0.25), 0.25);
        assert_eq!(grey(ToneMap::Clamp, 7.0), 1.0);
        // Narkowicz's rational curve by hand: at 0.6 · 1 = 0.6,
        // 0.6 (2.51·0.6 + 0.03) / (0.6 (2.43·0.6 + 0.59) + 0.14) = 0.9216 / 1.3688.
        assert!((grey(ToneMap::Aces, 1.0) - 0.9216 / 1.3688).abs() < 1e-6);
        // ... and its asymptote a/c = 2.51/2.43 > 1 is clipped to 1.
        assert_eq!(grey(ToneMap::Aces, 1e6), 1.0);
        // AgX: 0.18 is log2-encoded to (log2 0.18 + 12.47393) / 16.5 = 0.60606, where the
        // sigmoid gives 0.49673 (its pivot: middle grey lands in the middle of the display
        // range), and 0.49673^2.2 = 0.21452 (values by hand from Wrensch's constants).
        assert!((grey(ToneMap::Agx, 0.18) - 0.214_52).abs() < 2e-4);
        // White of the log range, 2^4.026 = 16.29: the sigmoid's end, 0.99858^2.2 = 0.99687.
        assert!((grey(ToneMap::Agx, 16.29) - 0.996_87).abs() < 2e-3);
        // Below the range's black (2^-12.47 ≈ 1.8e-4) everything is black.
        assert_eq!(grey(ToneMap::Agx, 1e-5), 0.0);
    }

    #[test]
    fn agx_keeps_greys_grey_and_desaturates_bright_colours() {
        for g in [0.01, 0.18, 1.0, 5.0] {
            let y = ToneMap::Agx.apply(Vec3::splat(g));
            assert!(y.max_element() - y.min_element() < 2e-3, "{g}: {y}");
        }
        // A very bright pure blue goes toward white under AgX; clamp keeps it a pure primary.
        let b = ToneMap::Agx.apply(Vec3::new(0.0, 0.0, 50.0));
        assert!(b.x > 0.2 && b.y > 0.2, "{b}");
        assert_eq!(ToneMap::Clamp.apply(Vec3::new(0.0, 0.0, 50.0)), Vec3::Z);
    }

    #[test]
    fn auto_exposure_brings_the_log_average_to_the_key() {
        // A uniform image of luminance L gets log2(0.18 / (L + δ)).
        for l in [0.01f32, 0.18, 3.0] {
            let s = auto_exposure(&[Vec3::splat(l); 16]);
            let want = (0.18 / (f64::from(l) + 1e-4)).log2() as f32;
            assert!((s - want).abs() < 1e-4, "{l}: {s} vs {want}");
        }
        // The log average is a geometric mean: half the pixels at 0.02, half at 2 → 0.2.
        let mut px = vec![Vec3::splat(0.02); 8];
        px.extend(vec![Vec3::splat(2.0); 8]);
        let s = auto_exposure(&px);
        assert!((s - (0.18f32 / 0.2).log2()).abs() < 0.01, "{s}");
        // Scale invariance: doubling the image lowers the exposure by one stop.
        let doubled: Vec<Vec3> = px.iter().map(|p| *p * 2.0).collect();
        assert!((auto_exposure(&doubled) - (s - 1.0)).abs() < 0.01);
        // Degenerate inputs stay finite.
        assert_eq!(auto_exposure(&[]), 0.0);
        assert!((auto_exposure(&[Vec3::ZERO]) - 1800f32.log2()).abs() < 1e-3);
    }

    #[test]
    fn parsing() {
        assert_eq!("AgX".parse::<ToneMap>(), Ok(ToneMap::Agx));
        assert_eq!("clamp".parse::<ToneMap>(), Ok(ToneMap::Clamp));
        assert!("filmic".parse::<ToneMap>().is_err());
        assert_eq!("auto".parse::<Exposure>(), Ok(Exposure::Auto));
        assert_eq!("-3".parse::<Exposure>(), Ok(Exposure::Stops(-3.0)));
        assert!("nan".parse::<Exposure>().is_err());
        assert!("1e9".parse::<Exposure>().is_err());
    }
}
