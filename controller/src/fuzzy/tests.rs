//! Engine tests against an independent sampled centroid, symmetry of Table 2, TOML files.

use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Membership, written again here so the reference does not share the engine's code.
fn mu(mf: &MembershipFn, x: f64) -> f64 {
    match *mf {
        MembershipFn::Gaussian { mean, sigma } => {
            (-(x - mean).powi(2) / (2.0 * sigma * sigma)).exp()
        }
        MembershipFn::Triangular { a, b, c } => {
            if x <= a || x >= c {
                if x == b {
                    1.0
                } else {
                    0.0
                }
            } else if x <= b {
                (x - a) / (b - a)
            } else {
                (c - x) / (c - b)
            }
        }
        MembershipFn::Trapezoidal { a, b, c, d } => {
            if x < a || x > d {
                0.0
            } else if x >= b && x <= c {
                1.0
            } else if x < b {
                (x - a) / (b - a)
            } else {
                (d - x) / (d - c)
            }
        }
    }
}

/// Adaptive Simpson of `(∫f, ∫x f)` on `[a, b]` given `f` at `a`, the middle and `b`.
#[allow(clippy::too_many_arguments)]
fn adaptive(
    f: &dyn Fn(f64) -> f64,
    a: f64,
    b: f64,
    fa: f64,
    fm: f64,
    fb: f64,
    tol: f64,
    depth: u32,
) -> (f64, f64) {
    let m = 0.5 * (a + b);
    let (l, r) = (0.5 * (a + m), 0.5 * (m + b));
    let (fl, fr) = (f(l), f(r));
    let simpson = |a: f64, b: f64, fa: f64, fm: f64, fb: f64| {
        let m = 0.5 * (a + b);
        let h = (b - a) / 6.0;
        (
            h * (fa + 4.0 * fm + fb),
            h * (a * fa + 4.0 * m * fm + b * fb),
        )
    };
    let whole = simpson(a, b, fa, fm, fb);
    let left = simpson(a, m, fa, fl, fm);
    let right = simpson(m, b, fm, fr, fb);
    let (sa, sm) = (left.0 + right.0, left.1 + right.1);
    if depth == 0 || ((sa - whole.0).abs() <= 15.0 * tol && (sm - whole.1).abs() <= 15.0 * tol) {
        (sa, sm)
    } else {
        let x = adaptive(f, a, m, fa, fl, fm, 0.5 * tol, depth - 1);
        let y = adaptive(f, m, b, fm, fr, fb, 0.5 * tol, depth - 1);
        (x.0 + y.0, x.1 + y.1)
    }
}

/// The reference: Mamdani inference with the centroid by sampling the aggregate
/// `max_r min(w_r firing_r, mu(y))` and integrating it by adaptive Simpson (it refines
/// where the clipped shapes bend, even where a tiny clip level makes the shape almost a
/// step). The range is first split at the output terms' corner points (where a vertical
/// edge may make it jump) and into 32 cells each.
fn reference(fis: &Fis, x: &[f64]) -> Vec<f64> {
    let xs: Vec<f64> = fis
        .inputs()
        .iter()
        .zip(x)
        .map(|(v, &x)| x.clamp(v.min, v.max))
        .collect();
    let firing: Vec<f64> = fis
        .rules()
        .iter()
        .map(|r| {
            let mut f = 1.0f64;
            for (i, a) in r.antecedents.iter().enumerate() {
                if let Some(t) = a {
                    f = f.min(mu(&fis.inputs()[i].terms[*t].mf, xs[i]));
                }
            }
            f * r.weight
        })
        .collect();
    fis.outputs()
        .iter()
        .enumerate()
        .map(|(o, var)| {
            let agg = |y: f64| {
                let mut h = 0.0f64;
                for (r, rule) in fis.rules().iter().enumerate() {
                    if let Some(t) = rule.consequents[o] {
                        h = h.max(firing[r].min(mu(&var.terms[t].mf, y)));
                    }
                }
                h
            };
            let top = firing.iter().fold(0.0f64, |a, &b| a.max(b));
            let mut cuts = vec![var.min, var.max];
            for t in &var.terms {
                if let Some(v) = t.mf.vertices() {
                    cuts.extend(v.iter().copied().filter(|&c| c > var.min && c < var.max));
                }
            }
            cuts.sort_by(f64::total_cmp);
            let (mut area, mut moment) = (0.0, 0.0);
            for w in cuts.windows(2) {
                let (a, b) = (w[0], w[1]);
                if b <= a {
                    continue;
                }
                // Just inside the ends, so a vertical edge at a cut takes the inner value.
                let eps = 1e-13 * (b - a);
                let f = |y: f64| agg(y.clamp(a + eps, b - eps));
                let n = 32;
                let h = (b - a) / n as f64;
                for k in 0..n {
                    let (u, v) = (a + k as f64 * h, a + (k + 1) as f64 * h);
                    let tol = 1e-12 * top * h;
                    let (da, dm) = adaptive(&f, u, v, f(u), f(0.5 * (u + v)), f(v), tol, 60);
                    area += da;
                    moment += dm;
                }
            }
            if area > 0.0 {
                moment / area
            } else {
                0.5 * (var.min + var.max)
            }
        })
        .collect()
}

#[test]
fn default_fis_matches_sampled_centroid_on_a_grid_including_out_of_range() {
    let fis = default_fis();
    let engine = fis.compile();
    let grid = [
        -4.5, -3.0, -2.3, -1.0, -0.4, 0.0, 0.25, 0.5, 1.7, 2.5, 3.0, 5.0,
    ];
    for &e in &grid {
        for &ec in &grid {
            let got = engine.infer_array::<2, 3>([e, ec]);
            let want = reference(&fis, &[e, ec]);
            for o in 0..3 {
                let err = (got[o] - want[o]).abs();
                assert!(
                    err < 1e-6,
                    "e={e} ec={ec} output {o}: exact {} vs sampled {}",
                    got[o],
                    want[o]
                );
            }
        }
    }
}

/// A random FIS: overlapping triangles/trapezoids of any width (some past the universe,
/// some with vertical edges), Gaussian or linear inputs, sparse rules with weights.
fn random_fis(rng: &mut ChaCha8Rng) -> Fis {
    let n_in = rng.random_range(1..=3);
    let n_out = rng.random_range(1..=3);
    let var = |name: String, output: bool, rng: &mut ChaCha8Rng| {
        let lo = rng.random_range(-5.0..0.0);
        let hi = lo + rng.random_range(0.5..6.0);
        let n = rng.random_range(1..=6);
        let terms = (0..n)
            .map(|k| {
                let mut pts: Vec<f64> = (0..4)
                    .map(|_| rng.random_range(lo - 0.5 * (hi - lo)..hi + 0.5 * (hi - lo)))
                    .collect();
                pts.sort_by(f64::total_cmp);
                if rng.random_bool(0.2) {
                    pts[1] = pts[0]; // vertical left edge
                }
                let kind = rng.random_range(0..if output { 2 } else { 3 });
                let mf = match kind {
                    0 => MembershipFn::Triangular {
                        a: pts[0],
                        b: pts[1],
                        c: pts[3],
                    },
                    1 => MembershipFn::Trapezoidal {
                        a: pts[0],
                        b: pts[1],
                        c: pts[2],
                        d: pts[3],
                    },
                    _ => MembershipFn::Gaussian {
                        mean: pts[1],
                        sigma: rng.random_range(0.1..2.0),
                    },
                };
                Term {
                    name: format!("T{k}"),
                    mf,
                }
            })
            .collect::<Vec<_>>();
        Variable {
            name,
            min: lo,
            max: hi,
            terms,
        }
    };
    let inputs: Vec<Variable> = (0..n_in)
        .map(|i| var(format!("in{i}"), false, rng))
        .collect();
    let outputs: Vec<Variable> = (0..n_out)
        .map(|i| var(format!("out{i}"), true, rng))
        .collect();
    let n_rules = rng.random_range(1..20);
    let rules = (0..n_rules)
        .map(|_| {
            let mut antecedents: Vec<Option<usize>> = inputs
                .iter()
                .map(|v| {
                    rng.random_bool(0.8)
                        .then(|| rng.random_range(0..v.terms.len()))
                })
                .collect();
            antecedents[0] = Some(rng.random_range(0..inputs[0].terms.len()));
            let mut consequents: Vec<Option<usize>> = outputs
                .iter()
                .map(|v| {
                    rng.random_bool(0.8)
                        .then(|| rng.random_range(0..v.terms.len()))
                })
                .collect();
            consequents[0] = Some(rng.random_range(0..outputs[0].terms.len()));
            let weight = if rng.random_bool(0.2) {
                1.0
            } else {
                rng.random_range(0.0..=1.0)
            };
            Rule {
                antecedents,
                consequents,
                weight,
            }
        })
        .collect();
    Fis::new("random", inputs, outputs, rules).expect("random FIS is valid")
}

#[test]
fn random_fis_matches_sampled_centroid() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for case in 0..60 {
        let fis = random_fis(&mut rng);
        matches_reference_at_random_inputs(&fis, &mut rng, case, |_| 1e-6);
    }
}

/// Six random inputs (each up to 1 beyond its universe): the engine's outputs equal the
/// sampled reference within `tol(output)`.
fn matches_reference_at_random_inputs(
    fis: &Fis,
    rng: &mut ChaCha8Rng,
    case: usize,
    tol: impl Fn(usize) -> f64,
) {
    let engine = fis.compile();
    for _ in 0..6 {
        let x: Vec<f64> = fis
            .inputs()
            .iter()
            .map(|v| rng.random_range(v.min - 1.0..v.max + 1.0))
            .collect();
        let mut got = vec![0.0; fis.outputs().len()];
        engine.infer(&x, &mut got);
        let want = reference(fis, &x);
        for o in 0..got.len() {
            assert!(
                (got[o] - want[o]).abs() < tol(o),
                "case {case} x={x:?} output {o}: exact {} vs sampled {}\n{}",
                got[o],
                want[o],
                to_toml(fis)
            );
        }
    }
}

/// The paper's FIS family as the optimiser tunes it (random placements with the outer
/// vertex inside the universe, random weights and consequents) against the sampled
/// centroid: the chain-with-single-ends form of `centroid/` on the fast path.
#[test]
fn tuned_seven_term_fis_matches_sampled_centroid() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let placement = |rng: &mut ChaCha8Rng| {
        let domain = rng.random_range(0.5..10.0);
        let mut u: [f64; 3] = std::array::from_fn(|_| rng.random_range(0.05..1.0));
        u.sort_by(f64::total_cmp);
        let x = [domain * u[0] * 0.9, domain * u[1] * 0.95, domain * u[2]];
        Placement { domain, x }
    };
    for case in 0..40 {
        let mut design = SevenTermFis::default();
        for p in design.inputs.iter_mut().chain(design.outputs.iter_mut()) {
            *p = placement(&mut rng);
        }
        for row in design.weights.iter_mut() {
            for w in row.iter_mut() {
                *w = rng.random_range(0.0..1.0);
            }
        }
        for row in design.table.iter_mut() {
            for cell in row.iter_mut() {
                for t in cell.iter_mut() {
                    *t = rng.random_range(0..7);
                }
            }
        }
        let Ok(fis) = design.build() else {
            continue; // vertices too close after the random draw
        };
        assert!(fis.compile().uses_fast_path());
        let scale: Vec<f64> = fis.outputs().iter().map(|v| v.max).collect();
        matches_reference_at_random_inputs(&fis, &mut rng, case, |o| 1e-6 * scale[o]);
    }
}

/// Free vertices (`Vertices::Free`: unsorted, up to 1.25 D, as in the paper's Table 6)
/// against the sampled centroid: permuted labels and outer terms cut by the universe.
#[test]
fn free_vertex_seven_term_fis_matches_sampled_centroid() {
    use crate::params::Vertices;
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    for case in 0..40 {
        let mut design = SevenTermFis::default();
        for p in design.inputs.iter_mut().chain(design.outputs.iter_mut()) {
            let domain = rng.random_range(0.5..10.0);
            let u = std::array::from_fn(|_| rng.random_range(0.0..=1.25));
            *p = Vertices::Free.decode(domain, u);
        }
        for row in design.table.iter_mut() {
            for cell in row.iter_mut() {
                for t in cell.iter_mut() {
                    *t = rng.random_range(0..7);
                }
            }
        }
        let fis = design
            .build()
            .unwrap_or_else(|e| panic!("case {case}: free vertices must build: {e}"));
        let scale: Vec<f64> = fis.outputs().iter().map(|v| v.max).collect();
        matches_reference_at_random_inputs(&fis, &mut rng, case, |o| 1e-6 * scale[o]);
    }
}

#[test]
fn nothing_fires_gives_the_midpoint_and_never_nan() {
    let tri = |a, b, c| MembershipFn::Triangular { a, b, c };
    let fis = Fis::new(
        "gap",
        vec![Variable {
            name: "x".into(),
            min: 0.0,
            max: 10.0,
            terms: vec![Term {
                name: "low".into(),
                mf: tri(0.0, 1.0, 2.0),
            }],
        }],
        vec![Variable {
            name: "y".into(),
            min: -1.0,
            max: 5.0,
            terms: vec![Term {
                name: "a".into(),
                mf: tri(-1.0, 0.0, 1.0),
            }],
        }],
        vec![Rule {
            antecedents: vec![Some(0)],
            consequents: vec![Some(0)],
            weight: 1.0,
        }],
    )
    .expect("valid");
    let engine = fis.compile();
    assert_eq!(engine.infer_array::<1, 1>([7.0]), [2.0]);
    assert_eq!(engine.infer_array::<1, 1>([f64::NAN]), [2.0]);
    assert!((engine.infer_array::<1, 1>([1.0])[0] - 0.0).abs() < 1e-12);
}

#[test]
fn inputs_outside_the_universe_are_clipped() {
    let engine = default_fis().compile();
    for &(far, edge) in &[(10.0, 3.0), (-1e9, -3.0), (f64::INFINITY, 3.0)] {
        for &other in &[-2.0, 0.3, 3.0] {
            assert_eq!(
                engine.infer_array::<2, 3>([far, other]),
                engine.infer_array::<2, 3>([edge, other])
            );
            assert_eq!(
                engine.infer_array::<2, 3>([other, far]),
                engine.infer_array::<2, 3>([other, edge])
            );
        }
    }
}

/// Table 2 is not fully point-symmetric: for each output, keep only the cells whose
/// mirror `(6 - i, 6 - j)` obeys the symmetry (`c' = 6 - c` for an odd surface, `c' = c`
/// for an even one); the resulting surface must then be exactly odd (even) under
/// `(e, ec) -> (-e, -ec)`.
#[test]
fn table_2_is_odd_or_even_where_its_cells_are() {
    let mut odd_cells = [0usize; 3];
    for o in 0..3 {
        for (odd, sign) in [(true, -1.0), (false, 1.0)] {
            let mut spec = SevenTermFis::default();
            let mut kept = 0;
            for i in 0..7 {
                for j in 0..7 {
                    let c = TABLE_2[i][j][o];
                    let m = TABLE_2[6 - i][6 - j][o];
                    let sym = if odd { m == 6 - c } else { m == c };
                    if sym {
                        kept += 1;
                    } else {
                        spec.weights[i][j] = 0.0;
                    }
                }
            }
            if odd {
                odd_cells[o] = kept;
            }
            // One output at a time: the weights mask applies to all three outputs.
            let engine = spec.build().expect("valid").compile();
            for &e in &[-2.7, -1.5, -0.3, 0.0, 0.8, 2.2] {
                for &ec in &[-2.9, -1.0, 0.0, 0.45, 1.9] {
                    let a = engine.infer_array::<2, 3>([e, ec])[o];
                    let b = engine.infer_array::<2, 3>([-e, -ec])[o];
                    assert!(
                        (a - sign * b).abs() < 1e-12,
                        "output {o} odd={odd} at ({e}, {ec}): {a} vs {b}"
                    );
                }
            }
        }
    }
    // The paper's dKp column is odd in most cells (the classic table is odd everywhere).
    assert!(odd_cells[0] >= 25, "dKp odd cells: {}", odd_cells[0]);
}

#[test]
fn default_fis_reproduces_the_paper_layout() {
    let fis = default_fis();
    assert_eq!(fis.inputs().len(), 2);
    assert_eq!(fis.outputs().len(), 3);
    assert_eq!(fis.rules().len(), 49);
    let pb = &fis.outputs()[0].terms[6];
    assert_eq!(
        pb.mf,
        MembershipFn::Triangular {
            a: 2.0,
            b: 3.0,
            c: 4.0
        }
    );
    assert_eq!(
        fis.inputs()[1].terms[0].mf,
        MembershipFn::Gaussian {
            mean: -3.0,
            sigma: 0.5
        }
    );
    // Row e = PB, column ec = PM: NB/PB/PB (docs/paper.md, reading 5).
    let r = &fis.rules()[6 * 7 + 5];
    assert_eq!(r.antecedents, vec![Some(6), Some(5)]);
    assert_eq!(r.consequents, vec![Some(0), Some(6), Some(6)]);
    // Large positive error and rate: Kp must come down (dKp < 0), Ki up.
    let [dkp, dki, _] = fis.compile().infer_array::<2, 3>([3.0, 3.0]);
    assert!(dkp < -2.0 && dki > 2.0, "{dkp} {dki}");
}

#[test]
fn toml_round_trip_is_exact() {
    let fis = default_fis();
    let text = to_toml(&fis);
    assert_eq!(parse_fis(&text).expect("parses"), fis);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..20 {
        let fis = random_fis(&mut rng);
        assert_eq!(parse_fis(&to_toml(&fis)).expect("parses"), fis);
    }
}

#[test]
fn a_hand_written_file_parses() {
    let text = r#"
name = "tiny"
rules = [
  { if = { x = "lo" }, then = { y = "small" } },
  { if = { x = "hi" }, then = { y = "big" }, weight = 0.5 },
]
[[input]]
name = "x"
range = [0, 1]
terms = [
  { name = "lo", shape = "gaussian", params = [0, 0.3] },
  { name = "hi", shape = "trapezoidal", params = [0.5, 0.8, 1, 1] },
]
[[output]]
name = "y"
range = [-1, 1]
terms = [
  { name = "small", shape = "triangular", params = [-1, -1, 0] },
  { name = "big", shape = "triangular", params = [0, 1, 1] },
]
"#;
    let fis = parse_fis(text).expect("parses");
    assert_eq!(fis.rules()[1].weight, 0.5);
    assert_eq!(fis.rules()[0].weight, 1.0);
    let y = fis.compile().infer_array::<1, 1>([0.0])[0];
    assert!(y < 0.0);
}

fn expect_error(text: &str, needles: &[&str]) {
    match parse_fis(text) {
        Ok(_) => panic!("accepted a malformed file:\n{text}"),
        Err(e) => {
            let msg = e.to_string();
            for n in needles {
                assert!(msg.contains(n), "error `{msg}` does not mention `{n}`");
            }
        }
    }
}

#[test]
fn malformed_files_are_rejected_naming_line_and_field() {
    let good = to_toml(&default_fis());
    let line_of = |needle: &str| {
        good.lines()
            .position(|l| l.contains(needle))
            .expect("needle present")
            + 1
    };
    // Rule with an unknown term.
    let bad = good.replacen(
        "dKp = \"PB\", dKi = \"NB\", dKd = \"PS\"",
        "dKp = \"HUGE\", dKi = \"NB\", dKd = \"PS\"",
        1,
    );
    let l = line_of("dKp = \"PB\", dKi = \"NB\", dKd = \"PS\"");
    expect_error(&bad, &[&format!("line {l}"), "rule 1, then.dKp", "HUGE"]);
    // Rule naming an unknown variable.
    let bad = good.replacen("if = { e = \"NB\"", "if = { err = \"NB\"", 1);
    expect_error(&bad, &["rule 1, if", "err"]);
    // Wrong number of parameters.
    let bad = good.replacen("params = [-3.0, 0.5]", "params = [-3.0]", 1);
    let l = line_of("params = [-3.0, 0.5]");
    expect_error(
        &bad,
        &[&format!("line {l}"), "term \"NB\", params", "expected 2"],
    );
    // Unordered triangle.
    let bad = good.replacen(
        "params = [-4.0, -3.0, -2.0]",
        "params = [-2.0, -3.0, -4.0]",
        1,
    );
    expect_error(&bad, &["output \"dKp\", term \"NB\"", "non-decreasing"]);
    // Gaussian output.
    let bad = good.replacen(
        "shape = \"triangular\", params = [-4.0, -3.0, -2.0]",
        "shape = \"gaussian\", params = [-3.0, 0.5]",
        1,
    );
    expect_error(&bad, &["shape", "triangular or trapezoidal"]);
    // Reversed range.
    let bad = good.replacen("range = [-3.0, 3.0]", "range = [3.0, -3.0]", 1);
    expect_error(&bad, &["input \"e\", range", "min < max"]);
    // Weight out of range.
    let bad = good.replacen("weight = 1.0", "weight = 1.5", 1);
    expect_error(&bad, &["rule 1, weight", "[0, 1]"]);
    // Unknown field, bad shape name, bad syntax, wrong version: toml names the line.
    expect_error(
        &good.replacen("name = \"e\"", "name = \"e\"\ncolour = 3", 1),
        &["line", "colour"],
    );
    expect_error(
        &good.replacen("\"gaussian\"", "\"bell\"", 1),
        &["line", "bell"],
    );
    expect_error(
        &good.replacen("range = [-3.0, 3.0]", "range = [-3.0, 3.0", 1),
        &["line"],
    );
    expect_error(
        &good.replacen("format = 1", "format = 2", 1),
        &["line 3", "format", "version 2"],
    );
    expect_error("name = \"x\"\n", &["[[input]]"]);
}

/// A random two-input FIS in rule-table form (every rule tests both inputs, each cell at
/// most once), so that it takes the fast path.
fn random_table_fis(rng: &mut ChaCha8Rng) -> Fis {
    loop {
        let fis = random_fis(rng);
        if fis.inputs().len() != 2 || fis.inputs().iter().any(|v| v.terms.len() > 8) {
            continue;
        }
        let mut seen = std::collections::HashSet::new();
        let rules: Vec<Rule> = fis
            .rules()
            .iter()
            .map(|r| {
                let mut r = r.clone();
                r.antecedents[1] = Some(r.antecedents[1].unwrap_or(0));
                r
            })
            .filter(|r| seen.insert((r.antecedents[0], r.antecedents[1])))
            .collect();
        let f = Fis::new(
            "table",
            fis.inputs().to_vec(),
            fis.outputs().to_vec(),
            rules,
        )
        .expect("valid");
        if f.compile().uses_fast_path() {
            return f;
        }
    }
}

/// The fast two-input path (dense cells, lanes, chains, two-exp Gaussians) against the
/// general path and the sampled reference, including out-of-range and NaN inputs.
#[test]
fn fast_path_matches_general_path_and_reference() {
    let engine = default_fis().compile();
    assert!(engine.uses_fast_path());
    let grid = [
        -4.5,
        -3.0,
        -2.3,
        -1.0,
        -0.4,
        0.0,
        0.25,
        0.5,
        1.7,
        2.5,
        3.0,
        5.0,
        f64::NAN,
    ];
    for &e in &grid {
        for &ec in &grid {
            let fast = engine.infer_array::<2, 3>([e, ec]);
            let mut slow = [0.0; 3];
            engine.infer_general(&[e, ec], &mut slow);
            for o in 0..3 {
                assert!(
                    (fast[o] - slow[o]).abs() < 1e-11,
                    "e={e} ec={ec}: {fast:?} vs {slow:?}"
                );
            }
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for case in 0..60 {
        let fis = random_table_fis(&mut rng);
        let engine = fis.compile();
        for _ in 0..6 {
            let x: Vec<f64> = fis
                .inputs()
                .iter()
                .map(|v| rng.random_range(v.min - 1.0..v.max + 1.0))
                .collect();
            let n = fis.outputs().len();
            let (mut fast, mut slow) = (vec![0.0; n], vec![0.0; n]);
            engine.infer(&x, &mut fast);
            engine.infer_general(&x, &mut slow);
            let want = reference(&fis, &x);
            for o in 0..n {
                assert!(
                    (fast[o] - slow[o]).abs() < 1e-11 && (fast[o] - want[o]).abs() < 1e-6,
                    "case {case} x={x:?} output {o}: fast {} general {} sampled {}\n{}",
                    fast[o],
                    slow[o],
                    want[o],
                    to_toml(&fis)
                );
            }
        }
    }
}

/// `W` lanes of [`CompiledFis::infer_lanes`] against `W` calls of `infer`, bit for bit.
fn lanes_match_one_at_a_time<const W: usize>(engine: &CompiledFis, x: &[[f64; 2]], what: &str) {
    for chunk in x.chunks_exact(W) {
        let inputs = [
            std::array::from_fn(|l| chunk[l][0]),
            std::array::from_fn(|l| chunk[l][1]),
        ];
        let got = engine.infer_lanes::<W, 2, 3>(inputs);
        for (l, xl) in chunk.iter().enumerate() {
            let want = engine.infer_array::<2, 3>(*xl);
            for o in 0..3 {
                assert_eq!(
                    got[o][l].to_bits(),
                    want[o].to_bits(),
                    "{what}: W={W} lane {l} x={xl:?} output {o}: {} vs {}",
                    got[o][l],
                    want[o]
                );
            }
        }
    }
}

/// Every lane width on a set of inputs (in range, out of range, NaN).
fn all_lane_widths_match(engine: &CompiledFis, x: &[[f64; 2]], what: &str) {
    lanes_match_one_at_a_time::<1>(engine, x, what);
    lanes_match_one_at_a_time::<2>(engine, x, what);
    lanes_match_one_at_a_time::<3>(engine, x, what);
    lanes_match_one_at_a_time::<4>(engine, x, what);
    lanes_match_one_at_a_time::<6>(engine, x, what);
}

/// Inputs spread over and beyond the universes of `fis`, with a few NaN.
fn lane_inputs(fis: &Fis, rng: &mut ChaCha8Rng, n: usize) -> Vec<[f64; 2]> {
    let v = fis.inputs();
    (0..n)
        .map(|k| {
            let mut x: [f64; 2] = std::array::from_fn(|i| {
                let w = v[i].max - v[i].min;
                rng.random_range(v[i].min - 0.3 * w..v[i].max + 0.3 * w)
            });
            if k % 29 == 7 {
                x[k % 2] = f64::NAN;
            }
            if k % 31 == 3 {
                x = [v[0].max, v[1].min];
            }
            x
        })
        .collect()
}

/// The lanes path (several inferences at once, as a fuzzy PID's joints) is bit-identical
/// to one inference at a time: default FIS, sorted and free placements (chains, singles,
/// cut pairs, general intervals), random rule tables, every lane width.
#[test]
fn lanes_are_bit_identical_to_one_inference_at_a_time() {
    use crate::params::Vertices;
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let engine = default_fis().compile();
    let x = lane_inputs(&default_fis(), &mut rng, 240);
    all_lane_widths_match(&engine, &x, "default FIS");
    let mut kinds = [0usize; 2];
    for case in 0..120 {
        let free = case % 2 == 1;
        let vertices = if free {
            Vertices::Free
        } else {
            Vertices::Sorted
        };
        let mut design = SevenTermFis::default();
        for p in design.inputs.iter_mut().chain(design.outputs.iter_mut()) {
            let domain = rng.random_range(0.5..10.0);
            let hi = vertices.u_bounds()[1];
            let u = std::array::from_fn(|_| rng.random_range(0.0..=hi));
            *p = vertices.decode(domain, u);
        }
        for row in design.weights.iter_mut() {
            for w in row.iter_mut() {
                *w = if rng.random_range(0..5) == 0 {
                    0.0
                } else {
                    rng.random_range(0.0..=1.0)
                };
            }
        }
        for row in design.table.iter_mut() {
            for cell in row.iter_mut() {
                for t in cell.iter_mut() {
                    *t = rng.random_range(0..7);
                }
            }
        }
        let fis = design
            .build()
            .unwrap_or_else(|e| panic!("case {case}: must build: {e}"));
        let engine = fis.compile();
        assert!(engine.uses_fast_path());
        kinds[usize::from(free)] += 1;
        let x = lane_inputs(&fis, &mut rng, 60);
        all_lane_widths_match(&engine, &x, &format!("case {case} (free: {free})"));
    }
    assert_eq!(kinds, [60, 60]);
    for case in 0..30 {
        let fis = random_table_fis(&mut rng);
        if fis.outputs().len() != 3 {
            continue;
        }
        let x = lane_inputs(&fis, &mut rng, 36);
        all_lane_widths_match(&fis.compile(), &x, &format!("random table {case}"));
    }
}

/// A FIS off the fast path (three inputs) still gives lanes equal to single inferences.
#[test]
fn lanes_off_the_fast_path_are_single_inferences() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let mut done = 0;
    while done < 10 {
        let fis = random_fis(&mut rng);
        let engine = fis.compile();
        if fis.inputs().len() != 3 || fis.outputs().len() != 2 || engine.uses_fast_path() {
            continue;
        }
        done += 1;
        let x: [[f64; 3]; 3] = std::array::from_fn(|_| {
            std::array::from_fn(|i| rng.random_range(fis.inputs()[i].min..fis.inputs()[i].max))
        });
        let got = engine.infer_lanes::<3, 3, 2>(x);
        for l in 0..3 {
            let want = engine.infer_array::<3, 2>([x[0][l], x[1][l], x[2][l]]);
            for o in 0..2 {
                assert_eq!(got[o][l].to_bits(), want[o].to_bits());
            }
        }
    }
}
