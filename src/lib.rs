//! # veach
//!
//! A CPU renderer built around one idea: multiple importance sampling (Veach & Guibas 1995)
//! for direct illumination. This facade re-exports the member crates and [`glam`], so that a
//! user can depend on `veach` alone, renders a model file in one call ([`render_file`]), and
//! holds the image input/output and tone mapping of the `veach` command line.
//!
//! The command-line crates (clap, indicatif, ctrlc, anyhow) are behind the `cli` feature, on by
//! default; a library user can leave them out with `default-features = false`.

pub mod image_io;
pub mod partial;
mod render_file;
pub mod tonemap;
mod traced;

pub use render_file::{
    DEFAULT_SKY_RADIANCE, DEFAULT_SUN_IRRADIANCE, DEFAULT_YFOV_DEG, Error, Image, ImageFormat,
    Lighting, LookAt, MAX_PIXELS, Prepared, RenderOptions, add_default_sun, check_size,
    choose_camera, default_sun_direction, image_size, load_lit, prepare, render_file,
};
pub use traced::{NoLightError, TracedScene};

pub use glam;
pub use veach_accel as accel;
pub use veach_bsdf as bsdf;
pub use veach_integrator as integrator;
pub use veach_lights as lights;
pub use veach_sampling as sampling;
pub use veach_scene as scene;

/// The README's examples, compiled and run as doc tests.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
