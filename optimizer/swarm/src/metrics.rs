//! Quality indicators of two-objective fronts: exact 2-D hypervolume and IGD.

use crate::dominance::weakly_dominates;

/// Exact hypervolume (area) dominated by `points` and bounded by `reference`, for two
/// minimised objectives. Points that do not strictly dominate the reference point
/// contribute nothing; dominated points and duplicates are ignored.
pub fn hypervolume_2d(points: &[[f64; 2]], reference: [f64; 2]) -> f64 {
    let mut pts: Vec<[f64; 2]> = points
        .iter()
        .copied()
        .filter(|p| p[0] < reference[0] && p[1] < reference[1])
        .collect();
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    // Sweep in increasing f1: keep the staircase of strictly decreasing f2.
    let mut hv = 0.0;
    let mut last_f2 = reference[1];
    for p in pts {
        if p[1] < last_f2 {
            hv += (reference[0] - p[0]) * (last_f2 - p[1]);
            last_f2 = p[1];
        }
    }
    hv
}

/// Adds `p` to the non-dominated set `set` (two minimised objectives) unless a member
/// weakly dominates it, removing the members it weakly dominates (the swarm's one relation,
/// [`crate::dominance`]); returns whether it was added. Feeding every point of a run in
/// turn keeps the run's front so far.
pub fn insert_nondominated(set: &mut Vec<[f64; 2]>, p: [f64; 2]) -> bool {
    if set.iter().any(|q| weakly_dominates(q, &p)) {
        return false;
    }
    set.retain(|q| !weakly_dominates(&p, q));
    set.push(p);
    true
}

/// `points` mapped by `(f - ideal) / (nadir - ideal)` per objective (a zero span counts
/// as 1).
pub fn normalize(points: &[[f64; 2]], ideal: [f64; 2], nadir: [f64; 2]) -> Vec<[f64; 2]> {
    let span = |k: usize| {
        let s = nadir[k] - ideal[k];
        if s.abs() > 0.0 {
            s
        } else {
            1.0
        }
    };
    let (s0, s1) = (span(0), span(1));
    points
        .iter()
        .map(|p| [(p[0] - ideal[0]) / s0, (p[1] - ideal[1]) / s1])
        .collect()
}

/// Hypervolume after normalising by `ideal` and `nadir`.
pub fn normalized_hypervolume_2d(
    points: &[[f64; 2]],
    ideal: [f64; 2],
    nadir: [f64; 2],
    reference: [f64; 2],
) -> f64 {
    hypervolume_2d(&normalize(points, ideal, nadir), reference)
}

/// Per-objective minimum (ideal) and maximum (nadir) of a front.
pub fn ideal_nadir(front: &[[f64; 2]]) -> ([f64; 2], [f64; 2]) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in front {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

/// Inverted generational distance: the mean, over the reference front, of the Euclidean
/// distance to the nearest obtained point (`f64::INFINITY` if `points` is empty).
pub fn igd(points: &[[f64; 2]], reference_front: &[[f64; 2]]) -> f64 {
    if points.is_empty() {
        return f64::INFINITY;
    }
    let total: f64 = reference_front
        .iter()
        .map(|r| {
            points
                .iter()
                .map(|p| ((p[0] - r[0]).powi(2) + (p[1] - r[1]).powi(2)).sqrt())
                .fold(f64::INFINITY, f64::min)
        })
        .sum();
    total / reference_front.len().max(1) as f64
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn hypervolume_of_hand_computed_fronts() {
        let r = [1.0, 1.0];
        assert_eq!(hypervolume_2d(&[[0.0, 0.0]], r), 1.0);
        assert_eq!(hypervolume_2d(&[[0.5, 0.5]], r), 0.25);
        // Staircase: (0.2,0.6), (0.5,0.3): 0.8*0.4 + 0.5*0.3 = 0.32 + 0.15.
        let hv = hypervolume_2d(&[[0.5, 0.3], [0.2, 0.6]], r);
        assert!((hv - 0.47).abs() < 1e-15, "{hv}");
        // A dominated point, a duplicate and a point outside the reference change nothing.
        let hv2 = hypervolume_2d(
            &[[0.5, 0.3], [0.2, 0.6], [0.6, 0.7], [0.5, 0.3], [1.2, 0.0]],
            r,
        );
        assert_eq!(hv, hv2);
        assert_eq!(hypervolume_2d(&[], r), 0.0);
        assert_eq!(hypervolume_2d(&[[1.0, 0.0]], r), 0.0);
    }

    #[test]
    fn hypervolume_of_the_zdt1_front_approaches_the_integral() {
        // Area dominated by f2 = 1 - sqrt(f1) inside [0, 1.1]^2: 1.1^2 - 1/3 - ...
        // = integral_0^1 (1.1 - 1 + sqrt f1) df1 + 0.1 * 1.1 = 0.1 + 2/3 + 0.11.
        let front: Vec<[f64; 2]> = (0..=20_000)
            .map(|i| i as f64 / 20_000.0)
            .map(|f| [f, 1.0 - f.sqrt()])
            .collect();
        let hv = hypervolume_2d(&front, [1.1, 1.1]);
        assert!((hv - (0.21 + 2.0 / 3.0)).abs() < 1e-3, "{hv}");
    }

    #[test]
    fn normalisation_and_igd() {
        let n = normalize(&[[1.0, -1.0], [3.0, 1.0]], [1.0, -1.0], [3.0, 1.0]);
        assert_eq!(n, vec![[0.0, 0.0], [1.0, 1.0]]);
        let front = [[0.0, 1.0], [1.0, 0.0]];
        assert_eq!(igd(&front, &front), 0.0);
        assert_eq!(igd(&[[0.0, 0.0]], &front), 1.0);
        assert_eq!(ideal_nadir(&front), ([0.0, 0.0], [1.0, 1.0]));
    }
}
