//! Every check of a [`RunConfig`], one named step per table and concern; the first bad
//! field is named in a [`RunConfigError`].

use super::limits::*;
use super::{ReferenceKind, RunConfig, StudyConfig};
use cosim_bus::{MAX_SUBSTEPS, MAX_WORKERS};

/// A config value out of range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("config: {field}: {reason}")]
pub struct RunConfigError {
    /// Dotted field name (`ensemble.lanes`).
    pub field: String,
    /// What is wrong and what is allowed.
    pub reason: String,
}

pub(super) fn bad(field: &str, reason: impl Into<String>) -> RunConfigError {
    RunConfigError {
        field: field.into(),
        reason: reason.into(),
    }
}

/// The reference's per-joint lists against the arm: `amplitude` holds none (derived from
/// the arm), one value (every joint) or one per joint, and a quintic move by it stays
/// within each joint's range (it starts at 0); `home_deg` holds one angle per joint.
fn check_reference_against_arm(
    s: &StudyConfig,
    arm: &cosim_model::model::ArmModel,
) -> Result<(), RunConfigError> {
    let dof = arm.dof();
    let r = &s.reference;
    if r.amplitude.len() > 1 && r.amplitude.len() != dof {
        return Err(bad(
            "study.reference.amplitude",
            format!(
                "has {} values and the arm {dof} joint{}: give one value (for every joint) or {dof}, or none (derived from the arm)",
                r.amplitude.len(),
                if dof == 1 { "" } else { "s" }
            ),
        ));
    }
    if let Some(h) = &r.home_deg {
        if h.len() != dof {
            return Err(bad(
                "study.reference.home_deg",
                format!(
                    "has {} angles and the arm {dof} joints: give one per joint (deg)",
                    h.len()
                ),
            ));
        }
    }
    if let (Some(h), ReferenceKind::Cartesian) = (&r.home_deg, r.kind) {
        for ((j, joint), deg) in arm.joints.iter().enumerate().zip(h) {
            let [lo, hi] = joint.range;
            if !(lo..=hi).contains(&deg.to_radians()) {
                return Err(bad(
                    &format!("study.reference.home_deg[{j}]"),
                    format!(
                        "{} deg is outside joint `{}`'s range [{:.1}, {:.1}] deg: give a home pose within the joint ranges",
                        cosim_model::show(*deg),
                        joint.name,
                        lo.to_degrees(),
                        hi.to_degrees()
                    ),
                ));
            }
        }
    }
    if r.kind != ReferenceKind::Quintic {
        return Ok(());
    }
    let amplitudes = crate::coordinator::reference::quintic_amplitudes(r, arm);
    for (j, (joint, &a)) in arm.joints.iter().zip(&amplitudes).enumerate() {
        let [lo, hi] = joint.range;
        if a < lo || a > hi {
            let given = if r.amplitude.is_empty() {
                "(derived from the arm: none is given) "
            } else {
                ""
            };
            return Err(bad(
                &format!("study.reference.amplitude[{j}]"),
                format!(
                    "a move by {} rad {given}from 0 leaves joint `{}`'s range [{lo:.4}, {hi:.4}] rad ([{:.1}, {:.1}] deg): give a move within it (one value per joint if the joints differ)",
                    cosim_model::show(a),
                    joint.name,
                    lo.to_degrees(),
                    hi.to_degrees()
                ),
            ));
        }
    }
    Ok(())
}

impl StudyConfig {
    /// Checks every study field against `arm`, the study's arm as it was read (on a
    /// `cosim host` agent, the arm the coordinator sent: the model file is not read): the
    /// episode, the reference (alone, then against the arm), the bounds.
    pub(crate) fn validate_for(
        &self,
        arm: &cosim_model::model::ArmModel,
    ) -> Result<(), RunConfigError> {
        self.check_episode()?;
        self.check_reference()?;
        check_reference_against_arm(self, arm)?;
        self.constraints
            .check(arm.dof())
            .map_err(|(field, reason)| bad(&field, reason))?;
        self.check_robust()?;
        self.check_bounds(arm)
    }

    /// `[study.robust]`: its fields, and a plant that can apply variants.
    fn check_robust(&self) -> Result<(), RunConfigError> {
        let r = &self.robust;
        r.validate().map_err(|e| {
            let (field, reason) = e.split_once(": ").unwrap_or(("study.robust", &e));
            bad(field, reason.to_string())
        })?;
        if r.is_on() {
            if let Some(fmu) = &self.fmu {
                return Err(bad(
                    "study.robust",
                    format!(
                        "the FMU plant {} cannot apply plant variants (payload, masses, damping, armature, torque limits): \
                         tune robustly on the built-in rigid or rapier plant, or set study.robust.variants = 0",
                        fmu.file.display()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// `dt`, `duration`, `substeps` and `gravity`.
    fn check_episode(&self) -> Result<(), RunConfigError> {
        let s = self;
        if !(s.dt > 0.0 && s.dt <= 0.1) {
            return Err(bad(
                "study.dt",
                format!("must be in (0, 0.1] s, got {}", s.dt),
            ));
        }
        if s.duration.is_nan() || s.duration <= 0.0 || s.steps() == 0 || s.steps() > 10_000_000 {
            return Err(bad(
                "study.duration",
                format!("must give 1 to 10^7 steps of dt, got {}", s.duration),
            ));
        }
        if s.substeps == 0 || s.substeps > MAX_SUBSTEPS {
            return Err(bad(
                "study.substeps",
                format!("must be 1 to {MAX_SUBSTEPS}"),
            ));
        }
        if let Some(g) = s.gravity.filter(|g| !g.iter().all(|v| v.is_finite())) {
            return Err(bad(
                "study.gravity",
                format!(
                    "must be three finite numbers (m/s², the base frame's x, y, z), got [{}]",
                    g.map(cosim_model::show).join(", ")
                ),
            ));
        }
        Ok(())
    }

    /// `reference.*` on its own: finite amplitudes (or none), speed, move time, radius, home pose.
    fn check_reference(&self) -> Result<(), RunConfigError> {
        let r = &self.reference;
        if !r.amplitude.iter().all(|a| a.is_finite()) {
            return Err(bad(
                "study.reference.amplitude",
                "needs finite values (rad), or none (derived from the arm)",
            ));
        }
        if !(r.speed_mm_s > 0.0 && r.speed_mm_s < 10_000.0) {
            return Err(bad(
                "study.reference.speed_mm_s",
                "must be in (0, 10000) mm/s",
            ));
        }
        if !(r.move_time.is_finite() && r.move_time > 0.0) {
            return Err(bad(
                "study.reference.move_time",
                format!(
                    "must be a finite number of seconds > 0, got {}",
                    r.move_time
                ),
            ));
        }
        if let Some(radius) = r.radius_mm {
            if !(radius.is_finite() && radius > 0.0 && radius <= 10_000.0) {
                return Err(bad(
                    "study.reference.radius_mm",
                    format!(
                        "must be a positive number of mm, at most 10000, got {}",
                        cosim_model::show(radius)
                    ),
                ));
            }
        }
        if let Some(h) = &r.home_deg {
            if h.is_empty() || !h.iter().all(|v| v.is_finite()) {
                return Err(bad(
                    "study.reference.home_deg",
                    "needs one finite angle (deg) per joint",
                ));
            }
        }
        Ok(())
    }

    /// `bounds.*` as they apply to `arm` (given or derived): every range `[lo, hi]` with
    /// `0 <= lo < hi`, within [`MAX_GAIN`] (gains, scale factors) or [`MAX_DOMAIN`] (the
    /// membership domain, whose lower bound is above 0).
    fn check_bounds(&self, arm: &cosim_model::model::ArmModel) -> Result<(), RunConfigError> {
        let bounds = self
            .bounds
            .effective(arm, self.dt)
            .map_err(|(field, reason): (String, String)| bad(&field, reason))?;
        let ranges = bounds
            .gains
            .iter()
            .enumerate()
            .flat_map(|(j, g)| {
                ["kp", "ki", "kd"]
                    .into_iter()
                    .zip(g)
                    .map(move |(n, r)| (format!("study.bounds.{n}[{j}]"), *r))
            })
            .chain(
                ["ke", "kec", "kup", "kui", "kud"]
                    .into_iter()
                    .zip(bounds.scales)
                    .map(|(n, r)| (format!("study.bounds.scales ({n})"), r)),
            )
            .chain(std::iter::once((
                "study.bounds.domain".to_string(),
                bounds.domain,
            )));
        for (field, b) in ranges {
            let field: String = field;
            if !(b[0] >= 0.0 && b[1] > b[0] && b[1].is_finite()) {
                return Err(bad(
                    &field,
                    format!(
                        "must be [lo, hi] with 0 <= lo < hi, both finite, got [{}, {}]{}",
                        b[0],
                        b[1],
                        if b[0] > b[1] { ": swap the two" } else { "" }
                    ),
                ));
            }
            let most = if field == "study.bounds.domain" {
                MAX_DOMAIN
            } else {
                MAX_GAIN
            };
            if b[1] > most {
                return Err(bad(
                    &field,
                    format!(
                        "the upper bound {} is past any arm's need: at most {}",
                        cosim_model::show(b[1]),
                        cosim_model::show(most)
                    ),
                ));
            }
        }
        if bounds.domain[0] <= 0.0 {
            return Err(bad("study.bounds.domain", "the lower bound must be > 0"));
        }
        Ok(())
    }
}

impl RunConfig {
    /// Checks every field: the swarm, the study, the ensemble.
    pub fn validate(&self) -> Result<(), RunConfigError> {
        self.check_swarm()?;
        self.check_study()?;
        self.check_ensemble()
    }

    /// The swarm's own checks, then what a study keeps: at most [`MAX_POPULATION`]
    /// particles, [`MAX_ITERATIONS`] iterations and [`MAX_EVALUATIONS`] evaluations.
    fn check_swarm(&self) -> Result<(), RunConfigError> {
        self.swarm
            .validate()
            .map_err(|e| bad(&format!("swarm.{}", e.field), e.reason))?;
        let sw = &self.swarm;
        for (field, n) in [
            ("swarm.population", sw.population),
            ("swarm.dynamic.max_population", sw.dynamic.max_population),
        ] {
            if n > MAX_POPULATION {
                return Err(bad(
                    field,
                    format!("{n} is more particles than a study runs: at most {MAX_POPULATION}"),
                ));
            }
        }
        if sw.archive_size > MAX_POPULATION {
            return Err(bad(
                "swarm.archive_size",
                format!("must be 1 to {MAX_POPULATION}, got {}", sw.archive_size),
            ));
        }
        if sw.iterations.is_some_and(|i| i > MAX_ITERATIONS) {
            return Err(bad(
                "swarm.iterations",
                format!(
                    "must be 0 to {MAX_ITERATIONS}, got {:?}",
                    sw.iterations.unwrap_or(0)
                ),
            ));
        }
        if let Some(m) = sw.max_evals.filter(|&m| m as u64 > MAX_EVALUATIONS) {
            return Err(bad(
                "swarm.max_evals",
                format!("{m} is more evaluations than a study keeps (each is kept in result.json): at most {MAX_EVALUATIONS}"),
            ));
        }
        let planned = match sw.iterations {
            Some(i) => {
                let per = if sw.algorithm.is_dynamic() {
                    sw.dynamic.max_population.max(sw.population)
                } else {
                    sw.population
                };
                (sw.population as u64).saturating_add((i as u64).saturating_mul(per as u64))
            }
            None => sw.max_evals.unwrap_or(0) as u64,
        };
        if planned > MAX_EVALUATIONS && sw.max_evals.is_none_or(|m| m as u64 > MAX_EVALUATIONS) {
            return Err(bad(
                "swarm.iterations",
                format!("population and iterations plan up to {planned} evaluations, more than a study keeps (each is kept in result.json): at most {MAX_EVALUATIONS}; lower them, or set swarm.max_evals"),
            ));
        }
        Ok(())
    }

    /// The study: a URDF's links only with a model, the arm readable, then
    /// [`StudyConfig::validate_for`] that arm.
    fn check_study(&self) -> Result<(), RunConfigError> {
        let s = &self.study;
        if s.model.is_none() && (s.tip.is_some() || s.base.is_some()) {
            return Err(bad(
                "study.tip",
                "study.tip and study.base name links of a URDF model; give study.model (--model FILE) too",
            ));
        }
        let arm = s.arm_model().map_err(|e| bad("study.model", e))?;
        s.validate_for(&arm)?;
        if let Some(fmu) = &s.fmu {
            let found = cosim_fmu::import::inspect(&fmu.file, arm.dof(), &fmu.map)
                .map_err(|e| bad("study.fmu", e.0))?;
            let gravity = s.gravity();
            if !found.gravity && gravity != [0.0; 3] {
                return Err(bad(
                    "study.fmu",
                    format!(
                        "the FMU `{}` has no gravity parameters (gravity[1..3]) and the study has gravity [{}]: map the FMU's in study.fmu.map.gravity, or set study.gravity = [0, 0, 0] if the FMU models its own",
                        found.model_name,
                        gravity.map(cosim_model::show).join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The ensemble: workers (1 to [`MAX_WORKERS`], or 0 with hosts), host endpoints and
    /// timeout, lanes, timeouts, restarts, run id and plant command.
    fn check_ensemble(&self) -> Result<(), RunConfigError> {
        let e = &self.ensemble;
        if (e.workers == 0 && !e.has_hosts()) || e.workers > MAX_WORKERS {
            return Err(bad(
                "ensemble.workers",
                format!(
                    "must be 1 to {MAX_WORKERS}, got {} (0 only with hosts to serve the run: --connect or --hosts)",
                    e.workers
                ),
            ));
        }
        for endpoint in &e.connect {
            if !endpoint.contains('/') || endpoint.trim() != endpoint || endpoint.len() > 300 {
                return Err(bad(
                    "ensemble.connect",
                    format!("`{endpoint}` is not a Zenoh endpoint such as tcp/10.0.0.2:7447 or tls/host.lab:7447"),
                ));
            }
        }
        if let Some(ms) = e.host_timeout_ms {
            if ms == 0 || ms > MAX_TIMEOUT_MS {
                return Err(bad(
                    "ensemble.host_timeout_ms",
                    format!("must be 1 to {MAX_TIMEOUT_MS} ms (a day), got {ms}"),
                ));
            }
        }
        if cosim_bus::check_lane_count(e.lanes).is_err() {
            return Err(bad(
                "ensemble.lanes",
                format!("must be 1 to {}, got {}", cosim_bus::MAX_LANES, e.lanes),
            ));
        }
        for (field, ms) in [
            ("ensemble.step_timeout_ms", e.step_timeout_ms),
            ("ensemble.startup_timeout_ms", e.startup_timeout_ms),
        ] {
            if ms == 0 || ms > MAX_TIMEOUT_MS {
                return Err(bad(
                    field,
                    format!("must be 1 to {MAX_TIMEOUT_MS} ms (a day), got {ms}"),
                ));
            }
        }
        if e.restarts > MAX_RESTARTS {
            return Err(bad(
                "ensemble.restarts",
                format!("must be 0 to {MAX_RESTARTS}, got {}", e.restarts),
            ));
        }
        if let Some(id) = &e.run_id {
            cosim_bus::RunNamespace::new(id)
                .map_err(|err| bad("ensemble.run_id", err.to_string()))?;
        }
        if matches!(&e.plant_cmd, Some(c) if c.trim().is_empty()) {
            return Err(bad("ensemble.plant_cmd", "is empty"));
        }
        if self.study.fmu.is_some() {
            if e.plant_cmd.is_some() {
                return Err(bad(
                    "ensemble.plant_cmd",
                    "and study.fmu both give the plant: keep one (--plant-cmd or --plant-fmu)",
                ));
            }
            if e.has_hosts() {
                return Err(bad(
                    "study.fmu",
                    "an FMU plant runs on this machine's workers only: hosts (--connect, --hosts) are not sent the FMU; run it without hosts",
                ));
            }
        }
        Ok(())
    }
}
