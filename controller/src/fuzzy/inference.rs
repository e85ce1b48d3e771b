//! The compiled inference engine: a [`Fis`] flattened into arrays for fast evaluation.
//!
//! One inference ([`CompiledFis::infer`]):
//! 1. clip each input to its universe and evaluate each of its terms once;
//! 2. for each rule of nonzero weight, firing = weight * min of its antecedents'
//!    memberships; rules with zero firing are skipped; each output term's clip level is
//!    the max firing of the rules concluding it (max-aggregation of min-implications);
//! 3. per output, the exact centroid of the aggregate (see `centroid/`).
//!
//! All scratch lives on the stack: no heap allocation per inference.

use super::centroid::OutputPlan;
use super::fis::{Fis, MAX_INPUTS, MAX_OUTPUTS, MAX_TERMS};
use super::grid::Grid;
use super::membership::MembershipFn;

/// `exp(x)` for `x <= 0`, inlined: range reduction `x = n ln2 + r`, `|r| <= ln2 / 2`, and
/// the degree-12 Taylor polynomial of `exp(r)` (truncation error < 2e-16 relative), then
/// `2^n` by building the exponent bits. Within a few ulp of `f64::exp`; about three times
/// cheaper than the libm call, and it lets the term loop be unrolled.
#[inline(always)]
pub(crate) fn exp_neg(x: f64) -> f64 {
    if x < EXP_NEG_POLY_MIN {
        if x < EXP_NEG_ZERO_BELOW {
            return 0.0; // what libm returns there, without its underflow handling
        }
        // 2^n would be subnormal: leave the rare tail to libm.
        return x.exp();
    }
    exp_neg_poly(x)
}

/// Below this `2^n` in [`exp_neg_poly`] would be subnormal.
pub(crate) const EXP_NEG_POLY_MIN: f64 = -708.0;

/// Below this `exp` is exactly `+0` (`e^-746 < 2^-1075`, half the least subnormal, so it
/// rounds to 0), and [`exp_neg`] returns 0 without calling libm, whose underflow path
/// (errno, exception flags) is slow. Narrow Gaussians of tuned placements reach it often.
pub(crate) const EXP_NEG_ZERO_BELOW: f64 = -746.0;

/// The polynomial part of [`exp_neg`], valid for `EXP_NEG_POLY_MIN <= x <= 708` (it is
/// `exp` with the same accuracy for positive `x` too). Branch-
/// and conversion-free (`n` is read from the bits of `x log2(e) + 1.5 * 2^52`, whose unit
/// in the last place is 1), so a loop over it vectorises.
#[inline(always)]
pub(crate) fn exp_neg_poly(x: f64) -> f64 {
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52: adding it rounds to integer
    let t = x * LOG2E + MAGIC;
    let n = t - MAGIC;
    let r = (x - n * LN2_HI) - n * LN2_LO;
    let mut p = 1.0 / 479_001_600.0;
    p = p * r + 1.0 / 39_916_800.0;
    p = p * r + 1.0 / 3_628_800.0;
    p = p * r + 1.0 / 362_880.0;
    p = p * r + 1.0 / 40_320.0;
    p = p * r + 1.0 / 5_040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
    // t - MAGIC = n exactly, so the bit patterns differ by n (two's complement).
    let n_bits = t.to_bits().wrapping_sub(MAGIC.to_bits());
    let scale = f64::from_bits(n_bits.wrapping_add(1023) << 52);
    p * scale
}

/// An input term, precomputed for evaluation.
#[derive(Clone, Copy, Debug)]
pub(crate) enum InTerm {
    /// `exp(-k (x - mean)^2)` with `k = 1 / (2 sigma^2)`.
    Gauss { mean: f64, k: f64 },
    /// Trapezoid `a <= b <= c <= d` with inverse edge slopes.
    Lin {
        a: f64,
        b: f64,
        c: f64,
        d: f64,
        rise: f64,
        fall: f64,
    },
}

impl InTerm {
    pub(crate) fn new(mf: &MembershipFn) -> Self {
        match *mf {
            MembershipFn::Gaussian { mean, sigma } => InTerm::Gauss {
                mean,
                k: 0.5 / (sigma * sigma),
            },
            MembershipFn::Triangular { a, b, c } => InTerm::lin(a, b, b, c),
            MembershipFn::Trapezoidal { a, b, c, d } => InTerm::lin(a, b, c, d),
        }
    }

    fn lin(a: f64, b: f64, c: f64, d: f64) -> Self {
        InTerm::Lin {
            a,
            b,
            c,
            d,
            rise: 1.0 / (b - a),
            fall: 1.0 / (d - c),
        }
    }

    #[inline(always)]
    pub(crate) fn eval(&self, x: f64) -> f64 {
        match *self {
            InTerm::Gauss { mean, k } => {
                let z = x - mean;
                exp_neg(-k * z * z)
            }
            InTerm::Lin {
                a,
                b,
                c,
                d,
                rise,
                fall,
            } => {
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

#[cfg(test)]
mod tests {
    use super::{exp_neg, EXP_NEG_POLY_MIN};

    #[test]
    fn exp_neg_is_within_a_few_ulp_of_libm() {
        let mut x = 0.0f64;
        while x > -760.0 {
            let (a, b) = (exp_neg(x), x.exp());
            assert!((a - b).abs() <= 4.0 * f64::EPSILON * b, "x={x}: {a} vs {b}");
            x -= 0.0137;
        }
        assert_eq!(exp_neg(0.0), 1.0);
        assert_eq!(exp_neg(-1e6), 0.0);
    }

    /// Where `exp_neg` skips libm (below `EXP_NEG_ZERO_BELOW`) libm gives +0 too, and
    /// between that and the polynomial's range it is libm itself: bit-identical.
    #[test]
    fn exp_neg_below_the_polynomial_is_libm_bit_for_bit() {
        let mut x = EXP_NEG_POLY_MIN - 1e-9;
        while x > -2000.0 {
            assert_eq!(exp_neg(x).to_bits(), x.exp().to_bits(), "x={x}");
            x -= 0.000_37 * x.abs().sqrt();
        }
        for x in [
            -746.0,
            -746.0 - 1e-13,
            -1e9,
            -1e300,
            f64::MIN,
            f64::NEG_INFINITY,
        ] {
            assert_eq!(x.exp().to_bits(), 0.0f64.to_bits(), "x={x}");
            assert_eq!(exp_neg(x).to_bits(), 0.0f64.to_bits(), "x={x}");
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
    /// Two-input FIS only: per output clip slot `t`, the rules concluding it,
    /// `grouped[group_off[t]..group_off[t + 1]]` as (antecedent slot 0, slot 1, weight).
    grouped: Vec<(u16, u16, f64)>,
    group_off: Vec<u32>,
    /// Output `o`'s terms are clip slots `out_off[o]..out_off[o + 1]`.
    out_off: Vec<usize>,
    outputs: Vec<OutputPlan>,
    /// The fast path, for two inputs with every rule testing both (see `grid.rs`).
    grid: Option<Grid>,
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
        let mut grouped = Vec::new();
        let mut group_off = vec![0u32];
        if n_in == 2 {
            for slot in 0..dummy_slot {
                for (r, w) in rule_w.iter().enumerate() {
                    if (0..n_out).any(|o| rule_cons[r * n_out + o] as usize == slot) {
                        grouped.push((rule_ante[2 * r], rule_ante[2 * r + 1], *w));
                    }
                }
                group_off.push(grouped.len() as u32);
            }
        }
        let outputs: Vec<OutputPlan> = fis.outputs().iter().map(OutputPlan::new).collect();
        let grid = Grid::new(fis, &outputs);
        CompiledFis {
            grouped,
            group_off,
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
            outputs,
            grid,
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
        assert_eq!(
            inputs.len(),
            self.n_in,
            "CompiledFis::infer: wrong number of inputs"
        );
        assert_eq!(
            outputs.len(),
            self.n_out,
            "CompiledFis::infer: wrong number of outputs"
        );
        match &self.grid {
            Some(g) => g.infer([inputs[0], inputs[1]], &self.outputs, outputs),
            None => self.infer_general(inputs, outputs),
        }
    }

    /// Whether inference takes the fast two-input path (`grid.rs`).
    #[cfg(test)]
    pub(crate) fn uses_fast_path(&self) -> bool {
        self.grid.is_some()
    }

    /// The general path, for any FIS (the fast path gives the same results where it
    /// applies; the tests check both).
    pub(crate) fn infer_general(&self, inputs: &[f64], outputs: &mut [f64]) {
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
            // Max over each output term's rules, reduced in a register (no scatter).
            for (slot, c) in clip[..self.group_off.len() - 1].iter_mut().enumerate() {
                let (s, e) = (
                    self.group_off[slot] as usize,
                    self.group_off[slot + 1] as usize,
                );
                let mut acc = 0.0f64;
                for &(a0, a1, w) in &self.grouped[s..e] {
                    let (m0, m1) = (mu[a0 as usize], mu[a1 as usize]);
                    let f = w * if m0 < m1 { m0 } else { m1 };
                    acc = if f > acc { f } else { acc };
                }
                *c = acc;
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

    /// [`infer`](Self::infer) for `W` independent input vectors at once, for example
    /// the joints of an arm that share one FIS: lane `l` has inputs `inputs[i][l]`, and
    /// `result[o][l]` is its output `o`.
    ///
    /// Every lane is bit-identical to [`infer`](Self::infer) on its own inputs. On the
    /// fast two-input path the lanes are computed together, stage by stage, which
    /// vectorises across lanes (see `Grid::infer_lanes`); otherwise each lane is one
    /// [`infer`](Self::infer).
    ///
    /// # Panics
    /// If `I != n_inputs()` or `O != n_outputs()`.
    #[inline(always)]
    pub fn infer_lanes<const W: usize, const I: usize, const O: usize>(
        &self,
        inputs: [[f64; W]; I],
    ) -> [[f64; W]; O] {
        assert!(
            I == self.n_in && O == self.n_out,
            "CompiledFis::infer_lanes: the FIS has {} inputs and {} outputs, not {I} and {O}",
            self.n_in,
            self.n_out
        );
        let mut out = [[0.0; W]; O];
        match &self.grid {
            Some(g) if I == 2 => g.infer_lanes([inputs[0], inputs[1 % I]], &self.outputs, &mut out),
            _ => {
                for l in 0..W {
                    let x: [f64; I] = std::array::from_fn(|i| inputs[i][l]);
                    let y = self.infer_array::<I, O>(x);
                    for o in 0..O {
                        out[o][l] = y[o];
                    }
                }
            }
        }
        out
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
