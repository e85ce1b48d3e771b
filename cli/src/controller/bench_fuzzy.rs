//! `cosim bench fuzzy`: the cost of one fuzzy inference and of one 6-DOF fuzzy-PID step.

use anyhow::Result;
use clap::Args;
use cosim_controller::fuzzy::{default_fis, Placement, SevenTermFis};
use cosim_controller::params::FuzzyPidDesign;
use cosim_controller::pid::PidGains;
use cosim_controller::{FuzzyPid, ScaleFactors};
use std::hint::black_box;
use std::time::Instant;

/// Arguments of `cosim bench fuzzy`.
#[derive(Debug, Args)]
pub struct BenchFuzzyArgs {
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Timed rounds; the median is reported.
    #[arg(long, default_value_t = 7, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=10_000))]
    pub rounds: usize,
    /// Seconds per round (approximately).
    #[arg(long, default_value_t = 0.2, value_parser = crate::args::positive, allow_negative_numbers = true, allow_negative_numbers = true)]
    pub seconds: f64,
}

/// A small deterministic generator (xorshift) for the benchmark inputs.
fn inputs(n: usize) -> Vec<(f64, f64)> {
    let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    // Mostly inside the universe [-3, 3], some beyond it.
    (0..n)
        .map(|_| (8.0 * next() - 4.0, 8.0 * next() - 4.0))
        .collect()
}

/// (median, minimum) nanoseconds per call of `f` over the rounds (called with an index
/// into the inputs). On a shared machine the minimum is the less disturbed figure.
fn time_ns(rounds: usize, seconds: f64, mut f: impl FnMut(usize)) -> (f64, f64) {
    // Calibrate the batch so a round lasts about `seconds`.
    let mut batch = 1024usize;
    loop {
        let t = Instant::now();
        for i in 0..batch {
            f(i);
        }
        if t.elapsed().as_secs_f64() > 0.02 || batch > 1 << 28 {
            let per = t.elapsed().as_secs_f64() / batch as f64;
            batch = ((seconds / per) as usize).max(1024);
            break;
        }
        batch *= 4;
    }
    let mut samples: Vec<f64> = (0..rounds.max(1))
        .map(|_| {
            let t = Instant::now();
            for i in 0..batch {
                f(i);
            }
            t.elapsed().as_secs_f64() * 1e9 / batch as f64
        })
        .collect();
    samples.sort_by(f64::total_cmp);
    (samples[samples.len() / 2], samples[0])
}

/// Sorted placements as the optimiser leaves them: the outer vertex inside the universe.
const SORTED_PLACES: [(f64, [f64; 3]); 5] = [
    (5.0, [0.7, 1.9, 3.6]),
    (4.0, [0.4, 1.5, 3.1]),
    (6.0, [1.1, 2.0, 4.4]),
    (2.5, [0.3, 0.9, 1.7]),
    (8.0, [2.0, 3.5, 6.5]),
];

/// Free placements (`vertices = "free"`, the paper preset): the paper's Table 6, point B,
/// unsorted and beyond D (its dKp X3 is the printed 3.14, not pi).
#[allow(clippy::approx_constant)]
const FREE_PLACES: [(f64, [f64; 3]); 5] = [
    (3.581, [0.308, 1.561, 3.422]),
    (3.589, [0.058, 0.589, 3.483]),
    (3.295, [3.254, 3.164, 3.140]),
    (10.0, [9.675, 9.916, 9.986]),
    (9.954, [9.208, 9.846, 9.92]),
];

/// Free placements with outer sets cut by the universe's edge (cut pairs in the
/// centroid), as most of the paper preset's particles have: Table 6, point A (its ec and
/// dKp have `X3 > D`).
const FREE_CUT_PLACES: [(f64, [f64; 3]); 5] = [
    (4.341, [0.797, 2.288, 3.958]),
    (9.9, [0.042, 2.479, 9.947]),
    (4.008, [1.153, 2.155, 4.143]),
    (10.0, [9.324, 9.951, 9.48]),
    (10.0, [8.417, 9.452, 10.0]),
];

/// A FIS as the optimiser leaves it: the given placements, uneven weights, a reshuffled
/// rule table.
fn tuned_fis(places: [(f64, [f64; 3]); 5]) -> Result<cosim_controller::fuzzy::Fis> {
    let mut d = SevenTermFis::default();
    for (p, (domain, x)) in d.inputs.iter_mut().chain(d.outputs.iter_mut()).zip(places) {
        *p = Placement { domain, x };
    }
    for (i, row) in d.weights.iter_mut().enumerate() {
        for (j, w) in row.iter_mut().enumerate() {
            *w = 0.3 + 0.7 * (((i * 7 + j) * 37 % 11) as f64 / 10.0);
        }
    }
    for (i, row) in d.table.iter_mut().enumerate() {
        for (j, cell) in row.iter_mut().enumerate() {
            for (o, t) in cell.iter_mut().enumerate() {
                *t = ((i * 3 + j * 5 + o * 2 + usize::from(*t)) % 7) as u8;
            }
        }
    }
    Ok(d.build()?)
}

/// (median, minimum) ns of one `pid.step_all` of 6 joints, inputs from `xs`.
fn time_step(pid: &FuzzyPid, xs: &[(f64, f64)], rounds: usize, seconds: f64) -> (f64, f64) {
    let mut state = pid.new_state();
    let u_max = [100.0; 6];
    let mut torque = [0.0; 6];
    let (mut e, mut ec) = ([0.0; 6], [0.0; 6]);
    time_ns(rounds, seconds, |i| {
        for j in 0..6 {
            let (a, b) = xs[(i * 6 + j) % xs.len()];
            e[j] = 0.3 * a;
            ec[j] = b;
        }
        pid.step_all(
            black_box(&e),
            black_box(&ec),
            1e-3,
            &u_max,
            &mut state,
            &mut torque,
        );
        black_box(&torque);
    })
}

/// Runs the benchmark.
pub fn run(args: BenchFuzzyArgs) -> Result<()> {
    const N: usize = 4096;
    let xs = inputs(N);
    let engine = default_fis().compile();
    let (ns_inf, ns_inf_min) = time_ns(args.rounds, args.seconds, |i| {
        let (e, ec) = xs[i % N];
        black_box(engine.infer_array::<2, 3>([black_box(e), black_box(ec)]));
    });
    let tuned = tuned_fis(SORTED_PLACES)?.compile();
    let (ns_tuned, ns_tuned_min) = time_ns(args.rounds, args.seconds, |i| {
        let (e, ec) = xs[i % N];
        black_box(tuned.infer_array::<2, 3>([black_box(1.5 * e), black_box(1.5 * ec)]));
    });
    let free = tuned_fis(FREE_PLACES)?.compile();
    let (ns_free, ns_free_min) = time_ns(args.rounds, args.seconds, |i| {
        let (e, ec) = xs[i % N];
        black_box(free.infer_array::<2, 3>([black_box(1.5 * e), black_box(1.5 * ec)]));
    });
    let design = FuzzyPidDesign::with_base_gains(vec![
        PidGains {
            kp: 100.0,
            ki: 10.0,
            kd: 10.0
        };
        6
    ]);
    let pid = design.build()?;
    let (ns_step, ns_step_min) = time_step(&pid, &xs, args.rounds, args.seconds);
    // The paper preset's kind of controller: free vertices with cut outer sets, per-joint
    // scale factors.
    let scales = (0..6)
        .map(|j| ScaleFactors {
            ke: 2.0 + j as f64,
            kec: 1.0 + 0.5 * j as f64,
            kup: 10.0,
            kui: 1.0,
            kud: 1.0,
        })
        .collect();
    let free_pid = FuzzyPid::new(&tuned_fis(FREE_CUT_PLACES)?, scales, design.base.clone())?;
    let (ns_free_step, ns_free_step_min) = time_step(&free_pid, &xs, args.rounds, args.seconds);
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "ns_per_inference": ns_inf,
                "ns_per_controller_step": ns_step,
                "ns_per_inference_min": ns_inf_min,
                "ns_per_tuned_inference": ns_tuned,
                "ns_per_tuned_inference_min": ns_tuned_min,
                "ns_per_free_vertex_inference": ns_free,
                "ns_per_free_vertex_inference_min": ns_free_min,
                "free_vertex_over_tuned": ns_free / ns_tuned,
                "ns_per_controller_step_min": ns_step_min,
                "ns_per_cut_free_vertex_controller_step": ns_free_step,
                "ns_per_cut_free_vertex_controller_step_min": ns_free_step_min,
                "dof": 6,
                "fis": "default (paper §2.3.2, Table 2)",
                "rounds": args.rounds,
            })
        );
    } else {
        println!("fuzzy inference (e, ec -> dKp, dKi, dKd), default FIS: {ns_inf:.1} ns (median; min {ns_inf_min:.1})");
        println!("fuzzy inference, a tuned FIS (as a study's):      {ns_tuned:.1} ns (median; min {ns_tuned_min:.1})");
        println!("fuzzy inference, free vertices (Table 6, point B): {ns_free:.1} ns (median; min {ns_free_min:.1}; {:.2}x the tuned FIS)", ns_free / ns_tuned);
        println!("6-DOF fuzzy-PID controller step:                      {ns_step:.1} ns (median; min {ns_step_min:.1})");
        println!("6-DOF step, free vertices cut by the universe (A):   {ns_free_step:.1} ns (median; min {ns_free_step_min:.1})");
    }
    Ok(())
}
