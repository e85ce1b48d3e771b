//! Whole-run tests of the executor and the three algorithms on small problems.

use super::*;
use crate::problem::{Batch, Bound, Evaluation, Problem, ProblemError};
use crate::problems::{Rastrigin, Sphere, Zdt, ZdtKind};
use crate::{Mechanisms, Readings};

fn small(algorithm: Algorithm, evals: usize) -> SwarmConfig {
    let mut c = SwarmConfig {
        algorithm,
        population: 20,
        iterations: None,
        max_evals: Some(evals),
        ..SwarmConfig::default()
    };
    c.dynamic.min_population = 10;
    c.dynamic.max_population = 30;
    c.dynamic.step = 3;
    c
}

/// Wraps a problem; returns `Interrupted` on the batch of iteration `at`.
struct InterruptAt<P: ?Sized> {
    at: usize,
    inner: Box<P>,
}

impl<P: Problem + ?Sized> Problem for InterruptAt<P> {
    fn bounds(&self) -> &[Bound] {
        self.inner.bounds()
    }
    fn n_objectives(&self) -> usize {
        self.inner.n_objectives()
    }
    fn evaluate(&mut self, batch: &Batch<'_>) -> Result<Vec<Evaluation>, ProblemError> {
        if batch.iteration == self.at {
            return Err(ProblemError::Interrupted);
        }
        self.inner.evaluate(batch)
    }
}

#[test]
fn same_seed_gives_identical_outcomes_and_other_seeds_differ() {
    for alg in Algorithm::ALL {
        let run = |seed| {
            Executor::new(small(alg, 1500), seed)
                .run(&mut Zdt::new(ZdtKind::Zdt1, 8))
                .unwrap()
        };
        let (a, b, c) = (run(1), run(1), run(2));
        assert_eq!(a, b, "{alg}");
        assert_ne!(a.front, c.front, "{alg}");
    }
}

#[test]
fn budget_is_spent_exactly_even_with_a_dynamic_population() {
    for alg in Algorithm::ALL {
        for evals in [7, 20, 1001, 2345] {
            let mut p = Rastrigin::new(5);
            let mut counted = 0usize;
            let out = Executor::new(small(alg, evals), 3)
                .observer(|r: &IterationReport<'_>| {
                    counted += r.batch.evaluations.len();
                    assert_eq!(r.batch.points.len(), r.batch.evaluations.len());
                    assert_eq!(r.batch.particles.len(), r.batch.evaluations.len());
                })
                .run(&mut p)
                .unwrap();
            assert_eq!(out.evaluations, evals, "{alg} {evals}");
            assert_eq!(counted, evals, "{alg} {evals}");
            assert_eq!(out.termination, TerminationReason::MaxEvaluations);
            assert_eq!(out.history.last().unwrap().evaluations, evals);
        }
    }
}

#[test]
fn iteration_limit_counts_iterations_after_the_initial_population() {
    let c = SwarmConfig {
        algorithm: Algorithm::Pso,
        population: 10,
        iterations: Some(4),
        ..SwarmConfig::default()
    };
    let out = Executor::new(c, 0).run(&mut Sphere::new(3)).unwrap();
    assert_eq!(out.iterations, 4);
    assert_eq!(out.evaluations, 50);
    assert_eq!(out.history.len(), 5);
    assert_eq!(out.termination, TerminationReason::MaxIterations);
}

#[test]
fn resume_from_a_checkpoint_equals_an_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    for alg in Algorithm::ALL {
        for two in [false, true] {
            let problem = || -> Box<dyn crate::problems::TestProblem> {
                if two {
                    Box::new(Zdt::new(ZdtKind::Zdt3, 6))
                } else {
                    Box::new(Rastrigin::new(4))
                }
            };
            let cfg = small(alg, 1200);
            let whole = Executor::new(cfg.clone(), 11)
                .run(problem().as_mut())
                .unwrap();

            let path = dir.path().join(format!("{alg}-{two}.json"));
            let mut broken = InterruptAt {
                inner: problem(),
                at: 17,
            };
            let cut = Executor::new(cfg, 11)
                .checkpoint(&path)
                .run(&mut broken)
                .unwrap();
            assert_eq!(cut.termination, TerminationReason::Interrupted);
            assert_eq!(cut.iterations, 16);

            let resumed = Executor::resume_from(&path)
                .unwrap()
                .run(problem().as_mut())
                .unwrap();
            assert!(resumed == whole, "{alg} two={two}: resumed run differs");
        }
    }
}

#[test]
fn interruption_during_init_is_a_termination_not_an_error() {
    let mut p = InterruptAt {
        inner: Box::new(Sphere::new(2)),
        at: 0,
    };
    let out = Executor::new(small(Algorithm::Pso, 100), 0)
        .run(&mut p)
        .unwrap();
    assert_eq!(out.termination, TerminationReason::Interrupted);
    assert!(out.best.is_none());
}

#[test]
fn resume_with_another_problem_is_refused() {
    let mut saved = None;
    let cfg = small(Algorithm::Pso, 60);
    Executor::new(cfg, 0)
        .checkpoint_with(|c: &Checkpoint| {
            saved = Some(c.clone());
            Ok(())
        })
        .run(&mut Sphere::new(3))
        .unwrap();
    let err = Executor::resume(saved.unwrap())
        .run(&mut Sphere::new(4))
        .unwrap_err();
    assert!(
        matches!(
            err,
            SwarmError::ProblemMismatch {
                expected_dim: 3,
                dim: 4,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn invalid_config_is_reported_by_run() {
    let c = SwarmConfig {
        population: 1,
        ..SwarmConfig::default()
    };
    let err = Executor::new(c, 0).run(&mut Sphere::new(2)).unwrap_err();
    assert_eq!(
        err.to_string(),
        "swarm config: population must be >= 2, got 1"
    );
}

#[test]
fn bad_evaluations_are_errors() {
    struct Nan;
    impl Problem for Nan {
        fn bounds(&self) -> &[Bound] {
            &[Bound { lo: 0.0, hi: 1.0 }]
        }
        fn n_objectives(&self) -> usize {
            1
        }
        fn evaluate(&mut self, b: &Batch<'_>) -> Result<Vec<Evaluation>, ProblemError> {
            Ok(b.points
                .iter()
                .map(|_| Evaluation::ok(vec![f64::NAN]))
                .collect())
        }
    }
    let err = Executor::new(small(Algorithm::Pso, 100), 0)
        .run(&mut Nan)
        .unwrap_err();
    assert!(matches!(err, SwarmError::BadEvaluation(_)));
}

#[test]
fn all_three_minimise_the_sphere() {
    for alg in Algorithm::ALL {
        let out = Executor::new(small(alg, 4000), 5)
            .run(&mut Sphere::new(5))
            .unwrap();
        let f = out.best.unwrap().objectives[0];
        assert!(f < 1e-2, "{alg}: {f}");
        // History best never gets worse.
        for w in out.history.windows(2) {
            assert!(w[1].best[0] <= w[0].best[0]);
        }
    }
}

#[test]
fn two_objective_archive_holds_its_invariants_during_a_run() {
    let mut cfg = small(Algorithm::DpDziaPso, 3000);
    cfg.archive_size = 25;
    let mut checked = 0;
    Executor::new(cfg, 9)
        .observer(|r: &IterationReport<'_>| {
            let m = r.state.archive.members();
            assert!(m.len() <= 25);
            for a in m {
                for b in m {
                    assert!(!dominates(&a.objectives, &b.objectives));
                }
            }
            checked += 1;
        })
        .run(&mut Zdt::new(ZdtKind::Zdt1, 10))
        .unwrap();
    assert!(checked > 10);
}

#[test]
fn dp_dzia_pso_changes_its_population_and_fires_dead_zones() {
    let mut cfg = small(Algorithm::DpDziaPso, 6000);
    cfg.dynamic.converged_below = 0.2;
    cfg.dynamic.jumping_out_above = 0.8;
    cfg.dead_zone.radius = 0.05;
    cfg.dead_zone.patience = 3;
    let out = Executor::new(cfg, 4).run(&mut Rastrigin::new(5)).unwrap();
    let sizes: Vec<usize> = out.history.iter().map(|h| h.population).collect();
    assert!(sizes.iter().any(|&s| s != 20), "population never changed");
    assert!(sizes.iter().all(|&s| (10..=30).contains(&s)));
    assert!(
        out.history.iter().any(|h| h.dead_zone_resets > 0),
        "dead zone never fired"
    );
    let pso = Executor::new(small(Algorithm::Pso, 6000), 4)
        .run(&mut Rastrigin::new(5))
        .unwrap();
    assert!(pso
        .history
        .iter()
        .all(|h| h.dead_zone_resets == 0 && h.population == 20));
}

/// Under the tuned readings with the default dead-zone and ESE settings (nothing set by
/// hand), every mechanism acts in a short run, on one objective and on two: DZIA-PSO's
/// evaluations differ from PSO's for the same seed, DP-DZIA-PSO's population and its
/// Eq. 25-26 factors move, and the records say so.
#[test]
fn each_mechanism_acts_at_the_tuned_defaults() {
    let evals_of = |out: &Outcome| {
        out.history
            .iter()
            .map(|h| h.best.clone())
            .collect::<Vec<_>>()
    };
    for two in [false, true] {
        let run = |alg: Algorithm| {
            let cfg = SwarmConfig {
                algorithm: alg,
                population: 30,
                iterations: Some(20),
                ..SwarmConfig::default()
            };
            let mut cfg = cfg;
            cfg.dynamic.min_population = 15;
            cfg.dynamic.max_population = 60;
            cfg.dynamic.step = 4;
            if two {
                Executor::new(cfg, 3)
                    .run(&mut Zdt::new(ZdtKind::Zdt1, 12))
                    .unwrap()
            } else {
                Executor::new(cfg, 3).run(&mut Rastrigin::new(12)).unwrap()
            }
        };
        let (pso, dz, dp) = (
            run(Algorithm::Pso),
            run(Algorithm::DziaPso),
            run(Algorithm::DpDziaPso),
        );
        let (mp, mz, md) = (
            Mechanisms::of(&pso.history),
            Mechanisms::of(&dz.history),
            Mechanisms::of(&dp.history),
        );
        assert_eq!(mp.dead_zone_resets, 0);
        assert!(
            mz.dead_zone_resets > 0,
            "two={two}: DZIA-PSO's dead zone never acted: {mz:?}"
        );
        assert_ne!(
            evals_of(&pso),
            evals_of(&dz),
            "two={two}: DZIA-PSO ran as PSO"
        );
        assert!(
            md.population_changes > 0,
            "two={two}: population never changed: {md:?}"
        );
        assert!(md.ese_converged + md.ese_jumping_out > 0);
        let spread = |r: Option<[f64; 2]>| r.map_or(0.0, |[lo, hi]| hi - lo);
        assert!(
            spread(md.inertia) > 0.0,
            "two={two}: Eq. 25 constant: {md:?}"
        );
        assert!(
            spread(md.c1) > 0.0 && spread(md.c2) > 0.0,
            "two={two}: Eq. 26 constant: {md:?}"
        );
        assert_eq!(spread(mp.inertia), 0.0);
        assert_eq!(mp.population, [30, 30]);
    }
}

/// The paper's readings replace exactly the non-paper fields.
#[test]
fn paper_readings_are_the_printed_equations() {
    let tuned = SwarmConfig::default();
    let paper = SwarmConfig {
        readings: Readings::Paper,
        ..SwarmConfig::default()
    };
    assert_eq!(tuned.effective(), tuned);
    let e = paper.effective();
    assert_eq!(e.dead_zone.improve_tol, 0.0);
    assert_eq!(e.dynamic.converged_below, 0.0);
    assert_eq!(e.dynamic.jumping_out_above, 1.0);
    assert_eq!(e.dynamic.c_min_multi, 0.0);
    assert_eq!(e.velocity_clamp_multi, 0.08);
    assert_eq!(e.archive_mutation.probability, 0.0);
    assert_eq!(e.population, 200);
    assert_eq!(e.mutation_probability, 0.07);
    let two = crate::strategies::Strategies::from_config(&paper, 2);
    assert!(two.archive_mutation.is_none());
    assert_eq!(two.velocity.clamp, 0.08);
}

/// ZDT1 with the constraint `f1 >= min_f1` (violation `min_f1 - f1` where it is not met).
struct ConstrainedZdt1 {
    inner: Zdt,
    min_f1: f64,
}

impl Problem for ConstrainedZdt1 {
    fn bounds(&self) -> &[Bound] {
        self.inner.bounds()
    }
    fn n_objectives(&self) -> usize {
        2
    }
    fn evaluate(&mut self, batch: &Batch<'_>) -> Result<Vec<Evaluation>, ProblemError> {
        let evals = self.inner.evaluate(batch)?;
        Ok(evals
            .into_iter()
            .map(|e| {
                let v = (self.min_f1 - e.objectives[0]).max(0.0);
                Evaluation::constrained(e.objectives, v)
            })
            .collect())
    }
}

#[test]
fn constrained_fronts_hold_only_feasible_points_when_there_are_any() {
    for alg in Algorithm::ALL {
        let mut p = ConstrainedZdt1 {
            inner: Zdt::new(ZdtKind::Zdt1, 8),
            min_f1: 0.4,
        };
        let out = Executor::new(small(alg, 2000), 3).run(&mut p).unwrap();
        assert!(out.front.len() > 3, "{alg}: {} points", out.front.len());
        for s in &out.front {
            assert!(s.is_feasible(), "{alg}: {s:?}");
            assert!(s.objectives[0] >= 0.4, "{alg}: {s:?}");
        }
        let best = out.best.as_ref().unwrap();
        assert!(best.is_feasible(), "{alg}");
        // Unconstrained, the same run's front reaches below f1 = 0.4.
        let free = Executor::new(small(alg, 2000), 3)
            .run(&mut Zdt::new(ZdtKind::Zdt1, 8))
            .unwrap();
        assert!(free.front.iter().any(|s| s.objectives[0] < 0.4), "{alg}");
    }
}

#[test]
fn with_no_feasible_point_the_front_holds_the_least_violating() {
    for alg in Algorithm::ALL {
        let mut p = ConstrainedZdt1 {
            inner: Zdt::new(ZdtKind::Zdt1, 8),
            min_f1: 2.0,
        };
        let out = Executor::new(small(alg, 1000), 3).run(&mut p).unwrap();
        assert!(!out.front.is_empty(), "{alg}");
        // f1 <= 1 on ZDT1: the least violation is 1, at f1 = 1, and nothing is feasible.
        let least = out
            .front
            .iter()
            .map(|s| s.violation)
            .fold(f64::INFINITY, f64::min);
        for s in &out.front {
            assert!(!s.is_feasible(), "{alg}");
            assert_eq!(s.violation, least, "{alg}");
        }
        assert!(least < 1.05, "{alg}: least violation {least}");
    }
}
