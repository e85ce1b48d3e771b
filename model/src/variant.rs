//! Plant variants: the arms a tuned controller may meet instead of its nominal model.
//!
//! A real arm carries a payload, its link masses and joint friction are not what the CAD
//! file says, its drives are weaker or stronger, its sensors are noisy and its loop has a
//! delay. [`Robust`] (a study's `[study.robust]`) describes how far each may stray
//! ([`Spread`]: a range or a list of values); [`Robust::draw`] draws `variants` of them
//! from a seed, the same ones on every machine; [`Variant::apply`] makes the arm of one
//! variant, and its sensor part (noise, delay) is the controller's to apply.
//!
//! ```
//! use cosim_model::model::ArmModel;
//! use cosim_model::variant::{Robust, Spread};
//! let robust = Robust {
//!     variants: 4,
//!     payload_mass: Some(Spread::Range([0.0, 2.0])),
//!     damping_scale: Some(Spread::Range([0.8, 1.2])),
//!     ..Robust::default()
//! };
//! let arm = ArmModel::paper_6dof();
//! let variants = robust.draw(robust.seed, arm.dof());
//! assert_eq!(variants.len(), 4);
//! let heavier = variants[0].apply(&arm);
//! let total = |a: &ArmModel| a.joints.iter().map(|j| j.link.mass).sum::<f64>();
//! assert!(total(&heavier) >= total(&arm));
//! ```

use crate::model::ArmModel;
use nalgebra::{Matrix3, Vector3};
use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Most control periods of loop delay a variant may have.
pub const MAX_DELAY: u32 = 16;
/// Most variants a study may draw.
pub const MAX_VARIANTS: usize = 1024;
/// Heaviest payload a variant may carry (kg).
pub const MAX_PAYLOAD: f64 = 1e4;

/// How far one quantity may stray: uniformly within a range, or one of a list of values,
/// each equally likely. In a config file a range is `[lo, hi]`, a list
/// `{ values = [a, b, c] }`, and one number the list of that value.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Spread {
    /// Uniform in `[lo, hi]` (`lo <= hi`; equal ends: that value).
    Range([f64; 2]),
    /// One of the values, each equally likely.
    List {
        /// The values (at least one).
        values: Vec<f64>,
    },
}

impl<'de> Deserialize<'de> for Spread {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        const WANT: &str = "a range [lo, hi], a list { values = [a, b, ...] }, or one number";
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = Spread;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(WANT)
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Spread, E> {
                Ok(Spread::List { values: vec![v] })
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Spread, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Spread, E> {
                self.visit_f64(v as f64)
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<Spread, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                match v[..] {
                    [lo, hi] => Ok(Spread::Range([lo, hi])),
                    _ => Err(serde::de::Error::custom(format!(
                        "a range has two numbers, [lo, hi], not {}; for a list of values write {{ values = [...] }}",
                        v.len()
                    ))),
                }
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<Spread, A::Error> {
                let mut values = None;
                while let Some(key) = map.next_key::<String>()? {
                    if key != "values" {
                        return Err(serde::de::Error::custom(format!(
                            "unknown key `{key}`: a list is {{ values = [a, b, ...] }}"
                        )));
                    }
                    values = Some(map.next_value::<Vec<f64>>()?);
                }
                values
                    .map(|values| Spread::List { values })
                    .ok_or_else(|| serde::de::Error::custom("a list is { values = [a, b, ...] }"))
            }
        }
        d.deserialize_any(Visit)
    }
}

impl Spread {
    /// One draw from `rng`.
    fn draw(&self, rng: &mut ChaCha8Rng) -> f64 {
        match self {
            Spread::Range([lo, hi]) => lo + (hi - lo) * rng.random::<f64>(),
            Spread::List { values } => values[rng.random_range(0..values.len().max(1))],
        }
    }

    /// One whole number drawn from `rng`: uniform over the integers of a range (both ends
    /// included), or one of a list's values (which must be whole).
    fn draw_whole(&self, rng: &mut ChaCha8Rng) -> u32 {
        match self {
            Spread::Range([lo, hi]) => {
                let (lo, hi) = (lo.ceil() as u32, hi.floor() as u32);
                rng.random_range(lo..=hi.max(lo))
            }
            Spread::List { .. } => self.draw(rng) as u32,
        }
    }

    /// The values this spread can take: its two ends, or its list.
    fn values(&self) -> &[f64] {
        match self {
            Spread::Range(r) => r,
            Spread::List { values } => values,
        }
    }

    /// Checks the spread of `name`: finite values within `[min, max]`, a range's ends in
    /// order, a list not empty, whole numbers if `whole`.
    fn check(&self, name: &str, min: f64, max: f64, whole: bool) -> Result<(), String> {
        let values = self.values();
        if values.is_empty() {
            return Err(format!(
                "study.robust.{name}: the list has no values; give at least one, or a range [lo, hi]"
            ));
        }
        if let Spread::Range([lo, hi]) = self {
            if lo > hi {
                return Err(format!(
                    "study.robust.{name}: the range [{lo}, {hi}] is upside down; write [low, high]"
                ));
            }
        }
        for &v in values {
            if !(v.is_finite() && v >= min && v <= max) {
                return Err(format!(
                    "study.robust.{name}: {v} is out of range; each value must be from {} to {}",
                    crate::show(min),
                    crate::show(max)
                ));
            }
            if whole && v.fract() != 0.0 && !matches!(self, Spread::Range(_)) {
                return Err(format!(
                    "study.robust.{name}: {v} is not a whole number of control periods"
                ));
            }
        }
        Ok(())
    }
}

/// How a particle's scores over its variants become one: the mean, the worst, or the
/// conditional value at risk (the mean of the worst fraction `alpha`, at least one).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Aggregate {
    /// The mean over the variants.
    Mean,
    /// The worst variant's (the largest: every measure is minimised). The default.
    #[default]
    Worst,
    /// The mean of the worst `ceil(alpha K)` of the `K` variants, `0 < alpha <= 1`.
    Cvar(f64),
}

impl Aggregate {
    /// The aggregate of `values` (one per variant; NaN if there are none).
    pub fn of(&self, values: &[f64]) -> f64 {
        if values.is_empty() {
            return f64::NAN;
        }
        let n = values.len();
        match *self {
            Aggregate::Mean => values.iter().sum::<f64>() / n as f64,
            Aggregate::Worst => values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            Aggregate::Cvar(alpha) => {
                let mut sorted = values.to_vec();
                sorted.sort_by(|a, b| b.total_cmp(a));
                let take = ((alpha * n as f64).ceil() as usize).clamp(1, n);
                sorted[..take].iter().sum::<f64>() / take as f64
            }
        }
    }
}

impl std::fmt::Display for Aggregate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Aggregate::Mean => f.write_str("mean"),
            Aggregate::Worst => f.write_str("worst"),
            Aggregate::Cvar(a) => write!(f, "cvar:{a}"),
        }
    }
}

impl std::str::FromStr for Aggregate {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || {
            format!(
                "`{s}` is not an aggregate; write \"mean\", \"worst\" or \"cvar:ALPHA\" \
                 (the mean of the worst fraction ALPHA of the variants, 0 < ALPHA <= 1, e.g. \"cvar:0.2\")"
            )
        };
        match s {
            "mean" => Ok(Aggregate::Mean),
            "worst" => Ok(Aggregate::Worst),
            _ => {
                let alpha: f64 = s
                    .strip_prefix("cvar:")
                    .and_then(|a| a.trim().parse().ok())
                    .ok_or_else(bad)?;
                if alpha > 0.0 && alpha <= 1.0 {
                    Ok(Aggregate::Cvar(alpha))
                } else {
                    Err(bad())
                }
            }
        }
    }
}

impl Serialize for Aggregate {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Aggregate {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// A study's plant variants (`[study.robust]`): how many, from which seed, how their
/// scores combine, and how far each quantity strays. Every perturbation is optional
/// (absent: nominal). Scales multiply the model's value: `link_mass_scale` a link's mass
/// and inertia (drawn per link), `damping_scale`, `armature_scale` and
/// `torque_limit_scale` a joint's (drawn per joint). The payload is a point mass at the
/// tool, offset by `payload_com` (m, each axis drawn alike, in the last link's axes).
/// `noise_q` and `noise_qd` are the standard deviations of white Gaussian noise on the
/// measured joint angles (rad) and rates (rad/s); `delay` is a whole number of control
/// periods between a measurement and the torque computed from it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Robust {
    /// Number of variants each particle is scored on; 0 (the default): only the nominal
    /// plant, no variants.
    pub variants: usize,
    /// Seed of the variants (default 1): the same seed, the same plants, whatever the
    /// swarm's seed.
    pub seed: u64,
    /// How the scores over the variants combine: "mean", "worst" (the default) or
    /// "cvar:ALPHA".
    pub aggregate: Aggregate,
    /// Payload at the tool (kg).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub payload_mass: Option<Spread>,
    /// Offset of the payload's centre from the tool point (m), per axis.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub payload_com: Option<Spread>,
    /// Scale of each link's mass and inertia.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link_mass_scale: Option<Spread>,
    /// Scale of each joint's viscous damping (friction).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damping_scale: Option<Spread>,
    /// Scale of each joint's armature.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub armature_scale: Option<Spread>,
    /// Scale of each joint's torque limit (the drive's, not the controller's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub torque_limit_scale: Option<Spread>,
    /// Standard deviation of the noise on measured joint angles (rad).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_q: Option<Spread>,
    /// Standard deviation of the noise on measured joint rates (rad/s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_qd: Option<Spread>,
    /// Loop delay (control periods, whole).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub delay: Option<Spread>,
}

impl Default for Robust {
    fn default() -> Self {
        Self {
            variants: 0,
            seed: 1,
            aggregate: Aggregate::default(),
            payload_mass: None,
            payload_com: None,
            link_mass_scale: None,
            damping_scale: None,
            armature_scale: None,
            torque_limit_scale: None,
            noise_q: None,
            noise_qd: None,
            delay: None,
        }
    }
}

impl Robust {
    /// Whether the study scores particles on variants (`variants > 0`).
    pub fn is_on(&self) -> bool {
        self.variants > 0
    }

    /// Checks every field: a count up to [`MAX_VARIANTS`], scales from 0.01 to 100, a
    /// payload from 0 to [`MAX_PAYLOAD`] kg within 10 m of the tool, noise from 0 to 10, a
    /// delay from 0 to [`MAX_DELAY`] periods.
    pub fn validate(&self) -> Result<(), String> {
        if self.variants > MAX_VARIANTS {
            return Err(format!(
                "study.robust.variants = {}: at most {MAX_VARIANTS} variants",
                self.variants
            ));
        }
        let scales = [
            ("link_mass_scale", &self.link_mass_scale),
            ("damping_scale", &self.damping_scale),
            ("armature_scale", &self.armature_scale),
            ("torque_limit_scale", &self.torque_limit_scale),
        ];
        for (name, s) in scales {
            if let Some(s) = s {
                s.check(name, 0.01, 100.0, false)?;
            }
        }
        let others = [
            ("payload_mass", &self.payload_mass, 0.0, MAX_PAYLOAD, false),
            ("payload_com", &self.payload_com, -10.0, 10.0, false),
            ("noise_q", &self.noise_q, 0.0, 10.0, false),
            ("noise_qd", &self.noise_qd, 0.0, 10.0, false),
            ("delay", &self.delay, 0.0, f64::from(MAX_DELAY), true),
        ];
        for (name, s, min, max, whole) in others {
            if let Some(s) = s {
                s.check(name, min, max, whole)?;
            }
        }
        if let Some(Spread::Range([lo, hi])) = &self.delay {
            if lo.ceil() > hi.floor() {
                return Err(format!(
                    "study.robust.delay: the range [{lo}, {hi}] holds no whole number of control periods"
                ));
            }
        }
        Ok(())
    }

    /// The study's [`Robust::variants`] variants of an arm of `dof` joints, drawn from
    /// `seed` (the study's is [`Robust::seed`]; a held-out set takes another): the same
    /// seed and fields give the same variants on every machine. Each variant draws its
    /// fields in a fixed order from one stream, an absent field drawing nothing.
    pub fn draw(&self, seed: u64, dof: usize) -> Vec<Variant> {
        self.draw_n(self.variants, seed, dof)
    }

    /// [`Robust::draw`] of `n` variants instead of the study's count.
    pub fn draw_n(&self, n: usize, seed: u64, dof: usize) -> Vec<Variant> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let mut v = Variant::nominal(dof);
                let rng = &mut rng;
                let one = |s: &Option<Spread>, rng: &mut ChaCha8Rng, nominal: f64| {
                    s.as_ref().map_or(nominal, |s| s.draw(rng))
                };
                v.payload_mass = one(&self.payload_mass, rng, 0.0);
                for c in &mut v.payload_com {
                    *c = one(&self.payload_com, rng, 0.0);
                }
                for (field, spread) in [
                    (&mut v.mass_scale, &self.link_mass_scale),
                    (&mut v.damping_scale, &self.damping_scale),
                    (&mut v.armature_scale, &self.armature_scale),
                    (&mut v.torque_scale, &self.torque_limit_scale),
                ] {
                    for x in field.iter_mut() {
                        *x = one(spread, rng, 1.0);
                    }
                }
                v.noise_q = one(&self.noise_q, rng, 0.0);
                v.noise_qd = one(&self.noise_qd, rng, 0.0);
                v.delay = self.delay.as_ref().map_or(0, |s| s.draw_whole(rng));
                v.noise_seed = rng.next_u64();
                v
            })
            .collect()
    }
}

/// One plant variant: the arm's perturbation (payload, per-link mass scales, per-joint
/// damping, armature and torque-limit scales) and its sensors' (noise, delay).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Variant {
    /// Payload at the tool (kg).
    pub payload_mass: f64,
    /// The payload's centre relative to the tool point, in the last link's axes (m).
    pub payload_com: [f64; 3],
    /// Scale of each link's mass and inertia.
    pub mass_scale: Vec<f64>,
    /// Scale of each joint's damping.
    pub damping_scale: Vec<f64>,
    /// Scale of each joint's armature.
    pub armature_scale: Vec<f64>,
    /// Scale of each joint's torque limit.
    pub torque_scale: Vec<f64>,
    /// Standard deviation of the noise on measured angles (rad).
    pub noise_q: f64,
    /// Standard deviation of the noise on measured rates (rad/s).
    pub noise_qd: f64,
    /// Loop delay (control periods).
    pub delay: u32,
    /// Seed of the noise: the same variant gets the same noise on every lane and machine.
    pub noise_seed: u64,
}

impl Variant {
    /// The nominal plant of an arm of `dof` joints: no payload, every scale 1, no noise,
    /// no delay.
    pub fn nominal(dof: usize) -> Self {
        Self {
            payload_mass: 0.0,
            payload_com: [0.0; 3],
            mass_scale: vec![1.0; dof],
            damping_scale: vec![1.0; dof],
            armature_scale: vec![1.0; dof],
            torque_scale: vec![1.0; dof],
            noise_q: 0.0,
            noise_qd: 0.0,
            delay: 0,
            noise_seed: 0,
        }
    }

    /// The arm of this variant: `arm` with each link's mass and inertia scaled, each
    /// joint's damping, armature and torque limit scaled, and the payload added to the last
    /// link as a point mass at the tool point plus `payload_com` (the link's centre of mass
    /// and inertia move accordingly, by the parallel-axis theorem). The shapes of a link
    /// whose inertia changed are dropped: they no longer give it. Scales missing for a
    /// joint count as 1.
    pub fn apply(&self, arm: &ArmModel) -> ArmModel {
        let mut out = arm.clone();
        let scale = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(1.0);
        for (i, j) in out.joints.iter_mut().enumerate() {
            let s = scale(&self.mass_scale, i);
            if s != 1.0 {
                j.link.mass *= s;
                for x in &mut j.link.inertia {
                    *x *= s;
                }
                j.geometry = None;
            }
            j.damping *= scale(&self.damping_scale, i);
            j.armature *= scale(&self.armature_scale, i);
            j.torque_limit *= scale(&self.torque_scale, i);
        }
        if self.payload_mass > 0.0 {
            if let Some(last) = out.joints.last_mut() {
                let link = &mut last.link;
                let (m, mp) = (link.mass, self.payload_mass);
                let c = Vector3::from(link.com);
                let p = Vector3::from(arm.tool) + Vector3::from(self.payload_com);
                let total = m + mp;
                let centre = (c * m + p * mp) / total;
                let [ixx, iyy, izz, ixy, ixz, iyz] = link.inertia;
                let i_c = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
                let point = |r: Vector3<f64>| {
                    Matrix3::from_diagonal_element(r.norm_squared()) - r * r.transpose()
                };
                let i = i_c + point(c - centre) * m + point(p - centre) * mp;
                link.mass = total;
                link.com = centre.into();
                link.inertia = [
                    i[(0, 0)],
                    i[(1, 1)],
                    i[(2, 2)],
                    i[(0, 1)],
                    i[(0, 2)],
                    i[(1, 2)],
                ];
                last.geometry = None;
            }
        }
        out
    }

    /// Whether the arm part is the nominal arm's (no payload, every scale 1).
    pub fn is_nominal_arm(&self) -> bool {
        let ones = |v: &[f64]| v.iter().all(|&s| s == 1.0);
        self.payload_mass == 0.0
            && ones(&self.mass_scale)
            && ones(&self.damping_scale)
            && ones(&self.armature_scale)
            && ones(&self.torque_scale)
    }

    /// Whether the sensors are ideal (no noise, no delay).
    pub fn is_ideal_sensing(&self) -> bool {
        self.noise_q == 0.0 && self.noise_qd == 0.0 && self.delay == 0
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::dynamics;

    fn robust() -> Robust {
        Robust {
            variants: 8,
            payload_mass: Some(Spread::Range([0.0, 2.0])),
            payload_com: Some(Spread::Range([-0.05, 0.05])),
            link_mass_scale: Some(Spread::Range([0.8, 1.2])),
            damping_scale: Some(Spread::Range([0.8, 1.2])),
            noise_q: Some(Spread::List { values: vec![1e-4] }),
            delay: Some(Spread::Range([0.0, 1.0])),
            ..Robust::default()
        }
    }

    #[test]
    fn variants_are_drawn_alike_from_one_seed_and_differ_with_another() {
        let r = robust();
        r.validate().unwrap();
        let a = r.draw(1, 6);
        assert_eq!(a, r.draw(1, 6));
        assert_ne!(a, r.draw(2, 6));
        assert_eq!(a.len(), 8);
        for v in &a {
            assert!((0.0..=2.0).contains(&v.payload_mass));
            assert!(v.mass_scale.iter().all(|s| (0.8..=1.2).contains(s)));
            assert_eq!(v.armature_scale, vec![1.0; 6]);
            assert_eq!(v.noise_q, 1e-4);
            assert!(v.delay <= 1);
        }
        assert!(a.iter().any(|v| v.delay == 0) && a.iter().any(|v| v.delay == 1));
        // The first of a longer draw are the shorter draw's.
        assert_eq!(r.draw_n(20, 1, 6)[..8], a[..]);
    }

    #[test]
    fn the_payload_moves_the_last_links_mass_centre_and_inertia() {
        // A payload at the tool is, for the dynamics, the arm with a heavier last link:
        // gravity's torque on joint 2 grows by m_p g times the payload's lever arm.
        let arm = ArmModel::paper_6dof();
        let mut v = Variant::nominal(6);
        v.payload_mass = 1.5;
        let heavy = v.apply(&arm);
        heavy.validate().unwrap();
        let last = &heavy.joints[5].link;
        assert!((last.mass - arm.joints[5].link.mass - 1.5).abs() < 1e-12);
        let q = [0.0, -0.5, 0.7, 0.0, 0.3, 0.0];
        let g = [0.0, 0.0, -9.81];
        let zero = [0.0; 6];
        let tau = |a: &ArmModel| {
            let options = dynamics::RneaOptions {
                gravity: g,
                ..dynamics::RneaOptions::default()
            };
            let id = dynamics::InverseDynamics::new(a, options).unwrap();
            let mut t = [0.0; 6];
            id.torques(&q, &zero, &zero, &mut t).unwrap();
            t
        };
        let chain = crate::kinematics::Chain::new(&arm).unwrap();
        let jac = chain.jacobian(&q);
        // τ = Jᵀ F with F = m_p g at the tool point (m, so the Jacobian's metres).
        let (t0, t1) = (tau(&arm), tau(&heavy));
        for i in 0..6 {
            let expected: f64 = (0..3).map(|r| jac[(r, i)] * 1.5 * -g[r]).sum::<f64>();
            assert!(
                ((t1[i] - t0[i]) - expected).abs() < 1e-9 * (1.0 + expected.abs()),
                "joint {i}: {} vs {expected}",
                t1[i] - t0[i]
            );
        }
        // Scales multiply; missing ones count as 1.
        let mut s = Variant::nominal(2);
        s.mass_scale = vec![2.0, 1.0];
        s.damping_scale = vec![0.5, 1.0];
        let scaled = s.apply(&arm);
        assert_eq!(scaled.joints[0].link.mass, 2.0 * arm.joints[0].link.mass);
        assert_eq!(scaled.joints[0].damping, 0.5 * arm.joints[0].damping);
        assert_eq!(scaled.joints[3], arm.joints[3]);
        assert!(Variant::nominal(6).is_nominal_arm());
        assert_eq!(Variant::nominal(6).apply(&arm), arm);
    }

    #[test]
    fn aggregates_take_the_mean_the_worst_or_the_worst_fraction() {
        let v = [1.0, 4.0, 2.0, 3.0];
        assert_eq!(Aggregate::Mean.of(&v), 2.5);
        assert_eq!(Aggregate::Worst.of(&v), 4.0);
        assert_eq!("cvar:0.5".parse::<Aggregate>().unwrap().of(&v), 3.5);
        assert_eq!(Aggregate::Cvar(0.01).of(&v), 4.0);
        for bad in ["cvar:0", "cvar:1.5", "median", "cvar:x"] {
            assert!(bad.parse::<Aggregate>().unwrap_err().contains("\"mean\""));
        }
        assert_eq!(Aggregate::Cvar(0.2).to_string(), "cvar:0.2");
    }

    #[test]
    fn bad_spreads_are_refused_in_words() {
        let bad = |r: Robust, what: &str| {
            let e = r.validate().unwrap_err();
            assert!(e.contains(what), "{e}");
        };
        bad(
            Robust {
                payload_mass: Some(Spread::Range([2.0, 0.0])),
                ..Robust::default()
            },
            "upside down",
        );
        bad(
            Robust {
                damping_scale: Some(Spread::Range([0.0, 1.0])),
                ..Robust::default()
            },
            "out of range",
        );
        bad(
            Robust {
                delay: Some(Spread::List { values: vec![0.5] }),
                ..Robust::default()
            },
            "whole number",
        );
        bad(
            Robust {
                noise_q: Some(Spread::List { values: vec![] }),
                ..Robust::default()
            },
            "no values",
        );
        bad(
            Robust {
                variants: MAX_VARIANTS + 1,
                ..Robust::default()
            },
            "at most",
        );
        for (text, what) in [
            (
                "payload_mass = \"heavy\"",
                "a range [lo, hi], a list { values = [a, b, ...] }, or one number",
            ),
            ("payload_mass = [1, 2, 3]", "a range has two numbers"),
            ("payload_mass = { value = [1] }", "unknown key `value`"),
        ] {
            let e = toml::from_str::<Robust>(text).unwrap_err().to_string();
            assert!(e.contains(what), "{text}: {e}");
        }
        let one: Robust = toml::from_str("noise_q = 1e-5\ndelay = 1").unwrap();
        assert_eq!(one.noise_q, Some(Spread::List { values: vec![1e-5] }));
        assert_eq!(one.delay, Some(Spread::List { values: vec![1.0] }));
        let toml_text = "variants = 4\naggregate = \"cvar:0.25\"\npayload_mass = [0, 2]\ndelay = { values = [0, 1] }\n";
        let r: Robust = toml::from_str(toml_text).unwrap();
        assert_eq!(r.aggregate, Aggregate::Cvar(0.25));
        assert_eq!(r.payload_mass, Some(Spread::Range([0.0, 2.0])));
        assert_eq!(
            r.delay,
            Some(Spread::List {
                values: vec![0.0, 1.0]
            })
        );
    }
}
