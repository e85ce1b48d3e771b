//! Tests of the centroid's closed forms and chains against the general envelope.

use super::general::general;
use super::plan::cut_pair_of;
use super::shapes::{cut_pair, pair, pair_prefix, single};
use super::*;

/// A chain's regrouped vector form against the per-interval pair form.
#[test]
fn chain_form_matches_pair_intervals() {
    let fis = crate::fuzzy::default_fis();
    for var in fis.outputs() {
        let plan = OutputPlan::new(var);
        let ch = plan.chain.as_ref().expect("default outputs are chains");
        let levels = [0.0, 1e-20, 0.1, 0.25, 0.5, 0.6, 0.75, 1.0, 0.3333];
        for s in 0..200usize {
            let alpha: Vec<f64> = (0..var.terms.len())
                .map(|t| levels[(s * 7 + t * t * 3 + s / 5) % levels.len()])
                .collect();
            let mut by_term = [0.0; ALPHA_LEN];
            by_term[..alpha.len()].copy_from_slice(&alpha);
            let mut ordered = [0.0; ALPHA_LEN];
            for (p, &t) in plan.order().iter().enumerate() {
                ordered[p] = alpha[t as usize];
            }
            let (ca, cm) = ch.area_moment(&ordered);
            let (pa, pm) = plan.area_moment(&by_term);
            assert!((ca - pa).abs() < 1e-13, "area {alpha:?}: {ca} vs {pa}");
            assert!((cm - pm).abs() < 1e-13, "moment {alpha:?}: {cm} vs {pm}");
        }
    }
}

/// Single lines `(v0, s)` of the closed-form tests: rising, falling, flat, partial.
const LINES: [(f64, f64); 7] = [
    (0.0, 1.0),
    (1.0, -1.0),
    (0.3, 0.7),
    (1.0, -0.45),
    (0.2, 0.1),
    (0.6, 0.0),
    (0.55, -0.55),
];

/// The single-line closed form against the general envelope, rising, falling, flat.
#[test]
fn single_closed_form_matches_general_envelope() {
    let lines = LINES;
    let levels = [0.0, 1e-20, 0.1, 0.25, 0.3, 0.5, 0.6, 0.75, 1.0, 0.3333];
    for &(v0, s) in &lines {
        let pieces = [Piece { term: 0, v0, s }];
        for &a in &levels {
            let (sa, sm) = single(a, v0, s);
            let (ga, gm) = general(&pieces, &[a]);
            assert!(
                (sa - ga).abs() < 1e-15,
                "area a={a} v0={v0} s={s}: {sa} vs {ga}"
            );
            assert!(
                (sm - gm).abs() < 1e-15,
                "moment a={a} v0={v0} s={s}: {sm} vs {gm}"
            );
        }
    }
}

/// A tuned placement (outer vertex inside the universe) leaves one term alone at each
/// end: still a chain, with two single intervals.
#[test]
fn tuned_placement_is_a_chain_with_single_ends() {
    use crate::fuzzy::{Placement, SevenTermFis};
    let mut design = SevenTermFis::default();
    design.outputs[0] = Placement {
        domain: 5.0,
        x: [0.7, 1.9, 3.6],
    };
    let fis = design.build().expect("valid");
    let plan = OutputPlan::new(&fis.outputs()[0]);
    assert!(plan.chain.is_some());
    assert_eq!(plan.intervals.len(), 2);
    assert!(plan
        .intervals
        .iter()
        .all(|iv| matches!(iv.kind, Kind::Single { .. })));
}

/// The cut pair closed form against the general envelope: a pair cut to `[t0, t1]`.
#[test]
fn cut_pair_closed_form_matches_general_envelope() {
    let levels = [0.0, 0.1, 0.25, 0.5, 0.6, 0.75, 1.0, 0.3333, 0.99];
    let covers = [
        (0.0, 0.3),
        (0.2, 1.0),
        (0.4, 0.7),
        (0.0, 1.0),
        (0.45, 0.55),
        (0.9, 1.0),
        (0.0, 0.02),
    ];
    for &(t0, t1) in &covers {
        let pieces = [
            Piece {
                term: 0,
                v0: 1.0 - t0,
                s: -(t1 - t0),
            },
            Piece {
                term: 1,
                v0: t0,
                s: t1 - t0,
            },
        ];
        if t0 == 0.0 {
            // `cut_pair` takes the prefix at 0 as exactly (+0, +0) without computing it.
            for &a in &levels {
                for &b in &levels {
                    let (p, q) = pair_prefix(a, b, 0.0);
                    assert_eq!((p.to_bits(), q.to_bits()), (0, 0), "a={a} b={b}");
                }
            }
        }
        let found = cut_pair_of(&pieces[0], &pieces[1]);
        assert_eq!(found.is_some(), t1 - t0 >= 1.0 / 64.0, "{t0}..{t1}");
        for &a in &levels {
            for &b in &levels {
                let (ca, cm) = cut_pair(a, b, t0, t1);
                let (ga, gm) = general(&pieces, &[a, b]);
                assert!(
                    (ca - ga).abs() < 1e-12,
                    "area a={a} b={b} [{t0}, {t1}]: {ca} vs {ga}"
                );
                assert!(
                    (cm - gm).abs() < 1e-12,
                    "moment a={a} b={b} [{t0}, {t1}]: {cm} vs {gm}"
                );
            }
        }
    }
    // Lines that do not sum to 1 are no cut pair.
    let apart = [
        Piece {
            term: 0,
            v0: 0.9,
            s: -0.5,
        },
        Piece {
            term: 1,
            v0: 0.2,
            s: 0.5,
        },
    ];
    assert!(cut_pair_of(&apart[0], &apart[1]).is_none());
}

/// The pair closed form against the general envelope on a grid of clip levels.
#[test]
fn pair_closed_form_matches_general_envelope() {
    let pieces = [
        Piece {
            term: 0,
            v0: 1.0,
            s: -1.0,
        },
        Piece {
            term: 1,
            v0: 0.0,
            s: 1.0,
        },
    ];
    let levels = [0.0, 0.1, 0.25, 0.5, 0.6, 0.75, 1.0, 0.3333];
    for &a in &levels {
        for &b in &levels {
            let (pa, pm) = pair(a, b);
            let (ga, gm) = general(&pieces, &[a, b]);
            assert!((pa - ga).abs() < 1e-14, "area a={a} b={b}: {pa} vs {ga}");
            assert!((pm - gm).abs() < 1e-14, "moment a={a} b={b}: {pm} vs {gm}");
        }
    }
}

/// The lane forms of the closed forms (branch-free, tests hoisted) against the scalar
/// ones, bit for bit, on levels and covers that hit every branch and its edges.
#[test]
fn lane_closed_forms_are_the_scalar_ones_bit_for_bit() {
    use super::shapes::{cut_pair_lanes, pair_prefix_select, single_lanes};
    let levels = [
        0.0,
        1e-300,
        1e-20,
        0.1,
        0.25,
        0.3,
        0.3333,
        0.5,
        0.5 - 1e-16,
        0.6,
        0.7,
        0.75,
        0.9,
        0.99,
        1.0,
    ];
    let taus = [
        0.0, 0.02, 0.1, 0.25, 0.3, 0.4, 0.5, 0.55, 0.7, 0.75, 0.9, 1.0,
    ];
    let bits = |(x, y): (f64, f64)| (x.to_bits(), y.to_bits());
    for &a in &levels {
        for &b in &levels {
            for &tau in taus.iter().chain(&levels) {
                assert_eq!(
                    bits(pair_prefix_select(a, b, tau)),
                    bits(pair_prefix(a, b, tau)),
                    "a={a} b={b} tau={tau}"
                );
            }
        }
    }
    let covers = [
        (0.0, 0.3),
        (0.2, 1.0),
        (0.4, 0.7),
        (0.0, 1.0),
        (0.9, 1.0),
        (0.3, 0.75),
    ];
    let lines = LINES;
    for (i, &a) in levels.iter().enumerate() {
        let lane_a: [f64; 4] = std::array::from_fn(|l| levels[(i + 3 * l) % levels.len()]);
        let lane_b: [f64; 4] = std::array::from_fn(|l| levels[(i * 5 + l + 1) % levels.len()]);
        assert_eq!(lane_a[0], a);
        for &(t0, t1) in &covers {
            let (ca, cm) = cut_pair_lanes(&lane_a, &lane_b, t0, t1);
            for l in 0..4 {
                assert_eq!(
                    bits((ca[l], cm[l])),
                    bits(cut_pair(lane_a[l], lane_b[l], t0, t1)),
                    "a={} b={} [{t0}, {t1}]",
                    lane_a[l],
                    lane_b[l]
                );
            }
        }
        for &(v0, s) in &lines {
            let (sa, sm) = single_lanes(&lane_a, v0, s);
            for l in 0..4 {
                assert_eq!(
                    bits((sa[l], sm[l])),
                    bits(single(lane_a[l], v0, s)),
                    "a={} v0={v0} s={s}",
                    lane_a[l]
                );
            }
        }
    }
}
