//! Choosing one light among many.

use crate::Light;
use veach_sampling::AliasTable;

/// A discrete distribution over the lights of a scene, from which a direct-lighting estimator
/// picks the one light it samples (and divides by the pmf).
///
/// * [`LightSampler::uniform`]: every light with probability `1/n`.
/// * [`LightSampler::power`]: probability proportional to [`Light::power`], by Walker's alias
///   method ([`AliasTable`]). Lights of zero (or non-finite) power are left out of the table
///   altogether, so they are never chosen and their pmf is exactly 0.
///
/// [`LightSampler::pmf`] returns exactly the probability with which [`LightSampler::sample`]
/// chooses an index (the alias table's actual probabilities, not the normalised weights), and
/// it is the same f32, bit for bit, as the pmf `sample` returns.
#[derive(Clone, Debug)]
pub struct LightSampler {
    kind: Kind,
}

#[derive(Clone, Debug)]
enum Kind {
    Uniform {
        count: usize,
        pmf: f32,
    },
    Power {
        table: AliasTable,
        /// Light index of each table entry.
        light_of_entry: Vec<usize>,
        /// pmf of each light (0 for lights left out of the table).
        pmf: Vec<f32>,
    },
}

impl LightSampler {
    /// Uniform selection among `light_count` lights; `None` if there are none.
    pub fn uniform(light_count: usize) -> Option<Self> {
        if light_count == 0 {
            return None;
        }
        Some(LightSampler {
            kind: Kind::Uniform {
                count: light_count,
                pmf: 1.0 / light_count as f32,
            },
        })
    }

    /// Selection proportional to each light's [`Light::power`]; a light of zero (or non-finite)
    /// power gets pmf 0. `None` if there are no lights or none has positive power.
    pub fn power(lights: &[Light]) -> Option<Self> {
        let mut weights = Vec::with_capacity(lights.len());
        let mut light_of_entry = Vec::with_capacity(lights.len());
        for (i, l) in lights.iter().enumerate() {
            let w = l.power();
            if w > 0.0 && w.is_finite() {
                weights.push(w);
                light_of_entry.push(i);
            }
        }
        let table = AliasTable::new(&weights)?;
        let mut pmf = vec![0.0f32; lights.len()];
        for (entry, &light) in light_of_entry.iter().enumerate() {
            pmf[light] = table.pmf(entry);
        }
        Some(LightSampler {
            kind: Kind::Power {
                table,
                light_of_entry,
                pmf,
            },
        })
    }

    /// The number of lights the sampler chooses among (including those of pmf 0).
    pub fn light_count(&self) -> usize {
        match &self.kind {
            Kind::Uniform { count, .. } => *count,
            Kind::Power { pmf, .. } => pmf.len(),
        }
    }

    /// Chooses a light from one uniform `u` ∈ [0, 1) (values outside are clamped): returns
    /// (index, pmf(index)). `None` only for a NaN `u`.
    #[inline]
    pub fn sample(&self, u: f32) -> Option<(usize, f32)> {
        if u.is_nan() {
            return None;
        }
        let u = u.clamp(0.0, 1.0);
        match &self.kind {
            Kind::Uniform { count, pmf } => {
                let i = ((u as f64 * *count as f64) as usize).min(count - 1);
                Some((i, *pmf))
            }
            Kind::Power {
                table,
                light_of_entry,
                pmf,
            } => {
                let (entry, _) = table.sample(u);
                let light = light_of_entry[entry];
                Some((light, pmf[light]))
            }
        }
    }

    /// The probability that [`LightSampler::sample`] returns `index` (0 out of range).
    #[inline]
    pub fn pmf(&self, index: usize) -> f32 {
        match &self.kind {
            Kind::Uniform { count, pmf } => {
                if index < *count {
                    *pmf
                } else {
                    0.0
                }
            }
            Kind::Power { pmf, .. } => pmf.get(index).copied().unwrap_or(0.0),
        }
    }
}
