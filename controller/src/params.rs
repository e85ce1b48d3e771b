//! The fuzzy PID's parameter vector for the optimiser: layout, bounds, decode, encode.
//!
//! # Layout, version 1 ([`LAYOUT_VERSION`])
//! The vector is the concatenation of the *free* groups, in this order (a group that is
//! not free takes its values from the layout's [`FuzzyPidDesign`] `fixed`):
//!
//! | group | count | entries | bounds (defaults, [`ParamBounds`]) |
//! |---|---|---|---|
//! | [`scales`](ParamGroups::scales) | 5 (or 5 x dof if `per_joint_scales`, joint-major) | `ke, kec, kup, kui, kud` | `ke, kec` [0, 100], `kup` [0, 200], `kui` [0, 100], `kud` [0, 20] |
//! | [`weights`](ParamGroups::weights) | 49 | rule weight, rows e NB..PB, columns ec NB..PB | [0, 1] |
//! | [`placement`](ParamGroups::placement) | 20 | per variable e, ec, dKp, dKi, dKd: `D, u1, u2, u3` | `D` [0.5, 10], `u` [0, 1] |
//! | [`consequents`](ParamGroups::consequents) | 147 | per rule (e-major, then ec), per output dKp, dKi, dKd | [0, 7) |
//! | [`base_gains`](ParamGroups::base_gains) | 3 x dof | per joint `Kp0, Ki0, Kd0` | `Kp0` [0, 1000], `Ki0` [0, 500], `Kd0` [0, 100] |
//!
//! Decoding (every vector inside the bounds is a valid controller; values outside are
//! clamped into them, NaN is an error):
//! - **placement** (Table 6): `D` is the domain, universe `[-D, D]`; the three `u` are
//!   sorted, `s1 <= s2 <= s3`, and the vertex positions are
//!   `X_k = D (k g + (1 - 3 g) s_k)`, `g` = [`MIN_GAP`], so `0 < X1 < X2 < X3 <= D` with
//!   gaps of at least `g D`; NS, NM, NB mirror PS, PM, PB, Z is at 0;
//! - **consequents** (Tables 7-9): `floor(x)` clamped to 0..=6 is the term NB..PB, so a
//!   continuous swarm moves a consequent by moving across integer boundaries; encoding
//!   writes `term + 0.5`;
//! - everything else is used as is.
//!
//! With all groups free and shared scale factors the length is `221 + 3 dof`.

use crate::fuzzy::{FisError, Placement, SevenTermFis};
use crate::fuzzy_pid::{FuzzyPid, FuzzyPidError, ScaleFactors};
use crate::pid::PidGains;
use serde::{Deserialize, Serialize};

/// The version of the layout described in this module.
pub const LAYOUT_VERSION: u32 = 1;

/// Minimum gap between decoded vertex positions, as a fraction of the domain.
pub const MIN_GAP: f64 = 0.02;

/// Which parameter groups the optimiser moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ParamGroups {
    /// The five scale factors `ke, kec, kup, kui, kud`. Default true.
    pub scales: bool,
    /// The 49 rule weights. Default true.
    pub weights: bool,
    /// Membership-function placement (Table 6). Default true.
    pub placement: bool,
    /// The 147 rule consequents (Tables 7-9). Default true.
    pub consequents: bool,
    /// Base gains `Kp0, Ki0, Kd0` per joint. Default true.
    pub base_gains: bool,
}

impl ParamGroups {
    /// Every group free.
    pub const ALL: ParamGroups = ParamGroups {
        scales: true,
        weights: true,
        placement: true,
        consequents: true,
        base_gains: true,
    };
    /// What §2.4.2 names: scale factors and rule weights.
    pub const PAPER_MINIMAL: ParamGroups = ParamGroups {
        scales: true,
        weights: true,
        placement: false,
        consequents: false,
        base_gains: false,
    };
}

impl Default for ParamGroups {
    fn default() -> Self {
        ParamGroups::ALL
    }
}

/// Search bounds of the continuous groups (rule weights are always [0, 1], vertex
/// fractions [0, 1], consequents [0, 7)).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParamBounds {
    /// `[lo, hi]` of `ke, kec, kup, kui, kud`. Default `[0, 100], [0, 100], [0, 200],
    /// [0, 100], [0, 20]`.
    pub scales: [[f64; 2]; 5],
    /// `[lo, hi]` of a variable's domain `D`. Default `[0.5, 10]` (Table 6 has 2.86..10).
    pub domain: [f64; 2],
    /// `[lo, hi]` of `Kp0, Ki0, Kd0`. Default `[0, 1000], [0, 500], [0, 100]`.
    pub base_gains: [[f64; 2]; 3],
}

impl Default for ParamBounds {
    fn default() -> Self {
        ParamBounds {
            scales: [
                [0.0, 100.0],
                [0.0, 100.0],
                [0.0, 200.0],
                [0.0, 100.0],
                [0.0, 20.0],
            ],
            domain: [0.5, 10.0],
            base_gains: [[0.0, 1000.0], [0.0, 500.0], [0.0, 100.0]],
        }
    }
}

/// Every parameter of a fuzzy PID for `dof` joints, decoded.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FuzzyPidDesign {
    /// The FIS: placement, consequents, weights.
    pub fis: SevenTermFis,
    /// Scale factors per joint.
    pub scales: Vec<ScaleFactors>,
    /// Base gains per joint.
    pub base: Vec<PidGains>,
}

impl FuzzyPidDesign {
    /// The paper's FIS (Table 2), unit scale factors and the given base gains per joint.
    pub fn with_base_gains(base: Vec<PidGains>) -> Self {
        FuzzyPidDesign {
            fis: SevenTermFis::default(),
            scales: vec![ScaleFactors::default(); base.len()],
            base,
        }
    }

    /// Builds the controller.
    pub fn build(&self) -> Result<FuzzyPid, ParamsError> {
        let fis = self.fis.build()?;
        Ok(FuzzyPid::new(&fis, self.scales.clone(), self.base.clone())?)
    }
}

/// Why a parameter vector or layout was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ParamsError {
    /// The vector has the wrong length for the layout.
    #[error("`FuzzyPidLayout`: expected {expected} parameters, got {got}")]
    BadLen {
        /// The layout's length.
        expected: usize,
        /// The vector's length.
        got: usize,
    },
    /// An entry is NaN.
    #[error("`FuzzyPidLayout`: parameter {index} ({name}) is NaN")]
    NaN {
        /// Its index.
        index: usize,
        /// Its name.
        name: String,
    },
    /// The layout is inconsistent (fixed design for another number of joints, bad
    /// bounds, no free group).
    #[error("`FuzzyPidLayout`: {0}")]
    BadLayout(String),
    /// The decoded FIS is invalid (a bug: decoding should prevent it).
    #[error("decoded FIS is invalid: {0}")]
    Fis(#[from] FisError),
    /// The decoded controller is invalid.
    #[error("{0}")]
    Controller(#[from] FuzzyPidError),
}

/// The layout of the parameter vector of a fuzzy PID for `dof` joints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FuzzyPidLayout {
    /// Layout version, [`LAYOUT_VERSION`].
    pub version: u32,
    /// Number of joints.
    pub dof: usize,
    /// Which groups are free.
    pub groups: ParamGroups,
    /// One set of scale factors for all joints (false: one per joint). Default true.
    pub shared_scales: bool,
    /// Search bounds.
    pub bounds: ParamBounds,
    /// Values of the groups that are not free.
    pub fixed: FuzzyPidDesign,
}

const VAR_NAMES: [&str; 5] = ["e", "ec", "dKp", "dKi", "dKd"];
const SCALE_NAMES: [&str; 5] = ["ke", "kec", "kup", "kui", "kud"];
const TERMS: [&str; 7] = ["NB", "NM", "NS", "Z", "PS", "PM", "PB"];

impl FuzzyPidLayout {
    /// A layout for `dof` joints with the given free groups, default bounds, shared scale
    /// factors, and fixed values from the paper (Table 2, unit scale factors) with base
    /// gains `Kp0 = 100, Ki0 = 10, Kd0 = 10` for every joint.
    pub fn new(dof: usize, groups: ParamGroups) -> Self {
        FuzzyPidLayout {
            version: LAYOUT_VERSION,
            dof,
            groups,
            shared_scales: true,
            bounds: ParamBounds::default(),
            fixed: FuzzyPidDesign::with_base_gains(vec![
                PidGains {
                    kp: 100.0,
                    ki: 10.0,
                    kd: 10.0
                };
                dof
            ]),
        }
    }

    /// Sets the values used for the groups that are not free (and the starting point
    /// [`encode`](Self::encode) gives).
    #[must_use]
    pub fn with_fixed(mut self, fixed: FuzzyPidDesign) -> Self {
        self.fixed = fixed;
        self
    }

    /// Sets the bounds.
    #[must_use]
    pub fn with_bounds(mut self, bounds: ParamBounds) -> Self {
        self.bounds = bounds;
        self
    }

    /// One set of scale factors for all joints (true, the default) or one per joint.
    #[must_use]
    pub fn with_shared_scales(mut self, shared: bool) -> Self {
        self.shared_scales = shared;
        self
    }

    /// Checks the layout: version, `dof >= 1`, fixed design sized for `dof`, bounds
    /// ordered and finite, at least one free group.
    pub fn validate(&self) -> Result<(), ParamsError> {
        let bad = |m: String| Err(ParamsError::BadLayout(m));
        if self.version != LAYOUT_VERSION {
            return bad(format!(
                "version {} is not supported, expected {LAYOUT_VERSION}",
                self.version
            ));
        }
        if self.dof == 0 {
            return bad("dof must be >= 1".into());
        }
        if self.fixed.scales.len() != self.dof || self.fixed.base.len() != self.dof {
            return bad(format!(
                "fixed design has {} scale sets and {} base gains, expected {} (dof)",
                self.fixed.scales.len(),
                self.fixed.base.len(),
                self.dof
            ));
        }
        let b = &self.bounds;
        let all = b
            .scales
            .iter()
            .chain(std::iter::once(&b.domain))
            .chain(b.base_gains.iter());
        for [lo, hi] in all {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi && *lo >= 0.0) {
                return bad(format!(
                    "bounds [{lo}, {hi}] must be finite with 0 <= lo <= hi"
                ));
            }
        }
        if b.domain[0] <= 0.0 {
            return bad("the domain's lower bound must be > 0".into());
        }
        if self.is_empty() {
            return bad("no parameter group is free".into());
        }
        Ok(())
    }

    fn scale_sets(&self) -> usize {
        if self.shared_scales {
            1
        } else {
            self.dof
        }
    }

    /// Length of the parameter vector.
    pub fn len(&self) -> usize {
        let g = &self.groups;
        (g.scales as usize) * 5 * self.scale_sets()
            + (g.weights as usize) * 49
            + (g.placement as usize) * 20
            + (g.consequents as usize) * 147
            + (g.base_gains as usize) * 3 * self.dof
    }

    /// Whether no group is free.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Per entry, a name and its `[lo, hi]` bounds, in layout order.
    pub fn entries(&self) -> Vec<(String, [f64; 2])> {
        let mut v = Vec::with_capacity(self.len());
        let g = &self.groups;
        let b = &self.bounds;
        if g.scales {
            for j in 0..self.scale_sets() {
                for (k, n) in SCALE_NAMES.iter().enumerate() {
                    let name = if self.shared_scales {
                        n.to_string()
                    } else {
                        format!("{n}[{j}]")
                    };
                    v.push((name, b.scales[k]));
                }
            }
        }
        if g.weights {
            for ti in TERMS {
                for tj in TERMS {
                    v.push((format!("w[{ti}][{tj}]"), [0.0, 1.0]));
                }
            }
        }
        if g.placement {
            for var in VAR_NAMES {
                v.push((format!("{var}.D"), b.domain));
                for k in 1..=3 {
                    v.push((format!("{var}.u{k}"), [0.0, 1.0]));
                }
            }
        }
        if g.consequents {
            for ti in TERMS {
                for tj in TERMS {
                    for out in &VAR_NAMES[2..] {
                        v.push((format!("{out}[{ti}][{tj}]"), [0.0, 7.0]));
                    }
                }
            }
        }
        if g.base_gains {
            for j in 0..self.dof {
                for (k, n) in ["Kp0", "Ki0", "Kd0"].iter().enumerate() {
                    v.push((format!("{n}[{j}]"), b.base_gains[k]));
                }
            }
        }
        v
    }

    /// Lower and upper bounds, in layout order.
    pub fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        self.entries()
            .into_iter()
            .map(|(_, [lo, hi])| (lo, hi))
            .unzip()
    }

    /// Decodes a parameter vector into a design (clamping into the bounds).
    pub fn decode_design(&self, params: &[f64]) -> Result<FuzzyPidDesign, ParamsError> {
        self.validate()?;
        if params.len() != self.len() {
            return Err(ParamsError::BadLen {
                expected: self.len(),
                got: params.len(),
            });
        }
        let entries = self.entries();
        let mut x = Vec::with_capacity(params.len());
        for (i, (&p, (name, [lo, hi]))) in params.iter().zip(entries).enumerate() {
            if p.is_nan() {
                return Err(ParamsError::NaN { index: i, name });
            }
            x.push(p.clamp(lo, hi));
        }
        let mut d = self.fixed.clone();
        let mut it = x.into_iter();
        let mut next = || it.next().unwrap_or(0.0); // lengths checked above
        let g = self.groups;
        if g.scales {
            let sets: Vec<ScaleFactors> = (0..self.scale_sets())
                .map(|_| ScaleFactors::from_array([next(), next(), next(), next(), next()]))
                .collect();
            d.scales = (0..self.dof)
                .map(|j| sets[if self.shared_scales { 0 } else { j }])
                .collect();
        }
        if g.weights {
            for row in d.fis.weights.iter_mut() {
                for w in row.iter_mut() {
                    *w = next();
                }
            }
        }
        if g.placement {
            for v in 0..5 {
                let domain = next();
                let mut u = [next(), next(), next()];
                u.sort_by(f64::total_cmp);
                let xs = [0usize, 1, 2]
                    .map(|k| domain * ((k + 1) as f64 * MIN_GAP + (1.0 - 3.0 * MIN_GAP) * u[k]));
                let p = Placement { domain, x: xs };
                if v < 2 {
                    d.fis.inputs[v] = p;
                } else {
                    d.fis.outputs[v - 2] = p;
                }
            }
        }
        if g.consequents {
            for row in d.fis.table.iter_mut() {
                for cell in row.iter_mut() {
                    for c in cell.iter_mut() {
                        *c = (next().floor() as i64).clamp(0, 6) as u8;
                    }
                }
            }
        }
        if g.base_gains {
            for b in d.base.iter_mut() {
                *b = PidGains {
                    kp: next(),
                    ki: next(),
                    kd: next(),
                };
            }
        }
        Ok(d)
    }

    /// Decodes a parameter vector into a ready controller.
    pub fn decode(&self, params: &[f64]) -> Result<FuzzyPid, ParamsError> {
        self.decode_design(params)?.build()
    }

    /// Encodes a design (the inverse of [`decode_design`](Self::decode_design) up to
    /// clamping and the vertex minimum gap). With shared scale factors, joint 0's are
    /// written.
    pub fn encode(&self, d: &FuzzyPidDesign) -> Result<Vec<f64>, ParamsError> {
        self.validate()?;
        if d.scales.len() != self.dof || d.base.len() != self.dof {
            return Err(ParamsError::BadLayout(format!(
                "design has {} scale sets and {} base gains, expected {} (dof)",
                d.scales.len(),
                d.base.len(),
                self.dof
            )));
        }
        let mut v = Vec::with_capacity(self.len());
        let g = self.groups;
        if g.scales {
            for j in 0..self.scale_sets() {
                v.extend(d.scales[j].to_array());
            }
        }
        if g.weights {
            v.extend(d.fis.weights.iter().flatten());
        }
        if g.placement {
            for p in d.fis.inputs.iter().chain(d.fis.outputs.iter()) {
                v.push(p.domain);
                for k in 0..3 {
                    let frac = p.x[k] / p.domain;
                    v.push(
                        ((frac - (k + 1) as f64 * MIN_GAP) / (1.0 - 3.0 * MIN_GAP)).clamp(0.0, 1.0),
                    );
                }
            }
        }
        if g.consequents {
            v.extend(
                d.fis
                    .table
                    .iter()
                    .flatten()
                    .flatten()
                    .map(|&t| t as f64 + 0.5),
            );
        }
        if g.base_gains {
            for b in &d.base {
                v.extend([b.kp, b.ki, b.kd]);
            }
        }
        let (lo, hi) = self.bounds();
        Ok(v.iter()
            .zip(lo.iter().zip(&hi))
            .map(|(x, (l, h))| x.clamp(*l, *h))
            .collect())
    }
}

/// A parameter vector with its layout: the JSON file `cosim fuzzy export` reads.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParamsFile {
    /// The layout; when absent, readers assume [`FuzzyPidLayout::new`] with every group
    /// free and `dof` from the vector's length (`221 + 3 dof`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layout: Option<FuzzyPidLayout>,
    /// The parameter vector.
    pub params: Vec<f64>,
}

impl ParamsFile {
    /// The layout, or the default one inferred from the vector's length.
    pub fn layout(&self) -> Result<FuzzyPidLayout, ParamsError> {
        if let Some(l) = &self.layout {
            return Ok(l.clone());
        }
        let n = self.params.len();
        if n > 221 && (n - 221).is_multiple_of(3) {
            Ok(FuzzyPidLayout::new((n - 221) / 3, ParamGroups::ALL))
        } else {
            Err(ParamsError::BadLayout(format!(
                "no `layout` given and {n} parameters is not 221 + 3 dof (the all-groups layout); \
                 add the `layout` object written by the optimiser"
            )))
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::needless_range_loop)]
mod tests {
    use super::*;
    use crate::fuzzy::TABLE_2;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn lengths_and_bounds_follow_the_groups() {
        let l = FuzzyPidLayout::new(6, ParamGroups::ALL);
        assert_eq!(l.len(), 221 + 18);
        let (lo, hi) = l.bounds();
        assert_eq!(lo.len(), l.len());
        assert!(lo.iter().zip(&hi).all(|(a, b)| a <= b));
        assert_eq!(FuzzyPidLayout::new(6, ParamGroups::PAPER_MINIMAL).len(), 54);
        assert_eq!(
            FuzzyPidLayout::new(2, ParamGroups::ALL)
                .with_shared_scales(false)
                .len(),
            10 + 216 + 6
        );
    }

    #[test]
    fn random_vectors_inside_the_bounds_always_decode_to_valid_controllers() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for shared in [true, false] {
            let l = FuzzyPidLayout::new(6, ParamGroups::ALL).with_shared_scales(shared);
            let (lo, hi) = l.bounds();
            for case in 0..200 {
                let p: Vec<f64> = lo
                    .iter()
                    .zip(&hi)
                    .map(|(&a, &b)| match rng.random_range(0..10) {
                        0 => a, // the edges, where sorting and flooring are tested hardest
                        1 => b,
                        _ => rng.random_range(a..=b),
                    })
                    .collect();
                let d = l
                    .decode_design(&p)
                    .unwrap_or_else(|e| panic!("case {case}: {e}"));
                for pl in d.fis.inputs.iter().chain(&d.fis.outputs) {
                    assert!(pl.is_valid(), "case {case}: {pl:?}");
                    assert!(pl.x[2] <= pl.domain * (1.0 + 1e-12));
                }
                assert!(d.fis.table.iter().flatten().flatten().all(|&t| t <= 6));
                let pid = d.build().unwrap_or_else(|e| panic!("case {case}: {e}"));
                let mut st = pid.new_state();
                for j in 0..6 {
                    let u = pid.step(
                        j,
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-5.0..5.0),
                        1e-3,
                        100.0,
                        &mut st[j],
                    );
                    assert!(u.is_finite() && u.abs() <= 100.0);
                }
            }
        }
    }

    #[test]
    fn out_of_bounds_is_clamped_and_nan_and_bad_lengths_are_errors() {
        let l = FuzzyPidLayout::new(1, ParamGroups::ALL);
        let mut p = vec![1e9; l.len()];
        assert!(l.decode(&p).is_ok());
        p.iter_mut().for_each(|x| *x = -1e9);
        assert!(l.decode(&p).is_ok());
        p[3] = f64::NAN;
        assert!(matches!(
            l.decode(&p),
            Err(ParamsError::NaN { index: 3, .. })
        ));
        assert!(matches!(l.decode(&p[1..]), Err(ParamsError::BadLen { .. })));
    }

    #[test]
    fn encode_then_decode_gives_back_the_default_design() {
        let l = FuzzyPidLayout::new(3, ParamGroups::ALL);
        let p = l.encode(&l.fixed).expect("encodes");
        let d = l.decode_design(&p).expect("decodes");
        assert_eq!(d.fis.table, TABLE_2);
        assert_eq!(d.fis.weights, l.fixed.fis.weights);
        assert_eq!(d.scales, l.fixed.scales);
        assert_eq!(d.base, l.fixed.base);
        for (a, b) in d
            .fis
            .inputs
            .iter()
            .chain(&d.fis.outputs)
            .zip(l.fixed.fis.inputs.iter().chain(&l.fixed.fis.outputs))
        {
            assert_eq!(a.domain, b.domain);
            for k in 0..3 {
                assert!((a.x[k] - b.x[k]).abs() < 1e-12, "{a:?} vs {b:?}");
            }
        }
    }

    #[test]
    fn a_params_file_without_layout_infers_the_default() {
        let l = FuzzyPidLayout::new(6, ParamGroups::ALL);
        let f = ParamsFile {
            layout: None,
            params: l.encode(&l.fixed).expect("encodes"),
        };
        assert_eq!(f.layout().expect("inferred"), l);
        assert!(ParamsFile {
            layout: None,
            params: vec![0.0; 10]
        }
        .layout()
        .is_err());
    }
}
