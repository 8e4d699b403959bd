//! # veach-sampling
//!
//! The Monte Carlo toolbox of veach: random number streams, orthonormal frames, warps from the
//! unit square to the domains a renderer integrates over, discrete distributions, and typed pdf
//! measures. Every warp `sample_*` stands next to its `pdf_*`, and every pdf states the measure
//! it is a density in (as in pbrt-v4's `sampling.h`).
//!
//! The [`chi2`] module holds the goodness-of-fit harness (pbrt-v4 `bsdfs_test.cpp`, Mitsuba
//! `chi2.py`) that the crates above use to test their own samplers, and [`stats`] the statistics
//! (Šidák corrections, z-tests, binomial and χ² tails, moments, the skewness rule) that it and the
//! estimator tests share.

pub mod chi2;
pub mod color;
pub mod distribution;
pub mod frame;
pub mod kind;
pub mod measure;
pub mod owen;
pub mod piecewise;
pub mod rng;
pub mod sampler;
pub mod sobol;
pub mod stats;
pub mod warp;

pub use color::luminance;
pub use distribution::AliasTable;
pub use frame::Frame;
pub use kind::{ParseSamplerKindError, SamplerKind};
pub use measure::{PdfArea, PdfSolidAngle, area_to_solid_angle};
pub use piecewise::{PiecewiseConstant1D, PiecewiseConstant2D};
pub use rng::Pcg32;
pub use sampler::{Draw, IndependentSampler, PixelSampler, SampleKey, Sampler, dims};
pub use sobol::SobolSampler;
