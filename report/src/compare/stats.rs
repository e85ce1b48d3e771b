//! The statistics of a comparison: medians and quartiles, the Mann-Whitney U rank test
//! (exact for up to a million splits of the pooled ranks: 10 vs 10 is 184 756) and the
//! Vargha-Delaney effect size A12.

/// The median of `v` (NaN if empty): the middle value, or the mean of the two middle ones.
pub fn median(v: &[f64]) -> f64 {
    let mut s: Vec<f64> = v.to_vec();
    s.sort_by(f64::total_cmp);
    match s.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => s[n / 2],
        n => 0.5 * (s[n / 2 - 1] + s[n / 2]),
    }
}

/// The `q`-quantile of `v` (0 <= q <= 1; NaN if empty), interpolated linearly between
/// order statistics (Hyndman and Fan's type 7, the default of R and numpy): position
/// `q (n - 1)` in the sorted values.
pub fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s: Vec<f64> = v.to_vec();
    s.sort_by(f64::total_cmp);
    if s.is_empty() {
        return f64::NAN;
    }
    let h = q.clamp(0.0, 1.0) * (s.len() - 1) as f64;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    s[lo] + (h - lo as f64) * (s[hi] - s[lo])
}

/// The interquartile range of `v`: its 0.75- less its 0.25-[`quantile`].
pub fn iqr(v: &[f64]) -> f64 {
    quantile(v, 0.75) - quantile(v, 0.25)
}

/// The Vargha-Delaney effect size `A12` of `a` over `b`: the probability that a value
/// drawn from `a` is greater than one drawn from `b`, ties counting one half,
/// `(#{x > y} + #{x = y} / 2) / (|a| |b|)` (NaN if either is empty). 0.5: no effect.
pub fn a12(a: &[f64], b: &[f64]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return f64::NAN;
    }
    let mut wins = 0.0;
    for x in a {
        for y in b {
            if x > y {
                wins += 1.0;
            } else if x == y {
                wins += 0.5;
            }
        }
    }
    wins / (a.len() * b.len()) as f64
}

/// The conventional reading of an `A12` (Vargha and Delaney 2000), symmetric around 0.5:
/// `|A12 - 0.5|` below 0.06 negligible, below 0.14 small, below 0.21 medium, else large
/// (that is, A12 < 0.56 / 0.64 / 0.71 above one half, and their mirror images below).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Magnitude {
    /// `|A12 - 0.5| < 0.06`.
    Negligible,
    /// `< 0.14`.
    Small,
    /// `< 0.21`.
    Medium,
    /// Otherwise.
    Large,
}

impl Magnitude {
    /// The reading of `a12`.
    pub fn of(a12: f64) -> Self {
        // Rounded to 1e-9 so that 0.56, 0.64, 0.71 and their mirrors land on the upper
        // class whichever side of the float they fall.
        let d = ((a12 - 0.5).abs() * 1e9).round() / 1e9;
        if d < 0.06 {
            Magnitude::Negligible
        } else if d < 0.14 {
            Magnitude::Small
        } else if d < 0.21 {
            Magnitude::Medium
        } else {
            Magnitude::Large
        }
    }

    /// Its name, as reports print it.
    pub fn name(self) -> &'static str {
        match self {
            Magnitude::Negligible => "negligible",
            Magnitude::Small => "small",
            Magnitude::Medium => "medium",
            Magnitude::Large => "large",
        }
    }
}

/// The result of a two-sided Mann-Whitney U test of `a` against `b`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RankTest {
    /// `U` of `a`: the number of pairs `(x in a, y in b)` with `x > y`, ties counting 1/2.
    pub u: f64,
    /// Two-sided p-value: exact (every split of the pooled ranks) when there are at most
    /// a million splits, else the normal approximation with the tie correction.
    pub p: f64,
    /// Whether `p` is exact.
    pub exact: bool,
}

/// Mid-ranks (1-based) of `pooled`, ties sharing the mean of their ranks.
fn mid_ranks(pooled: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..pooled.len()).collect();
    idx.sort_by(|&i, &j| pooled[i].total_cmp(&pooled[j]));
    let mut ranks = vec![0.0; pooled.len()];
    let mut k = 0;
    while k < idx.len() {
        let mut e = k;
        while e + 1 < idx.len() && pooled[idx[e + 1]] == pooled[idx[k]] {
            e += 1;
        }
        let r = 0.5 * ((k + 1) + (e + 1)) as f64;
        for &i in &idx[k..=e] {
            ranks[i] = r;
        }
        k = e + 1;
    }
    ranks
}

/// `n` choose `k`, saturating.
fn choose(n: usize, k: usize) -> u128 {
    let k = k.min(n - k);
    let mut c: u128 = 1;
    for i in 0..k {
        c = c.saturating_mul((n - i) as u128) / (i + 1) as u128;
    }
    c
}

/// The two-sided Mann-Whitney U test of samples `a` and `b` (each non-empty).
pub fn mann_whitney(a: &[f64], b: &[f64]) -> RankTest {
    let (n1, n2) = (a.len(), b.len());
    if n1 == 0 || n2 == 0 {
        return RankTest {
            u: f64::NAN,
            p: f64::NAN,
            exact: false,
        };
    }
    let pooled: Vec<f64> = a.iter().chain(b).copied().collect();
    let ranks = mid_ranks(&pooled);
    let r1: f64 = ranks[..n1].iter().sum();
    let u = r1 - (n1 * (n1 + 1)) as f64 / 2.0;
    let mean = (n1 * n2) as f64 / 2.0;
    let dev = (u - mean).abs();
    if choose(n1 + n2, n1) <= 1_000_000 {
        // Exact: the share of all splits of the pooled ranks into n1 and n2 whose U lies
        // at least as far from its mean as the observed one.
        let n = n1 + n2;
        let (mut hits, mut total) = (0u64, 0u64);
        let mut pick: Vec<usize> = (0..n1).collect();
        loop {
            let s: f64 = pick.iter().map(|&i| ranks[i]).sum();
            let us = s - (n1 * (n1 + 1)) as f64 / 2.0;
            total += 1;
            if (us - mean).abs() >= dev - 1e-9 {
                hits += 1;
            }
            // Next combination in lexicographic order.
            let mut i = n1;
            loop {
                if i == 0 {
                    return RankTest {
                        u,
                        p: hits as f64 / total as f64,
                        exact: true,
                    };
                }
                i -= 1;
                if pick[i] < n - n1 + i {
                    break;
                }
            }
            pick[i] += 1;
            for j in i + 1..n1 {
                pick[j] = pick[j - 1] + 1;
            }
        }
    }
    // Normal approximation with the tie correction and a continuity correction of 1/2.
    let n = (n1 + n2) as f64;
    let mut ties = 0.0;
    let mut sorted = pooled.clone();
    sorted.sort_by(f64::total_cmp);
    let mut k = 0;
    while k < sorted.len() {
        let mut e = k;
        while e + 1 < sorted.len() && sorted[e + 1] == sorted[k] {
            e += 1;
        }
        let t = (e - k + 1) as f64;
        ties += t * t * t - t;
        k = e + 1;
    }
    let var = (n1 * n2) as f64 / 12.0 * ((n + 1.0) - ties / (n * (n - 1.0)));
    let z = if var > 0.0 {
        (dev - 0.5).max(0.0) / var.sqrt()
    } else {
        0.0
    };
    RankTest {
        u,
        p: (2.0 * (1.0 - normal_cdf(z))).min(1.0),
        exact: false,
    }
}

/// The standard normal CDF (Abramowitz and Stegun 7.1.26 for erf, |error| < 1.5e-7).
fn normal_cdf(z: f64) -> f64 {
    let x = z / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * x.abs());
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erf = 1.0 - poly * (-x * x).exp();
    let erf = if x >= 0.0 { erf } else { -erf };
    0.5 * (1.0 + erf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn mann_whitney_matches_the_tables() {
        // Complete separation of 5 and 5: U = 25, exact two-sided p = 2 / 252.
        let t = mann_whitney(&[6.0, 7.0, 8.0, 9.0, 10.0], &[1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(t.u, 25.0);
        assert!(t.exact);
        assert!((t.p - 2.0 / 252.0).abs() < 1e-12, "{t:?}");
        // Identical samples: U at its mean, p = 1.
        let t = mann_whitney(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0]);
        assert_eq!(t.u, 4.5);
        assert_eq!(t.p, 1.0);
        // 3 vs 3 interleaved: a = {1, 3, 5}, b = {2, 4, 6}: U = 3 (pairs with a > b:
        // 3 > 2, 5 > 2, 5 > 4), mean 4.5; splits with |U - 4.5| >= 1.5: 14 of 20.
        let t = mann_whitney(&[1.0, 3.0, 5.0], &[2.0, 4.0, 6.0]);
        assert_eq!(t.u, 3.0);
        assert!((t.p - 14.0 / 20.0).abs() < 1e-12, "{t:?}");
        // Large samples take the normal approximation; a clear shift is significant.
        let a: Vec<f64> = (0..40).map(|i| i as f64 + 20.0).collect();
        let b: Vec<f64> = (0..40).map(|i| i as f64).collect();
        let t = mann_whitney(&a, &b);
        assert!(!t.exact && t.p < 0.01, "{t:?}");
        assert!((normal_cdf(1.959_964) - 0.975).abs() < 1e-6);
    }

    #[test]
    fn mann_whitney_is_exact_at_ten_against_ten() {
        // 10 vs 10 fully separated: 2 of the C(20, 10) = 184 756 splits are as extreme.
        let a: Vec<f64> = (10..20).map(f64::from).collect();
        let b: Vec<f64> = (0..10).map(f64::from).collect();
        let t = mann_whitney(&a, &b);
        assert!(t.exact);
        assert_eq!(t.u, 100.0);
        assert!((t.p - 2.0 / 184_756.0).abs() < 1e-15, "{t:?}");
        // 4 vs 4: a = {2, 4, 5, 6}, b = {0, 1, 3, 7}; U counts the pairs a > b: 2 > 0, 1;
        // 4, 5, 6 > 0, 1, 3: 2 + 9 = 11. U
        // has mean 8; splits with |U - 8| >= 3, i.e. U in {0..5} or {11..16}: the counts of
        // U = 0, 1, 2, 3, 4, 5 for 4 vs 4 are 1, 1, 2, 3, 5, 5 = 17 per tail, 34 of 70.
        let t = mann_whitney(&[2.0, 4.0, 5.0, 6.0], &[0.0, 1.0, 3.0, 7.0]);
        assert_eq!(t.u, 11.0);
        assert!(t.exact);
        assert!((t.p - 34.0 / 70.0).abs() < 1e-12, "{t:?}");
    }

    #[test]
    fn quartiles_by_hand() {
        // [1, 2, 3, 4]: positions 0.75 and 2.25.
        assert!((quantile(&[4.0, 1.0, 3.0, 2.0], 0.25) - 1.75).abs() < 1e-12);
        assert!((quantile(&[4.0, 1.0, 3.0, 2.0], 0.75) - 3.25).abs() < 1e-12);
        assert!((iqr(&[4.0, 1.0, 3.0, 2.0]) - 1.5).abs() < 1e-12);
        assert_eq!(quantile(&[7.0], 0.25), 7.0);
        assert_eq!(quantile(&[1.0, 5.0], 0.0), 1.0);
        assert_eq!(quantile(&[1.0, 5.0], 1.0), 5.0);
        // Five values: quartiles at positions 1 and 3 exactly.
        assert_eq!(iqr(&[10.0, 20.0, 30.0, 40.0, 50.0]), 20.0);
        assert!(quantile(&[], 0.5).is_nan());
    }

    #[test]
    fn a12_by_hand() {
        // Separated: every pair a > b.
        assert_eq!(a12(&[3.0, 4.0], &[1.0, 2.0]), 1.0);
        assert_eq!(a12(&[1.0, 2.0], &[3.0, 4.0]), 0.0);
        // Identical: every comparison a tie or mirrored: 0.5.
        assert_eq!(a12(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0]), 0.5);
        // a = {1, 3, 5}, b = {2, 4, 6}: wins 3 > 2, 5 > 2, 5 > 4 = 3 of 9.
        assert!((a12(&[1.0, 3.0, 5.0], &[2.0, 4.0, 6.0]) - 3.0 / 9.0).abs() < 1e-12);
        // One tie: a = {2, 3}, b = {2, 1}: 2 vs 2 tie (1/2), 2 > 1, 3 > 2, 3 > 1: 3.5 / 4.
        assert_eq!(a12(&[2.0, 3.0], &[2.0, 1.0]), 0.875);
        // A12 is U / (n1 n2).
        let (a, b) = ([0.3, 0.9, 0.1, 0.5], [0.2, 0.9, 0.4]);
        assert!((a12(&a, &b) - mann_whitney(&a, &b).u / 12.0).abs() < 1e-12);
        assert!(a12(&[], &[1.0]).is_nan());
    }

    #[test]
    fn a12_readings_are_symmetric() {
        for (v, m) in [
            (0.5, Magnitude::Negligible),
            (0.55, Magnitude::Negligible),
            (0.56, Magnitude::Small),
            (0.63, Magnitude::Small),
            (0.64, Magnitude::Medium),
            (0.70, Magnitude::Medium),
            (0.71, Magnitude::Large),
            (1.0, Magnitude::Large),
        ] {
            assert_eq!(Magnitude::of(v), m, "{v}");
            assert_eq!(Magnitude::of(1.0 - v), m, "1 - {v}");
        }
    }
}
