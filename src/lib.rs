//! # veach
//!
//! A CPU renderer built around one idea: multiple importance sampling (Veach & Guibas 1995)
//! for direct illumination. This facade re-exports the member crates so that a user can depend
//! on `veach` alone.


pub use veach_sampling as sampling;
