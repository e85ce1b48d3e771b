//! The fast path for the common structure: two inputs, every rule testing both.
//!
//! When a FIS has two inputs with at most [`G`] terms each and every rule names a term of
//! both inputs (each `(term of input 0, term of input 1)` cell at most once, as in a rule
//! table such as Table 2), inference is laid out as dense, fixed-size arrays:
//!
//! 1. the memberships `a[i]`, `b[j]` of the two clipped inputs (Gaussian inputs in a
//!    branch-free, vectorisable loop: [`exp_neg_lanes`]; for several inferences at once,
//!    term-major over all of them, see [`Grid::memberships_lanes`]);
//! 2. the firing strength of every cell, `F[i][j] = w[i][j] * min(a[i], b[j])`, as one
//!    `G x G` vector loop (cells without a rule have `w = 0`);
//! 3. each output term's clip level, the max of `F` over the cells concluding it (a list
//!    of `u8` cell indices per term, reduced in a register);
//! 4. the exact centroid of each output (`centroid/`), unchanged.
//!
//! The result is the same Mamdani max-min inference as the general path, computed with
//! the same operations (min, one multiplication by the weight, max), so the clip levels
//! are bit-identical to the general path's; only the fixed-size layout differs. No
//! cut-off or approximation is involved. Scratch is a few fixed-size stack arrays (no
//! large zeroing, no heap allocation).

use super::centroid::{AlphaLanes, OutputPlan, ALPHA_LEN};
use super::fis::{Fis, MAX_TERMS};
use super::inference::{exp_neg, exp_neg_poly, InTerm, EXP_NEG_POLY_MIN, EXP_NEG_ZERO_BELOW};
use super::membership::MembershipFn;
use std::mem::MaybeUninit;

/// Most terms per input on the fast path.
pub(crate) const G: usize = 8;
const CELLS: usize = G * G;

/// One input's terms, padded to [`G`].
#[derive(Clone, Debug)]
enum GridInput {
    /// All terms Gaussian: `exp(-k (x - mean)^2)`; padding terms have `k = 0` (their
    /// membership is 1, but no cell of a padding term has a rule or a nonzero weight).
    Gauss { mean: [f64; G], k: [f64; G] },
    /// Gaussians with one `k` and evenly spaced centres `c_t = c_0 + t h` (the default
    /// FIS): see [`Uniform`].
    Uniform(Uniform),
    /// Any other mix of shapes, evaluated term by term.
    Terms(Vec<InTerm>),
}

/// Evenly spaced Gaussians with one `k = 1 / (2 sigma^2)`, from two `exp`s instead of
/// one per term:
/// `exp(-k (x - c_t)^2) = exp(-k x^2 + 2 k c_0 x) * exp(2 k h x)^t * exp(-k c_t^2)`,
/// the last factor precomputed (`d[t]`), the power by repeated multiplication.
///
/// Error bound (relative, per membership): the exponent arguments `A = -k x^2 + 2 k c_0 x`
/// and `B = 2 k h x` are computed with relative rounding error <= 3 eps (eps = 2^-53),
/// so `exp` of them carries a relative error <= 3 eps |A| (resp. 3 eps |B|) plus 2 ulp;
/// the power `B^t` multiplies `B`'s error by `t` and adds `t` roundings, the two final
/// products 2 more. In all, `rel_err <= eps (3 A_max + 3 (n - 1) B_max + 8 n)` with
/// `A_max`, `B_max` the largest `|A|`, `|B|` over the universe. [`Uniform::new`] accepts
/// the structure only if that is <= [`UNIFORM_REL_ERR`] and no factor can overflow or
/// underflow (for the default FIS it is about 3e-14). A relative error `r` in every
/// membership is a relative error `<= r` in every clip level, which moves a centroid by
/// at most `2 r (hi - lo)` (area and moment each change by a factor within `1 +- r`):
/// below 1e-11 on the default FIS's universe of width 6.
#[derive(Clone, Debug)]
struct Uniform {
    k: f64,
    c0: f64,
    h: f64,
    d: [f64; G],
}

/// The largest relative membership error [`Uniform`] may have.
pub(crate) const UNIFORM_REL_ERR: f64 = 1e-12;

impl Uniform {
    fn new(v: &super::fis::Variable) -> Option<Uniform> {
        let mut gs = v.terms.iter().map(|t| match t.mf {
            MembershipFn::Gaussian { mean, sigma } => Some((mean, sigma)),
            _ => None,
        });
        let (c0, sigma) = gs.next()??;
        let n = v.terms.len();
        if n < 2 {
            return None;
        }
        let k = 0.5 / (sigma * sigma);
        let h = match v.terms[1].mf {
            MembershipFn::Gaussian { mean, .. } => mean - c0,
            _ => return None,
        };
        if h <= 0.0 {
            return None;
        }
        let mut d = [0.0; G];
        for (t, term) in v.terms.iter().enumerate() {
            let MembershipFn::Gaussian { mean, sigma: s } = term.mf else {
                return None;
            };
            let c = c0 + t as f64 * h;
            // Exactly evenly spaced and equal widths only.
            if s != sigma || mean != c {
                return None;
            }
            d[t] = (-k * c * c).exp();
        }
        let xm = v.min.abs().max(v.max.abs());
        let a_max = k * xm * xm + 2.0 * k * c0.abs() * xm;
        let b_max = 2.0 * k * h * xm;
        let c_max = k * c0.abs().max((c0 + (n - 1) as f64 * h).abs()).powi(2);
        let eps = f64::EPSILON / 2.0;
        let rel = eps * (3.0 * a_max + 3.0 * (n - 1) as f64 * b_max + 8.0 * n as f64);
        // Every factor and partial product (powers up to G - 1, for the padding terms too)
        // within about [e^-690, e^690].
        let fits = a_max + (G - 1) as f64 * b_max + c_max < 690.0;
        (rel <= UNIFORM_REL_ERR && fits).then_some(Uniform { k, c0, h, d })
    }

    /// The memberships of `x` (clipped, not NaN); padding terms get 0 (`d = 0`; the
    /// powers stay finite, see `fits` in [`Uniform::new`]).
    #[inline(always)]
    fn eval(&self, x: f64) -> [f64; G] {
        let e = exp_neg_poly(-self.k * x * x + 2.0 * self.k * self.c0 * x);
        let b = exp_neg_poly(2.0 * self.k * self.h * x);
        let b2 = b * b;
        let b4 = b2 * b2;
        let mut p = [1.0, b, b2, b2 * b, b4, b4 * b, b4 * b2, b4 * (b2 * b)];
        for (p, d) in p.iter_mut().zip(&self.d) {
            *p = e * *p * d;
        }
        p
    }

    /// [`eval`](Self::eval) of `W` lanes, term-major (`m[t][l]`), each lane with the
    /// operations of [`eval`](Self::eval): bit-identical, and the `2 W` `exp`s are
    /// independent work.
    #[inline(always)]
    fn eval_lanes<const W: usize>(&self, x: &[f64; W]) -> [[f64; W]; G] {
        let mut arg = [[0.0f64; W]; 2];
        for l in 0..W {
            let x = x[l];
            arg[0][l] = -self.k * x * x + 2.0 * self.k * self.c0 * x;
            arg[1][l] = 2.0 * self.k * self.h * x;
        }
        let mut eb = [[0.0f64; W]; 2];
        for (o, &a) in eb.as_flattened_mut().iter_mut().zip(arg.as_flattened()) {
            *o = exp_neg_poly(a);
        }
        let [e, b] = eb;
        let mut m = [[0.0f64; W]; G];
        for l in 0..W {
            let b = b[l];
            let b2 = b * b;
            let b4 = b2 * b2;
            let p = [1.0, b, b2, b2 * b, b4, b4 * b, b4 * b2, b4 * (b2 * b)];
            for t in 0..G {
                m[t][l] = e[l] * p[t] * self.d[t];
            }
        }
        m
    }
}

/// `x` clipped to `[lo, hi]` as plain compares (a NaN stays NaN).
#[inline(always)]
fn clip(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

impl GridInput {
    /// The memberships of (unclipped, possibly NaN) `x`, clipped to `[lo, hi]`.
    #[inline(always)]
    fn eval(&self, x: f64, lo: f64, hi: f64) -> [f64; G] {
        let mut m = [0.0f64; G];
        if x.is_nan() {
            return m; // a NaN input belongs to no term
        }
        let x = clip(x, lo, hi);
        match self {
            GridInput::Gauss { mean, k } => {
                let mut arg = [0.0f64; G];
                for t in 0..G {
                    let z = x - mean[t];
                    arg[t] = -k[t] * z * z;
                }
                exp_neg_lanes(&arg, &mut m);
            }
            GridInput::Uniform(u) => m = u.eval(x),
            GridInput::Terms(terms) => {
                for (m, t) in m.iter_mut().zip(terms) {
                    *m = t.eval(x);
                }
            }
        }
        m
    }
}

/// `out[e] = exp_neg(arg[e])` for `arg[e] <= 0`, bit-identical to [`exp_neg`]: the
/// polynomial on all elements with the argument clamped to the range where it is valid,
/// or 0 where [`exp_neg`] gives 0 (no branches, so the loop vectorises), then, only if
/// there are any, the rare elements between those ranges redone.
#[inline(always)]
// The non-short-circuit `&` of two compares keeps the loop branch-free.
#[allow(clippy::manual_range_contains)]
fn exp_neg_lanes(arg: &[f64], out: &mut [f64]) {
    let mut tail = false;
    for (o, &a) in out.iter_mut().zip(arg) {
        let x = if a > EXP_NEG_POLY_MIN {
            a
        } else {
            EXP_NEG_POLY_MIN
        };
        let p = exp_neg_poly(x);
        *o = if a < EXP_NEG_ZERO_BELOW { 0.0 } else { p };
        tail |= (a < EXP_NEG_POLY_MIN) & (a >= EXP_NEG_ZERO_BELOW);
    }
    if tail {
        for (o, &a) in out.iter_mut().zip(arg) {
            if a < EXP_NEG_POLY_MIN {
                *o = exp_neg(a);
            }
        }
    }
}

/// The compiled fast path (see the module documentation).
#[derive(Clone, Debug)]
pub(crate) struct Grid {
    lo: [f64; 2],
    hi: [f64; 2],
    inputs: [GridInput; 2],
    /// `w[i * G + j]`: weight of the rule on cell `(i, j)`, 0 if there is none.
    w: [f64; CELLS],
    /// The max-aggregation as *lanes* of four cells, output `o`'s being
    /// `lanes[lane_off[o]..lane_off[o + 1]]`. A term's cells are split into consecutive
    /// lanes of four, the last one padded by repeating a cell (max is idempotent).
    /// Fixed-size lanes need no inner loop, and their tree-shaped max keeps the
    /// dependency chains short. [`Grid::infer_lanes`] walks the same list, each cell's
    /// firing a vector of inferences: one flat loop per output, where a loop per term
    /// (of a length that differs between terms and between the FISes of a study's
    /// particles) measured about 10 % slower per 6-DOF step.
    lanes: Vec<Lane>,
    lane_off: Vec<usize>,
    /// Terms of input 0.
    rows: usize,
    /// Terms of input 1.
    cols: usize,
}

/// Four cells of one output term's list: `acc = max(keep * acc, F[cells])` (`keep` is 0
/// on a term's first lane, 1 on the others), then clip level `pos = acc`. The last lane
/// of a term stores its full max; stores only, no read-modify-write of the levels.
#[derive(Clone, Copy, Debug)]
struct Lane {
    cells: [u8; 4],
    pos: u8,
    keep: f64,
}

/// Most outputs on the fast path.
pub(crate) const MAX_GRID_OUTPUTS: usize = 4;

impl Grid {
    /// The fast path for `fis`, or `None` if its structure does not fit.
    pub(crate) fn new(fis: &Fis, plans: &[OutputPlan]) -> Option<Grid> {
        let ins = fis.inputs();
        if ins.len() != 2 || fis.outputs().len() > MAX_GRID_OUTPUTS {
            return None;
        }
        if ins.iter().any(|v| v.terms.len() > G) {
            return None;
        }
        let mut w = [0.0f64; CELLS];
        let mut used = [false; CELLS];
        let mut out_off = vec![0usize];
        for v in fis.outputs() {
            out_off.push(out_off[out_off.len() - 1] + v.terms.len());
        }
        let mut lists: Vec<Vec<u8>> = vec![Vec::new(); out_off[out_off.len() - 1]];
        for r in fis.rules() {
            let (Some(i), Some(j)) = (r.antecedents[0], r.antecedents[1]) else {
                return None;
            };
            if i >= ins[0].terms.len() || j >= ins[1].terms.len() {
                return None; // not a term of the input (a `Fis` never has one)
            }
            let cell = i * G + j;
            if used[cell] {
                return None; // two rules on one cell: leave it to the general path
            }
            used[cell] = true;
            if r.weight <= 0.0 {
                continue; // never fires (w stays 0, the cell is in no list)
            }
            w[cell] = r.weight;
            for (o, c) in r.consequents.iter().enumerate() {
                if let Some(k) = c {
                    lists[out_off[o] + k].push(cell as u8);
                }
            }
        }
        // Position `p` of output `o` is term `order()[p]`, so the clip levels come out in
        // the order the output's centroid plan wants.
        let mut lanes = Vec::new();
        let mut lane_off = vec![0];
        for (o, plan) in plans.iter().enumerate() {
            for (p, &t) in plan.order().iter().enumerate() {
                for (n, chunk) in lists[out_off[o] + t as usize].chunks(4).enumerate() {
                    let mut cells = [chunk[chunk.len() - 1]; 4];
                    cells[..chunk.len()].copy_from_slice(chunk);
                    lanes.push(Lane {
                        cells,
                        pos: p as u8,
                        keep: if n == 0 { 0.0 } else { 1.0 },
                    });
                }
            }
            lane_off.push(lanes.len());
        }
        let input = |v: &super::fis::Variable| {
            let all_gauss = v
                .terms
                .iter()
                .all(|t| matches!(t.mf, MembershipFn::Gaussian { .. }));
            if let Some(u) = Uniform::new(v) {
                GridInput::Uniform(u)
            } else if all_gauss {
                let (mut mean, mut k) = ([0.0; G], [0.0; G]);
                for (t, term) in v.terms.iter().enumerate() {
                    if let MembershipFn::Gaussian { mean: m, sigma } = term.mf {
                        mean[t] = m;
                        k[t] = 0.5 / (sigma * sigma);
                    }
                }
                GridInput::Gauss { mean, k }
            } else {
                GridInput::Terms(v.terms.iter().map(|t| InTerm::new(&t.mf)).collect())
            }
        };
        Some(Grid {
            lo: [ins[0].min, ins[1].min],
            hi: [ins[0].max, ins[1].max],
            inputs: [input(&ins[0]), input(&ins[1])],
            w,
            lanes,
            lane_off,
            rows: ins[0].terms.len(),
            cols: ins[1].terms.len(),
        })
    }

    /// Inference on the fast path (`outputs.len()` outputs, `plans` their centroid plans).
    #[inline]
    pub(crate) fn infer(&self, x: [f64; 2], plans: &[OutputPlan], outputs: &mut [f64]) {
        let a = self.inputs[0].eval(x[0], self.lo[0], self.hi[0]);
        let b = self.inputs[1].eval(x[1], self.lo[1], self.hi[1]);
        // Rows past input 0's terms are never read: leave them 0.
        let mut f = [0.0f64; CELLS];
        for i in 0..self.rows.min(G) {
            for j in 0..G {
                let m = if a[i] < b[j] { a[i] } else { b[j] };
                f[i * G + j] = self.w[i * G + j] * m;
            }
        }
        let max = |x: f64, y: f64| if x > y { x } else { y };
        let at = |c: u8| f[c as usize & (CELLS - 1)];
        for (o, (out, plan)) in outputs.iter_mut().zip(plans).enumerate() {
            let mut alpha = [0.0f64; ALPHA_LEN];
            let mut acc = 0.0f64;
            for l in &self.lanes[self.lane_off[o]..self.lane_off[o + 1]] {
                let c = l.cells;
                let m = max(max(at(c[0]), at(c[1])), max(at(c[2]), at(c[3])));
                acc = max(m, l.keep * acc);
                alpha[l.pos as usize & (MAX_TERMS - 1)] = acc;
            }
            *out = plan.centroid_ordered(&alpha);
        }
    }

    /// The memberships of input `i` for `W` lanes of (unclipped, possibly NaN) values,
    /// term-major: `m[t][l]` is term `t` of lane `l`, bit-identical to
    /// [`GridInput::eval`] lane by lane for the input's own terms (a padding term's row,
    /// which no cell reads, may be 0 instead).
    ///
    /// All-Gaussian inputs are computed term-major directly, every `(term, lane)` element
    /// of the input's own terms with the operations [`GridInput::eval`] applies to it, so
    /// their `exp` polynomials are independent work the CPU overlaps (one lane's eight
    /// terms are only two vectors, whose polynomial is a chain of dependent steps).
    #[inline(always)]
    fn memberships_lanes<const W: usize>(&self, i: usize, x: &[f64; W]) -> [[f64; W]; G] {
        let (lo, hi) = (self.lo[i], self.hi[i]);
        let mut m = [[0.0f64; W]; G];
        // Clipped as in `GridInput::eval` (a NaN lane's terms are zeroed at the end).
        let mut xc = [0.0f64; W];
        let mut nan = false;
        for l in 0..W {
            let v = x[l];
            nan |= v.is_nan();
            xc[l] = clip(v, lo, hi);
        }
        match &self.inputs[i] {
            GridInput::Gauss { mean, k } => {
                // Padding terms (past the input's own) are in no cell: their membership
                // rows stay 0. Their arguments are computed all the same (`k = 0`, finite,
                // not exponentiated): a loop of fixed length measured faster than one over
                // the input's own terms.
                let n = if i == 0 { self.rows } else { self.cols }.min(G);
                let mut arg = [[0.0f64; W]; G];
                for t in 0..G {
                    for l in 0..W {
                        let z = xc[l] - mean[t];
                        arg[t][l] = -k[t] * z * z;
                    }
                }
                exp_neg_lanes(
                    &arg.as_flattened()[..n * W],
                    &mut m.as_flattened_mut()[..n * W],
                );
            }
            GridInput::Uniform(u) => m = u.eval_lanes(&xc),
            GridInput::Terms(_) => {
                for l in 0..W {
                    let ml = self.inputs[i].eval(x[l], lo, hi);
                    for t in 0..G {
                        m[t][l] = ml[t];
                    }
                }
                return m;
            }
        }
        if nan {
            for l in 0..W {
                if x[l].is_nan() {
                    for row in m.iter_mut() {
                        row[l] = 0.0; // a NaN input belongs to no term
                    }
                }
            }
        }
        m
    }

    /// [`infer`](Self::infer) for `W` independent input pairs at once (lane `l` is
    /// `(x[0][l], x[1][l])`); `outputs[o][l]` is output `o` of lane `l`.
    ///
    /// Bit-identical to `W` calls of [`infer`](Self::infer): every lane's memberships
    /// are the same operations ([`memberships_lanes`](Self::memberships_lanes)), its
    /// firings the same `min` and product, its clip levels the max of the same firings (a
    /// max of non-negative, non-NaN numbers does not depend on the order it is taken in),
    /// its centroid
    /// [`OutputPlan::centroid_ordered_lanes`]. Only the layout differs: firings and
    /// levels are stored lane-minor, so aggregation and centroid are loops over
    /// contiguous lanes instead of gathers of single cells. The clip levels are the max of
    /// the same firings as in `infer` (the same four-cell lanes).
    #[inline(always)]
    pub(crate) fn infer_lanes<const W: usize>(
        &self,
        x: [[f64; W]; 2],
        plans: &[OutputPlan],
        outputs: &mut [[f64; W]],
    ) {
        let a = self.memberships_lanes(0, &x[0]);
        let b = self.memberships_lanes(1, &x[1]);
        // The cells of the inputs' terms, written without zeroing the whole grid first
        // (3 KB per six-joint call; about 9 % of a six-joint step in `bench fuzzy`). Cells of rows and
        // columns past the terms stay uninitialised: no lane lists them.
        let mut f = [const { MaybeUninit::<[f64; W]>::uninit() }; CELLS];
        for i in 0..self.rows.min(G) {
            for j in 0..self.cols.min(G) {
                let w = self.w[i * G + j];
                f[i * G + j].write(std::array::from_fn(|l| {
                    let m = if a[i][l] < b[j][l] { a[i][l] } else { b[j][l] };
                    w * m
                }));
            }
        }
        let max = |x: f64, y: f64| if x > y { x } else { y };
        for (o, (out, plan)) in outputs.iter_mut().zip(plans).enumerate() {
            let mut alpha: AlphaLanes<W> = [[0.0f64; W]; ALPHA_LEN];
            let mut acc = [0.0f64; W];
            for ln in &self.lanes[self.lane_off[o]..self.lane_off[o + 1]] {
                let c = ln.cells.map(|c| {
                    let c = c as usize & (CELLS - 1);
                    debug_assert!(c / G < self.rows && c % G < self.cols);
                    // SAFETY: `Grid::new` lists only cells `(i, j)` with `i < rows` and
                    // `j < cols` (it checks), and every such cell is written above.
                    unsafe { f[c].assume_init_ref() }
                });
                for l in 0..W {
                    let m = max(max(c[0][l], c[1][l]), max(c[2][l], c[3][l]));
                    acc[l] = max(m, ln.keep * acc[l]);
                }
                alpha[ln.pos as usize & (MAX_TERMS - 1)] = acc;
            }
            *out = plan.centroid_ordered_lanes(&alpha);
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::fuzzy::default_fis;
    use crate::fuzzy::inference::exp_neg;

    /// The slice `exp` is [`exp_neg`] element by element, bit for bit, in each of its
    /// ranges (the polynomial, the tail below it that goes to libm, exactly 0), mixed
    /// within one slice and alone.
    #[test]
    fn exp_neg_lanes_is_exp_neg_bit_for_bit() {
        let values = [
            -0.0, 0.0, -1e-300, -0.5, -3.0, -40.0, -707.9, -708.0, -708.1, -720.0, -745.9, -746.0,
            -746.1, -1e6,
        ];
        let check = |arg: &[f64]| {
            let mut out = vec![f64::NAN; arg.len()];
            exp_neg_lanes(arg, &mut out);
            for (a, o) in arg.iter().zip(&out) {
                assert_eq!(o.to_bits(), exp_neg(*a).to_bits(), "exp_neg({a})");
            }
        };
        check(&values);
        for n in 1..values.len() {
            for window in values.windows(n) {
                check(window);
            }
        }
    }

    /// Several lanes of the two-`exp` Gaussians are each lane's [`Uniform::eval`], bit
    /// for bit.
    #[test]
    fn uniform_lanes_are_single_evaluations_bit_for_bit() {
        let fis = default_fis();
        let v = &fis.inputs()[0];
        let u = Uniform::new(v).expect("the default FIS's inputs are evenly spaced");
        let xs: Vec<f64> = (0..=300)
            .map(|i| v.min + (v.max - v.min) * i as f64 / 300.0)
            .collect();
        for chunk in xs.chunks_exact(6) {
            let x: [f64; 6] = std::array::from_fn(|l| chunk[l]);
            let m = u.eval_lanes(&x);
            for (l, &xl) in x.iter().enumerate() {
                let want = u.eval(xl);
                for t in 0..G {
                    assert_eq!(m[t][l].to_bits(), want[t].to_bits(), "x={xl} term {t}");
                }
            }
        }
    }

    /// The documented bound of the two-`exp` Gaussians, against libm term by term.
    #[test]
    fn uniform_gaussians_are_within_their_error_bound() {
        let fis = default_fis();
        let v = &fis.inputs()[0];
        let u = Uniform::new(v).expect("the default FIS's inputs are evenly spaced");
        let mut x = v.min;
        while x <= v.max {
            let got = u.eval(x);
            for (t, term) in v.terms.iter().enumerate() {
                let want = term.mf.eval(x);
                let rel = (got[t] - want).abs() / want;
                assert!(
                    rel <= UNIFORM_REL_ERR,
                    "x={x} term {t}: {} vs {want}",
                    got[t]
                );
            }
            for g in &got[v.terms.len()..] {
                assert_eq!(*g, 0.0);
            }
            x += 0.001_7;
        }
        // Uneven spacing or widths fall back to one exp per term.
        let mut spec = crate::fuzzy::SevenTermFis::default();
        spec.inputs[0].x = [1.0, 2.5, 3.0];
        assert!(Uniform::new(&spec.build().unwrap().inputs()[0]).is_none());
    }
}
