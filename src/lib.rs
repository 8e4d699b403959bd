//! # veach
//!
//! A CPU renderer built around one idea: multiple importance sampling (Veach & Guibas 1995)
//! for direct illumination. This facade re-exports the member crates, so that a user can depend
//! on `veach` alone, and holds the image input/output of the `veach` command line.

pub mod image_io;
pub mod partial;
mod traced;

pub use traced::{NoLightError, TracedScene};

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
