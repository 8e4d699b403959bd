//! Discrete distributions.

/// Walker's alias method (Walker 1977; Vose 1991's stable construction): O(1) sampling of an
/// index with probability proportional to its weight, from a single uniform number.
///
/// [`AliasTable::pmf`] is not `wᵢ / Σw` but the probability the table *actually* assigns to
/// index i, `(probᵢ + Σ_{j: alias_j = i} (1 − prob_j)) / n`, accumulated in f64 at build time:
/// an estimator that divides by it divides by exactly the probability with which
/// [`AliasTable::sample`] chose the index.
#[derive(Clone, Debug)]
pub struct AliasTable {
    prob: Vec<f32>,
    alias: Vec<u32>,
    pmf: Vec<f32>,
}

impl AliasTable {
    /// Builds the table for non-negative finite weights. Returns `None` if there is no weight,
    /// any weight is negative or not finite, or they all are zero.
    pub fn new(weights: &[f32]) -> Option<Self> {
        let n = weights.len();
        if n == 0 || n > u32::MAX as usize || weights.iter().any(|w| !(w.is_finite() && *w >= 0.0))
        {
            return None;
        }
        let total: f64 = weights.iter().map(|&w| w as f64).sum();
        if !(total > 0.0) {
            return None;
        }
        let mut scaled: Vec<f64> = weights
            .iter()
            .map(|&w| w as f64 * n as f64 / total)
            .collect();
        let mut prob = vec![1.0f32; n];
        let mut alias: Vec<u32> = (0..n as u32).collect();
        let (mut small, mut large): (Vec<usize>, Vec<usize>) =
            (0..n).partition(|&i| scaled[i] < 1.0);
        while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
            small.pop();
            prob[s] = scaled[s] as f32;
            alias[s] = l as u32;
            scaled[l] -= 1.0 - scaled[s];
            if scaled[l] < 1.0 {
                large.pop();
                small.push(l);
            }
        }
        // Leftovers are 1 up to rounding.
        for i in small.into_iter().chain(large) {
            prob[i] = 1.0;
            alias[i] = i as u32;
        }
        let mut pmf = vec![0f64; n];
        for i in 0..n {
            pmf[i] += prob[i] as f64;
            pmf[alias[i] as usize] += 1.0 - prob[i] as f64;
        }
        let pmf = pmf.into_iter().map(|p| (p / n as f64) as f32).collect();
        Some(AliasTable { prob, alias, pmf })
    }

    /// Number of entries.
    #[inline]
    pub fn len(&self) -> usize {
        self.prob.len()
    }

    /// True for a table with no entry (never: [`AliasTable::new`] refuses those).
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.prob.is_empty()
    }

    /// Draws an index from one uniform `u` ∈ [0, 1): the cell ⌊u n⌋, then its own index or its
    /// alias by the fractional part. Returns (index, pmf(index)).
    #[inline]
    pub fn sample(&self, u: f32) -> (usize, f32) {
        let n = self.prob.len();
        let x = u * n as f32;
        let cell = (x as usize).min(n - 1);
        let frac = (x - cell as f32).clamp(0.0, 1.0);
        let i = if frac < self.prob[cell] {
            cell
        } else {
            self.alias[cell] as usize
        };
        (i, self.pmf[i])
    }

    /// The probability that [`AliasTable::sample`] returns `index` (0 out of range).
    #[inline]
    pub fn pmf(&self, index: usize) -> f32 {
        self.pmf.get(index).copied().unwrap_or(0.0)
    }
}
