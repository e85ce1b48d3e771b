//! [`SwarmConfig::validate`]: the range of every field, checked before a run starts, and
//! [`ConfigError`], which names the first bad field and says what it must be.

use super::SwarmConfig;

/// A [`SwarmConfig`] field out of range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("swarm config: {field} {reason}")]
pub struct ConfigError {
    /// The offending field, dotted for nested ones (`dead_zone.radius`).
    pub field: &'static str,
    /// What is wrong, with the value given.
    pub reason: String,
}

fn err(field: &'static str, reason: String) -> Result<(), ConfigError> {
    Err(ConfigError { field, reason })
}

/// `v` must be finite and in the closed interval [`lo`, `hi`].
fn check_range(field: &'static str, v: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
    if !(v.is_finite() && v >= lo && v <= hi) {
        return err(field, format!("must be in [{lo}, {hi}], got {v}"));
    }
    Ok(())
}

/// `v` must be a positive fraction, in (0, 1].
fn check_fraction(field: &'static str, v: f64) -> Result<(), ConfigError> {
    if !(v.is_finite() && v > 0.0 && v <= 1.0) {
        return err(field, format!("must be in (0, 1], got {v}"));
    }
    Ok(())
}

impl SwarmConfig {
    /// Checks every field; the error names the first bad one (in this order: the budget,
    /// the particles' motion, the dead zone, the dynamic population, the archive-guided
    /// mutation).
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.check_budget()?;
        self.check_motion()?;
        self.check_dead_zone()?;
        self.check_dynamic()?;
        self.check_archive_mutation()
    }

    /// Population, iterations and evaluation budget.
    fn check_budget(&self) -> Result<(), ConfigError> {
        if self.population < 2 {
            return err(
                "population",
                format!("must be >= 2, got {}", self.population),
            );
        }
        if self.iterations.is_none() && self.max_evals.is_none() {
            return err(
                "iterations",
                "and max_evals cannot both be unlimited".into(),
            );
        }
        if self.max_evals == Some(0) {
            return err("max_evals", "must be >= 1, got 0".into());
        }
        Ok(())
    }

    /// Inertia, learning factors, velocity clamps, turbulence, personal-best swap and the
    /// archive's size.
    fn check_motion(&self) -> Result<(), ConfigError> {
        check_range("inertia", self.inertia, 0.0, 2.0)?;
        check_range("c1", self.c1, 0.0, 10.0)?;
        check_range("c2", self.c2, 0.0, 10.0)?;
        check_fraction("velocity_clamp", self.velocity_clamp)?;
        check_fraction("velocity_clamp_multi", self.velocity_clamp_multi)?;
        check_range(
            "velocity_leader_spread",
            self.velocity_leader_spread,
            0.0,
            2.0,
        )?;
        check_range("mutation_probability", self.mutation_probability, 0.0, 1.0)?;
        if !(self.mutation_eta.is_finite() && self.mutation_eta >= 0.0) {
            return err(
                "mutation_eta",
                format!("must be >= 0, got {}", self.mutation_eta),
            );
        }
        check_range("pbest_swap", self.pbest_swap, 0.0, 1.0)?;
        if self.archive_size < 1 {
            return err(
                "archive_size",
                format!("must be >= 1, got {}", self.archive_size),
            );
        }
        Ok(())
    }

    /// `dead_zone.*` (Eq. 15-23).
    fn check_dead_zone(&self) -> Result<(), ConfigError> {
        let dz = &self.dead_zone;
        check_fraction("dead_zone.radius", dz.radius)?;
        check_range("dead_zone.improve_tol", dz.improve_tol, 0.0, 0.999)?;
        check_range(
            "dead_zone.patience_fraction",
            dz.patience_fraction,
            0.0,
            1.0,
        )?;
        check_range("dead_zone.radius_spread", dz.radius_spread, 0.0, 1.0)?;
        if dz.max_zones < 2 {
            return err(
                "dead_zone.max_zones",
                format!("must be > 1 (Eq. 20 needs K^max > 1), got {}", dz.max_zones),
            );
        }
        Ok(())
    }

    /// `dynamic.*` (Eq. 24-26), and the population within its range (DP-DZIA-PSO).
    fn check_dynamic(&self) -> Result<(), ConfigError> {
        let dy = &self.dynamic;
        if dy.min_population < 2 {
            return err(
                "dynamic.min_population",
                format!("must be >= 2, got {}", dy.min_population),
            );
        }
        if dy.max_population < dy.min_population {
            return err(
                "dynamic.max_population",
                format!(
                    "must be >= dynamic.min_population ({}), got {}",
                    dy.min_population, dy.max_population
                ),
            );
        }
        if self.algorithm.is_dynamic()
            && !(dy.min_population..=dy.max_population).contains(&self.population)
        {
            return err(
                "population",
                format!(
                    "must lie in dynamic.min_population..=dynamic.max_population ({}..={}), got {}; choose a population in that range or widen the range",
                    dy.min_population, dy.max_population, self.population
                ),
            );
        }
        check_range("dynamic.converged_below", dy.converged_below, 0.0, 1.0)?;
        check_range("dynamic.jumping_out_above", dy.jumping_out_above, 0.0, 1.0)?;
        if dy.jumping_out_above <= dy.converged_below {
            return err(
                "dynamic.jumping_out_above",
                format!(
                    "must be > dynamic.converged_below ({}), got {}",
                    dy.converged_below, dy.jumping_out_above
                ),
            );
        }
        check_range("dynamic.k_multi", dy.k_multi, 0.0, 3.5)?;
        check_range("dynamic.w_min", dy.w_min, 0.0, 2.0)?;
        check_range("dynamic.w_max", dy.w_max, dy.w_min, 2.0)?;
        check_range("dynamic.k1", dy.k1, 0.0, 3.5)?;
        check_range("dynamic.k2", dy.k2, 0.0, 3.5)?;
        check_range("dynamic.c_min", dy.c_min, 0.0, 3.5)?;
        check_range("dynamic.c_min_multi", dy.c_min_multi, 0.0, 3.5)
    }

    /// `archive_mutation.*`.
    fn check_archive_mutation(&self) -> Result<(), ConfigError> {
        let am = &self.archive_mutation;
        check_range("archive_mutation.probability", am.probability, 0.0, 1.0)?;
        check_range("archive_mutation.start", am.start, 0.0, 1.0)?;
        check_range("archive_mutation.crossover", am.crossover, 0.0, 1.0)?;
        check_range("archive_mutation.scale", am.scale, 0.0, 2.0)?;
        if !(am.eta.is_finite() && am.eta >= 0.0) {
            return err(
                "archive_mutation.eta",
                format!("must be >= 0, got {}", am.eta),
            );
        }
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn rejects_small_population_naming_the_field() {
        let c = SwarmConfig {
            population: 1,
            ..SwarmConfig::default()
        };
        let e = c.validate().unwrap_err();
        assert_eq!(
            e.to_string(),
            "swarm config: population must be >= 2, got 1"
        );
    }

    #[test]
    fn rejects_bad_nested_fields() {
        let mut c = SwarmConfig::default();
        c.dead_zone.max_zones = 1;
        assert_eq!(c.validate().unwrap_err().field, "dead_zone.max_zones");
        let mut c = SwarmConfig::default();
        c.dynamic.k1 = 4.0;
        assert_eq!(c.validate().unwrap_err().field, "dynamic.k1");
        let c = SwarmConfig {
            velocity_clamp: 0.0,
            ..SwarmConfig::default()
        };
        assert_eq!(c.validate().unwrap_err().field, "velocity_clamp");
    }
}
