//! The compiled inference engine: a [`Fis`] flattened into arrays for fast evaluation.
//!
//! One inference ([`CompiledFis::infer`]):
//! 1. clip each input to its universe and evaluate each of its terms once;
//! 2. for each rule of nonzero weight, firing = weight * min of its antecedents'
//!    memberships; rules with zero firing are skipped; each output term's clip level is
//!    the max firing of the rules concluding it (max-aggregation of min-implications);
//! 3. per output, the exact centroid of the aggregate (see `centroid.rs`).
//!
//! All scratch lives on the stack: no heap allocation per inference.

use super::centroid::OutputPlan;
use super::fis::{Fis, MAX_INPUTS, MAX_OUTPUTS, MAX_TERMS};
use super::membership::MembershipFn;

/// An input term, precomputed for evaluation.
#[derive(Clone, Copy, Debug)]
enum InTerm {
    /// `exp(-k (x - mean)^2)` with `k = 1 / (2 sigma^2)`.
    Gauss { mean: f64, k: f64 },
    /// Trapezoid `a <= b <= c <= d` with inverse edge slopes.
    Lin { a: f64, b: f64, c: f64, d: f64, rise: f64, fall: f64 },
}

impl InTerm {
    fn new(mf: &MembershipFn) -> Self {
        match *mf {
            MembershipFn::Gaussian { mean, sigma } => {
                InTerm::Gauss { mean, k: 0.5 / (sigma * sigma) }
            }
            MembershipFn::Triangular { a, b, c } => InTerm::lin(a, b, b, c),
            MembershipFn::Trapezoidal { a, b, c, d } => InTerm::lin(a, b, c, d),
        }
    }

    fn lin(a: f64, b: f64, c: f64, d: f64) -> Self {
        InTerm::Lin { a, b, c, d, rise: 1.0 / (b - a), fall: 1.0 / (d - c) }
    }

    #[inline(always)]
    fn eval(&self, x: f64) -> f64 {
        match *self {
            InTerm::Gauss { mean, k } => {
                let z = x - mean;
                (-k * z * z).exp()
            }
            InTerm::Lin { a, b, c, d, rise, fall } => {
                if x < a || x > d {
                    0.0
                } else if x < b {
                    (x - a) * rise
                } else if x <= c {
                    1.0
                } else {
                    (d - x) * fall
                }
            }
        }
    }
}

/// Scratch sizes.
const MU_LEN: usize = MAX_INPUTS * MAX_TERMS + 1;
const CLIP_LEN: usize = MAX_OUTPUTS * MAX_TERMS + 1;

/// A FIS compiled for fast inference. Immutable; `infer` takes `&self`.
///
/// Build with [`Fis::compile`].
#[derive(Clone, Debug)]
pub struct CompiledFis {
    n_in: usize,
    n_out: usize,
    in_lo: Vec<f64>,
    in_hi: Vec<f64>,
    /// Term `j` of input `i` is `in_terms[in_off[i] + j]`.
    in_terms: Vec<InTerm>,
    in_off: Vec<usize>,
    /// Index of the constant-1 membership slot ("input not tested").
    one_slot: usize,
    /// Per rule, `n_in` membership-slot indices.
    rule_ante: Vec<u16>,
    /// Per rule, `n_out` clip-slot indices (`dummy_slot` where the rule is silent).
    rule_cons: Vec<u16>,
    rule_w: Vec<f64>,
    /// Output `o`'s terms are clip slots `out_off[o]..out_off[o + 1]`.
    out_off: Vec<usize>,
    outputs: Vec<OutputPlan>,
}

impl CompiledFis {
    pub(crate) fn new(fis: &Fis) -> Self {
        let n_in = fis.inputs().len();
        let n_out = fis.outputs().len();
        let mut in_terms = Vec::new();
        let mut in_off = vec![0];
        for v in fis.inputs() {
            in_terms.extend(v.terms.iter().map(|t| InTerm::new(&t.mf)));
            in_off.push(in_terms.len());
        }
        let one_slot = in_terms.len();
        let mut out_off = vec![0];
        for v in fis.outputs() {
            out_off.push(out_off[out_off.len() - 1] + v.terms.len());
        }
        let dummy_slot = out_off[n_out];
        let mut rule_ante = Vec::new();
        let mut rule_cons = Vec::new();
        let mut rule_w = Vec::new();
        for r in fis.rules() {
            if r.weight <= 0.0 {
                continue; // never fires
            }
            for (i, a) in r.antecedents.iter().enumerate() {
                rule_ante.push(a.map_or(one_slot, |j| in_off[i] + j) as u16);
            }
            for (o, c) in r.consequents.iter().enumerate() {
                rule_cons.push(c.map_or(dummy_slot, |j| out_off[o] + j) as u16);
            }
            rule_w.push(r.weight);
        }
        CompiledFis {
            n_in,
            n_out,
            in_lo: fis.inputs().iter().map(|v| v.min).collect(),
            in_hi: fis.inputs().iter().map(|v| v.max).collect(),
            in_terms,
            in_off,
            one_slot,
            rule_ante,
            rule_cons,
            rule_w,
            out_off,
            outputs: fis.outputs().iter().map(OutputPlan::new).collect(),
        }
    }

    /// Number of input variables.
    pub fn n_inputs(&self) -> usize {
        self.n_in
    }

    /// Number of output variables.
    pub fn n_outputs(&self) -> usize {
        self.n_out
    }

    /// Evaluates the FIS: `outputs[o]` is the crisp value of output `o` for `inputs`.
    ///
    /// Inputs outside their universe are clipped to it; a NaN input belongs to none of its
    /// terms. An output no rule fires takes its universe's midpoint, so the result is
    /// never NaN.
    ///
    /// # Panics
    /// If `inputs.len() != n_inputs()` or `outputs.len() != n_outputs()`.
    #[inline]
    pub fn infer(&self, inputs: &[f64], outputs: &mut [f64]) {
        assert_eq!(inputs.len(), self.n_in, "CompiledFis::infer: wrong number of inputs");
        assert_eq!(outputs.len(), self.n_out, "CompiledFis::infer: wrong number of outputs");
        let mut mu = [0.0f64; MU_LEN];
        for (i, &x) in inputs.iter().enumerate() {
            let (s, e) = (self.in_off[i], self.in_off[i + 1]);
            if x.is_nan() {
                continue; // memberships stay 0
            }
            let x = x.clamp(self.in_lo[i], self.in_hi[i]);
            for (m, t) in mu[s..e].iter_mut().zip(&self.in_terms[s..e]) {
                *m = t.eval(x);
            }
        }
        mu[self.one_slot] = 1.0;
        let mut clip = [0.0f64; CLIP_LEN];
        let n_out = self.n_out;
        if self.n_in == 2 {
            for ((ante, cons), &w) in self
                .rule_ante
                .chunks_exact(2)
                .zip(self.rule_cons.chunks_exact(n_out))
                .zip(&self.rule_w)
            {
                let (m0, m1) = (mu[ante[0] as usize], mu[ante[1] as usize]);
                let f = w * if m0 < m1 { m0 } else { m1 };
                if f > 0.0 {
                    for &c in cons {
                        let slot = &mut clip[c as usize];
                        if f > *slot {
                            *slot = f;
                        }
                    }
                }
            }
        } else {
            for ((ante, cons), &w) in self
                .rule_ante
                .chunks_exact(self.n_in)
                .zip(self.rule_cons.chunks_exact(n_out))
                .zip(&self.rule_w)
            {
                let m = ante.iter().fold(1.0f64, |acc, &a| {
                    let v = mu[a as usize];
                    if v < acc {
                        v
                    } else {
                        acc
                    }
                });
                let f = w * m;
                if f > 0.0 {
                    for &c in cons {
                        let slot = &mut clip[c as usize];
                        if f > *slot {
                            *slot = f;
                        }
                    }
                }
            }
        }
        for (o, out) in outputs.iter_mut().enumerate() {
            let alpha = &clip[self.out_off[o]..self.out_off[o + 1]];
            *out = self.outputs[o].centroid(alpha);
        }
    }

    /// [`infer`](Self::infer) for a fixed number of inputs and outputs.
    ///
    /// # Panics
    /// If `I != n_inputs()` or `O != n_outputs()`.
    #[inline]
    pub fn infer_array<const I: usize, const O: usize>(&self, inputs: [f64; I]) -> [f64; O] {
        let mut out = [0.0; O];
        self.infer(&inputs, &mut out);
        out
    }
}
