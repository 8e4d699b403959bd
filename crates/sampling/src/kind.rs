//! The sampler a render uses, as chosen on the command line (`veach render --sampler …`).

use std::fmt;
use std::str::FromStr;

/// Which [`crate::PixelSampler`] a render draws its numbers from.
///
/// | name          | type                             | points                                    |
/// |---------------|----------------------------------|-------------------------------------------|
/// | `independent` | [`crate::IndependentSampler`]    | independent PCG32 numbers                 |
/// | `sobol`       | [`crate::SobolSampler`]          | Owen-scrambled Sobol, padded per use      |
///
/// Both work for any number of samples per pixel, including a render of unknown length
/// (`--time`). The default is `sobol`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum SamplerKind {
    /// Independent uniform numbers ([`crate::IndependentSampler`]).
    Independent,
    /// Owen-scrambled Sobol points, padded per use (Burley 2020; [`crate::SobolSampler`]).
    #[default]
    Sobol,
}

impl SamplerKind {
    /// Every kind, in the order of the table above.
    pub const ALL: [SamplerKind; 2] = [SamplerKind::Independent, SamplerKind::Sobol];

    /// The name used on the command line and in reports.
    pub const fn name(self) -> &'static str {
        match self {
            SamplerKind::Independent => "independent",
            SamplerKind::Sobol => "sobol",
        }
    }
}

impl fmt::Display for SamplerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A sampler name that is none of [`SamplerKind::ALL`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown sampler `{0}` (expected one of: independent, sobol)")]
pub struct ParseSamplerKindError(pub String);

impl FromStr for SamplerKind {
    type Err = ParseSamplerKindError;

    /// Parses a name of [`SamplerKind::ALL`] (ASCII case-insensitive).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        SamplerKind::ALL
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| ParseSamplerKindError(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for k in SamplerKind::ALL {
            assert_eq!(k.to_string().parse::<SamplerKind>(), Ok(k));
        }
        assert_eq!("Sobol".parse::<SamplerKind>(), Ok(SamplerKind::Sobol));
        let err = "halton".parse::<SamplerKind>().unwrap_err();
        assert!(err.to_string().contains("halton"), "{err}");
        assert_eq!(SamplerKind::default(), SamplerKind::Sobol);
    }
}
