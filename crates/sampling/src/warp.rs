//! Warps from the unit square [0, 1)² to the domains of rendering integrals, each next to its
//! pdf. The module of each warp names the measure its pdf is a density in.

mod cone;
mod disk;
mod hemisphere;
mod sphere;
mod spherical_triangle;
mod triangle;

pub use cone::UniformCone;
pub use disk::{pdf_concentric_disk, sample_concentric_disk, sample_concentric_polar};
pub use hemisphere::{
    pdf_cosine_hemisphere, pdf_uniform_hemisphere, sample_cosine_hemisphere,
    sample_uniform_hemisphere,
};
pub use sphere::{pdf_uniform_sphere, sample_uniform_sphere};
pub use spherical_triangle::{
    SPHERICAL_TRIANGLE_MAX_SOLID_ANGLE, SPHERICAL_TRIANGLE_MIN_SOLID_ANGLE,
    SphericalTriangleSample, pdf_spherical_triangle, sample_spherical_triangle,
    spherical_triangle_solid_angle,
};
pub use triangle::{pdf_uniform_triangle, sample_uniform_triangle, triangle_area};
