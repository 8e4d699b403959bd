//! The one scalar summary of a colour that veach uses: relative luminance.

use glam::Vec3;

/// Relative luminance of a linear Rec. 709 / sRGB colour, `0.2126 R + 0.7152 G + 0.0722 B`
/// (ITU-R BT.709 weights), evaluated in this order in `f32`. All weights are positive, so a
/// non-negative colour has zero luminance only if it is black. Used for power-proportional light
/// selection, for a BSDF's choice between its lobes, and by the tests to reduce an RGB estimate
/// to the scalar that their statistics are computed on.
#[inline]
pub fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}
