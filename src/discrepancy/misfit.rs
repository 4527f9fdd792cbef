//! The misfit of a prediction against the observations (sum of squared
//! force residuals, N^2) and the information criteria that compare fits
//! with different numbers of parameters.

/// Misfit of a prediction.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Misfit {
    /// Sum of squared residuals (N^2).
    pub sse: f64,
    /// Sum of squared measured forces at the same points (N^2).
    pub norm: f64,
    /// Residuals counted.
    pub n: usize,
}

impl Misfit {
    /// RMS force residual over RMS force.
    pub fn gap(&self) -> f64 {
        if self.norm > 0.0 {
            (self.sse / self.norm).sqrt()
        } else {
            f64::NAN
        }
    }
}

impl std::ops::Add for Misfit {
    type Output = Misfit;
    fn add(self, o: Misfit) -> Misfit {
        Misfit {
            sse: self.sse + o.sse,
            norm: self.norm + o.norm,
            n: self.n + o.n,
        }
    }
}

/// Bayesian information criterion of a least-squares fit with `k`
/// parameters: n ln(SSE / n) + k ln n.
pub(super) fn bic(m: &Misfit, k: usize) -> f64 {
    let n = m.n as f64;
    n * (m.sse / n).ln() + k as f64 * n.ln()
}

/// Akaike information criterion: n ln(SSE / n) + 2 k.
pub(super) fn aic(m: &Misfit, k: usize) -> f64 {
    let n = m.n as f64;
    n * (m.sse / n).ln() + 2.0 * k as f64
}

/// The sum of misfits (over configurations).
pub(super) fn total(v: &[Misfit]) -> Misfit {
    v.iter().fold(Misfit::default(), |a, b| a + *b)
}
