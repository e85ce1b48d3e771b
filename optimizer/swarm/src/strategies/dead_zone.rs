//! The dead-zone strategy of DZIA-PSO (Eq. 15-23).
//!
//! How the equations are read (docs/paper.md, readings 6-8), in the order the core applies them:
//!
//! 1. **Swarm test, Eq. 15-18.** Fitness is minimised, so "max" reads "best". At the end
//!    of each iteration `F_best` (Eq. 15) is the best personal-best scalar fitness and
//!    `F_mean` (Eq. 16) their mean over the particles that had a personal best before the
//!    iteration; `H1` (Eq. 17) = `F_best` strictly improved, `H2` (Eq. 18) = `F_mean`
//!    strictly improved. Both old and new personal bests are scored with the *same*
//!    (current) [`Scalarizer`](crate::Scalarizer). If `H1 && H2` the swarm evolves
//!    normally and no dead zone acts in the next iteration.
//! 2. **Who is in a dead zone.** Every personal best `P_j` is the centre of a potential
//!    dead zone of radius `d_r` (RMS distance in the unit box, see
//!    [`unit_distance`]). When the swarm does not evolve normally,
//!    particle `i` is caught if its personal best has not improved for `patience`
//!    iterations and its position lies strictly inside the dead zone of a particle `j`
//!    with a strictly better personal best (the nearest such `j`, lowest index on ties).
//! 3. **Count `K`.** Each iteration in which at least one particle is caught adds one dead
//!    zone; `K` is capped at `K^max`.
//! 4. **Re-initialisation, Eq. 19-21.** The caught particle restarts at
//!    `P_N + (sigma_1 - sigma_2) X^max_K` around its *own* personal best `P_N`, with
//!    `sigma_1, sigma_2 ~ U[0, 1]` drawn per coordinate; its velocity is zeroed and its
//!    personal best kept. `x^max` (Eq. 21) is the width of each variable's range. Eq. 20
//!    as printed, `x^max / max{1, K^max - 1}`, does not depend on `K`; we read the
//!    `K^max` inside the braces as `K`, the dead zones so far:
//!    `X^max_K = x^max / max{1, K - 1}`, a range that shrinks as dead zones accumulate,
//!    from the full range (K <= 2) down to `x^max / (K^max - 1)`. Coordinates that leave
//!    the box are reflected back into it.
//! 5. **Exclusion, Eq. 22-23.** If the restarted particle still lies within `d_r` of the
//!    dead-zone centre `P_j`, it is pushed radially out of the zone. Eq. 23 as printed,
//!    `X / (1 - sharing)`, scales the coordinates about the origin and blows up as the
//!    particles coincide (docs/paper.md, reading 8); we read it relative to the centre:
//!    `X_new = P_j + (X - P_j) / (1 - sharing(d))` with `sharing(d) = 1 - d/d_r`
//!    (Eq. 22), which puts the particle on the zone's rim at distance `d_r`. At `d = 0` a
//!    random direction is used. The result is clamped to the bounds.

use rand::Rng;

use super::unit_distance;
use crate::problem::Bound;
use crate::state::{Evolution, Particle};

/// Dead-zone parameters (see the module doc for the rules).
#[derive(Clone, Debug, PartialEq)]
pub struct DeadZone {
    /// Radius `d_r` (unit-box RMS distance).
    pub radius: f64,
    /// Iterations without personal-best improvement before a particle can be caught.
    pub patience: usize,
    /// `K^max`.
    pub max_zones: usize,
    /// Relative improvement H1/H2 need (0: the strict test).
    pub improve_tol: f64,
    /// The radius is at least this fraction of the swarm's mean distance (0: fixed).
    pub radius_spread: f64,
}

impl DeadZone {
    /// For each particle, `Some(j)` if it is caught in the dead zone of particle `j`
    /// (rule 2). `pbest_fitness[i]` is the scalar fitness of particle `i`'s personal best
    /// (ignored for fresh particles). `evolution` is H1/H2 of the last iteration (`None`
    /// before the first: nothing is caught).
    pub fn caught(
        &self,
        particles: &[Particle],
        pbest_fitness: &[f64],
        evolution: Option<Evolution>,
        bounds: &[Bound],
    ) -> Vec<Option<usize>> {
        let mut out = vec![None; particles.len()];
        match evolution {
            Some(e) if !e.is_normal() => {}
            _ => return out,
        }
        for (i, p) in particles.iter().enumerate() {
            if p.is_fresh() || p.stall < self.patience {
                continue;
            }
            let mut nearest: Option<(f64, usize)> = None;
            for (j, q) in particles.iter().enumerate() {
                let Some(qb) = &q.best else { continue };
                if j == i || pbest_fitness[j] >= pbest_fitness[i] {
                    continue;
                }
                let d = unit_distance(&p.position, &qb.params, bounds);
                if d < self.radius && nearest.is_none_or(|(dn, _)| d < dn) {
                    nearest = Some((d, j));
                }
            }
            out[i] = nearest.map(|(_, j)| j);
        }
        out
    }

    /// This iteration's dead zone: the radius `radius`, or under the tuned readings at
    /// least `radius_spread` times the swarm's mean distance between positions (Eq. 24's
    /// `d_i`, averaged), for both the catch (rule 2) and the exclusion (rule 5).
    pub fn for_swarm(&self, particles: &[Particle], bounds: &[Bound]) -> DeadZone {
        let mut dz = self.clone();
        if self.radius_spread > 0.0 && particles.len() >= 2 {
            let pos: Vec<&[f64]> = particles.iter().map(|p| p.position.as_slice()).collect();
            let d = super::population::mean_distances(&pos, bounds);
            let mean = d.iter().sum::<f64>() / d.len() as f64;
            dz.radius = self.radius.max(self.radius_spread * mean);
        }
        dz
    }

    /// H1 or H2 (Eq. 17-18): whether `new` improves on `old` by more than the relative
    /// tolerance (strictly, with none).
    pub fn improved(&self, new: f64, old: f64) -> bool {
        new < old - self.improve_tol * old.abs()
    }

    /// Eq. 20 as read (rule 4): the re-initialisation range per variable after `k` dead
    /// zones, `width / max{1, min(k, K^max) - 1}`.
    pub fn range(&self, k: usize, bounds: &[Bound]) -> Vec<f64> {
        let div = (k.min(self.max_zones).saturating_sub(1)).max(1) as f64;
        bounds.iter().map(|b| b.width() / div).collect()
    }

    /// Eq. 19 (rule 4): a restart position around the personal best `p_n`.
    pub fn reset<R: Rng>(
        &self,
        rng: &mut R,
        p_n: &[f64],
        range: &[f64],
        bounds: &[Bound],
    ) -> Vec<f64> {
        p_n.iter()
            .zip(range)
            .zip(bounds)
            .map(|((p, r), b)| {
                let s1: f64 = rng.random();
                let s2: f64 = rng.random();
                reflect(p + (s1 - s2) * r, *b)
            })
            .collect()
    }

    /// Eq. 22: `sharing(d) = 1 - d/d_r` inside the radius, 0 outside.
    pub fn sharing(&self, d: f64) -> f64 {
        if d < self.radius {
            1.0 - d / self.radius
        } else {
            0.0
        }
    }

    /// Eq. 23 as read (rule 5): pushes `x` out of the dead zone centred at `centre`;
    /// returns whether it moved.
    pub fn exclude<R: Rng>(
        &self,
        rng: &mut R,
        x: &mut [f64],
        centre: &[f64],
        bounds: &[Bound],
    ) -> bool {
        let d = unit_distance(x, centre, bounds);
        let sh = self.sharing(d);
        if sh <= 0.0 {
            return false;
        }
        if d > 0.0 {
            let f = 1.0 / (1.0 - sh);
            for k in 0..x.len() {
                x[k] = bounds[k].clamp(centre[k] + (x[k] - centre[k]) * f);
            }
        } else {
            // Coincident: a random direction, scaled to the rim in unit-box RMS distance.
            let dir: Vec<f64> = (0..x.len())
                .map(|_| rng.random::<f64>() * 2.0 - 1.0)
                .collect();
            let norm = (dir.iter().map(|v| v * v).sum::<f64>() / x.len() as f64)
                .sqrt()
                .max(1e-300);
            for k in 0..x.len() {
                x[k] = bounds[k].clamp(centre[k] + dir[k] / norm * self.radius * bounds[k].width());
            }
        }
        true
    }
}

/// Reflects `x` into `[lo, hi]` (folding as often as needed).
pub fn reflect(x: f64, b: Bound) -> f64 {
    let w = b.width();
    let mut t = (x - b.lo).rem_euclid(2.0 * w);
    if t > w {
        t = 2.0 * w - t;
    }
    b.clamp(b.lo + t)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::state::{ParticleId, Solution};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn particle(id: u64, x: &[f64], pbest: &[f64], stall: usize) -> Particle {
        Particle {
            id: ParticleId(id),
            position: x.to_vec(),
            velocity: vec![0.0; x.len()],
            objectives: vec![0.0],
            violation: 0.0,
            best: Some(Solution::new(pbest.to_vec(), vec![0.0])),
            stall,
        }
    }

    fn dz() -> DeadZone {
        DeadZone {
            improve_tol: 0.0,
            radius_spread: 0.0,
            radius: 0.1,
            patience: 3,
            max_zones: 5,
        }
    }

    const ABNORMAL: Option<Evolution> = Some(Evolution {
        h1: false,
        h2: true,
    });
    const NORMAL: Option<Evolution> = Some(Evolution { h1: true, h2: true });

    fn swarm() -> (Vec<Particle>, Vec<f64>, Vec<Bound>) {
        let b = vec![Bound::new(0.0, 1.0); 2];
        let ps = vec![
            particle(0, &[0.5, 0.5], &[0.5, 0.5], 0),  // the best
            particle(1, &[0.52, 0.5], &[0.6, 0.6], 5), // stalled, inside 0's zone
            particle(2, &[0.9, 0.9], &[0.9, 0.9], 5),  // stalled, far from better bests
            particle(3, &[0.51, 0.5], &[0.4, 0.4], 1), // inside 0's zone but improving
        ];
        (ps, vec![0.0, 1.0, 2.0, 3.0], b)
    }

    #[test]
    fn fires_for_a_stalled_particle_inside_a_better_zone() {
        let (ps, f, b) = swarm();
        assert_eq!(
            dz().caught(&ps, &f, ABNORMAL, &b),
            vec![None, Some(0), None, None]
        );
    }

    #[test]
    fn does_not_fire_when_the_swarm_evolves_normally_or_before_any_iteration() {
        let (ps, f, b) = swarm();
        assert_eq!(dz().caught(&ps, &f, NORMAL, &b), vec![None; 4]);
        assert_eq!(dz().caught(&ps, &f, None, &b), vec![None; 4]);
    }

    #[test]
    fn does_not_fire_inside_a_worse_particles_zone() {
        let (mut ps, mut f, b) = swarm();
        // Particle 1 is now the best: nobody better to be caught by.
        f[1] = -1.0;
        ps.truncate(2);
        f.truncate(2);
        assert_eq!(dz().caught(&ps, &f, ABNORMAL, &b), vec![None, None]);
    }

    #[test]
    fn eq_20_range_shrinks_with_k_and_stops_at_k_max() {
        let b = [Bound::new(-1.0, 1.0)];
        let z = dz();
        assert_eq!(z.range(0, &b), vec![2.0]);
        assert_eq!(z.range(2, &b), vec![2.0]);
        assert_eq!(z.range(3, &b), vec![1.0]);
        assert_eq!(z.range(5, &b), vec![0.5]);
        assert_eq!(z.range(50, &b), vec![0.5]);
    }

    #[test]
    fn eq_19_reset_stays_within_range_and_bounds() {
        let b = vec![Bound::new(0.0, 1.0); 3];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let z = dz();
        let range = vec![0.1; 3];
        for _ in 0..100 {
            let x = z.reset(&mut rng, &[0.5, 0.02, 0.99], &range, &b);
            assert!((x[0] - 0.5).abs() <= 0.1);
            assert!(x.iter().all(|v| (0.0..=1.0).contains(v)));
        }
    }

    #[test]
    fn eq_22_23_exclusion_moves_to_the_rim() {
        let b = vec![Bound::new(0.0, 1.0); 2];
        let z = dz();
        assert_eq!(z.sharing(0.05), 0.5);
        assert_eq!(z.sharing(0.2), 0.0);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let c = [0.5, 0.5];
        let mut x = [0.52, 0.5];
        assert!(z.exclude(&mut rng, &mut x, &c, &b));
        assert!((unit_distance(&x, &c, &b) - 0.1).abs() < 1e-12);
        let mut y = [0.5, 0.5];
        assert!(z.exclude(&mut rng, &mut y, &c, &b));
        assert!((unit_distance(&y, &c, &b) - 0.1).abs() < 1e-9);
        let mut far = [0.9, 0.9];
        assert!(!z.exclude(&mut rng, &mut far, &c, &b));
        assert_eq!(far, [0.9, 0.9]);
    }

    #[test]
    fn reflect_folds_into_the_box() {
        let b = Bound::new(0.0, 1.0);
        assert!((reflect(1.25, b) - 0.75).abs() < 1e-15);
        assert!((reflect(-0.25, b) - 0.25).abs() < 1e-15);
        assert_eq!(reflect(0.5, b), 0.5);
    }
}
