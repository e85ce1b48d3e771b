//! [`Algorithm`]: which of the three swarms runs, its kebab-case name (TOML, command
//! line) and the two switches it implies (dead zone; dynamic population and adaptive
//! parameters).

use serde::{Deserialize, Serialize};

/// Which of the three swarms to run; all are configurations of one core
/// ([`crate::Swarm`]), not separate loops.
///
/// With the `clap` feature this is a `clap::ValueEnum`: the first paragraph of each
/// variant's documentation is its command-line help.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Algorithm {
    /// Plain PSO.
    ///
    /// Constant inertia and learning factors, velocity clamp, turbulence.
    Pso,
    /// PSO with the dead-zone strategy.
    ///
    /// PSO plus dead-zone re-initialisation (Eq. 15-23).
    DziaPso,
    /// DZIA-PSO with a dynamic population and adaptive parameters.
    ///
    /// DZIA-PSO plus evolutionary-state estimation with a dynamic population (Eq. 24),
    /// adaptive inertia (Eq. 25) and adaptive learning factors (Eq. 26).
    #[default]
    DpDziaPso,
}

impl Algorithm {
    /// The kebab-case name used in TOML and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::Pso => "pso",
            Algorithm::DziaPso => "dzia-pso",
            Algorithm::DpDziaPso => "dp-dzia-pso",
        }
    }

    /// Whether the dead-zone strategy (Eq. 15-23) is on.
    pub fn has_dead_zone(self) -> bool {
        matches!(self, Algorithm::DziaPso | Algorithm::DpDziaPso)
    }

    /// Whether ESE, dynamic population and adaptive inertia / learning factors
    /// (Eq. 24-26) are on.
    pub fn is_dynamic(self) -> bool {
        matches!(self, Algorithm::DpDziaPso)
    }

    /// All three, in the paper's order.
    pub const ALL: [Algorithm; 3] = [Algorithm::Pso, Algorithm::DziaPso, Algorithm::DpDziaPso];
}

impl std::fmt::Display for Algorithm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Algorithm {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Algorithm::ALL
            .into_iter()
            .find(|a| a.name() == s)
            .ok_or_else(|| {
                format!("unknown algorithm `{s}`; expected pso, dzia-pso or dp-dzia-pso")
            })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_unknown_names_are_refused() {
        for a in Algorithm::ALL {
            assert_eq!(a.name().parse::<Algorithm>(), Ok(a));
            assert_eq!(a.to_string(), a.name());
        }
        assert_eq!(
            "PSO".parse::<Algorithm>(),
            Err("unknown algorithm `PSO`; expected pso, dzia-pso or dp-dzia-pso".to_string())
        );
    }

    #[cfg(feature = "clap")]
    #[test]
    fn clap_names_are_the_kebab_case_names() {
        use clap::ValueEnum;
        assert_eq!(Algorithm::value_variants(), &Algorithm::ALL);
        for a in Algorithm::ALL {
            let v = a.to_possible_value().unwrap();
            assert_eq!(v.get_name(), a.name());
        }
    }

    #[test]
    fn toml_names_the_algorithm_in_kebab_case() {
        let c: crate::SwarmConfig =
            toml::from_str("algorithm = \"dzia-pso\"\npopulation = 30\n").unwrap();
        assert_eq!(c.algorithm, Algorithm::DziaPso);
        assert_eq!(c.population, 30);
        assert_eq!(c.inertia, 0.6);
        let back = toml::to_string(&c).unwrap();
        assert!(back.contains("algorithm = \"dzia-pso\""));
    }
}
