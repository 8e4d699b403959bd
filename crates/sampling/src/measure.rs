//! Typed probability densities.
//!
//! A pdf over solid angle (sr⁻¹) and a pdf over area (m⁻²) are different types, so that the MIS
//! weights of veach can only ever compare densities in the same measure. The one place where an
//! area density becomes a solid-angle density is [`area_to_solid_angle`].
//!
//! Mixing measures does not compile:
//! ```compile_fail
//! use veach_sampling::{PdfArea, PdfSolidAngle};
//! let p = PdfSolidAngle(1.0) + PdfArea(2.0);
//! ```
//! ```compile_fail
//! use veach_sampling::{PdfArea, PdfSolidAngle};
//! fn weight(a: PdfSolidAngle, b: PdfSolidAngle) -> f32 { a.0 / (a.0 + b.0) }
//! weight(PdfSolidAngle(1.0), PdfArea(2.0));
//! ```

use std::ops::{Add, Mul};

/// A probability density with respect to solid angle, in sr⁻¹.
#[derive(Clone, Copy, Debug, Default, PartialEq, PartialOrd)]
pub struct PdfSolidAngle(pub f32);

/// A probability density with respect to surface area, in m⁻².
#[derive(Clone, Copy, Debug, Default, PartialEq, PartialOrd)]
pub struct PdfArea(pub f32);

macro_rules! pdf_ops {
    ($t:ident) => {
        impl $t {
            /// The zero density.
            pub const ZERO: $t = $t(0.0);

            /// The density's value.
            #[inline]
            pub fn value(self) -> f32 {
                self.0
            }

            /// True where the density is positive and finite, i.e. a sample with it can be used.
            #[inline]
            pub fn is_positive(self) -> bool {
                self.0 > 0.0 && self.0.is_finite()
            }
        }

        /// Mixture of densities in the same measure.
        impl Add for $t {
            type Output = $t;
            #[inline]
            fn add(self, rhs: $t) -> $t {
                $t(self.0 + rhs.0)
            }
        }

        /// Scaling by a probability (a discrete choice such as a light-selection pmf or a lobe
        /// choice) keeps the measure.
        impl Mul<f32> for $t {
            type Output = $t;
            #[inline]
            fn mul(self, rhs: f32) -> $t {
                $t(self.0 * rhs)
            }
        }
    };
}

pdf_ops!(PdfSolidAngle);
pdf_ops!(PdfArea);

/// Converts a density over the area of a surface at point y into a density over the solid angle
/// seen from x: `p_ω = p_A · |x − y|² / |cos θ_y|`, where θ_y is the angle between the surface
/// normal at y and the direction y → x (the Jacobian dA/dω = |x − y|² / |cos θ_y|).
///
/// A point seen exactly edge-on (`cos θ_y = 0`) has an infinite solid-angle density; as pbrt-v4
/// does, such a sample is reported with density 0 (it lies in a set of measure zero and must not
/// contribute), so that no infinity ever reaches an estimator.
#[inline]
pub fn area_to_solid_angle(
    p: PdfArea,
    distance_squared: f32,
    abs_cos_theta_y: f32,
) -> PdfSolidAngle {
    let v = p.0 * distance_squared / abs_cos_theta_y.abs();
    if v.is_finite() {
        PdfSolidAngle(v)
    } else {
        PdfSolidAngle::ZERO
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversion_and_edge_on() {
        let p = area_to_solid_angle(PdfArea(0.5), 4.0, 0.5);
        assert_eq!(p, PdfSolidAngle(4.0));
        assert_eq!(
            area_to_solid_angle(PdfArea(1.0), 1.0, 0.0),
            PdfSolidAngle::ZERO
        );
        assert!(!PdfSolidAngle::ZERO.is_positive());
        assert_eq!(
            PdfSolidAngle(2.0) * 0.25 + PdfSolidAngle(1.0),
            PdfSolidAngle(1.5)
        );
    }
}
