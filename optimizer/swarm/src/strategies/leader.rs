//! Leader selection: which solution pulls a particle socially (`g` of the velocity rule).

use rand::Rng;

use crate::archive::Archive;
use crate::state::Solution;

/// How a particle's leader is chosen.
#[derive(Clone, Debug, PartialEq)]
pub enum LeaderSelection {
    /// One objective: the global best (the archive's only member).
    GlobalBest,
    /// Two objectives: binary tournament on crowding distance among archive members
    /// (two drawn uniformly with replacement, the less crowded wins, the first on a tie),
    /// as in MOPSO/SMPSO; it favours sparse regions of the front.
    CrowdingTournament,
}

impl LeaderSelection {
    /// A leader from the (non-empty) archive; `crowding` is `archive.crowding()`.
    pub fn select<'a, R: Rng>(
        &self,
        archive: &'a Archive,
        crowding: &[f64],
        rng: &mut R,
    ) -> &'a Solution {
        let m = archive.members();
        match self {
            LeaderSelection::GlobalBest => &m[0],
            LeaderSelection::CrowdingTournament => {
                if m.len() == 1 {
                    return &m[0];
                }
                let a = rng.random_range(0..m.len());
                let b = rng.random_range(0..m.len());
                if crowding[b] > crowding[a] {
                    &m[b]
                } else {
                    &m[a]
                }
            }
        }
    }
}
