//! The closed forms of `(∫H dt, ∫t H dt)` on one elementary interval (`t` in `[0, 1]`) for
//! the interval kinds that have one: a pair, a cut pair (by prefixes of a pair) and a
//! single clipped line. Branch-light and `#[inline(always)]`: they run in the inference's
//! inner loops.

/// `(∫H dt, ∫t H dt)` on `[0, 1]` for `H = max(min(a, 1 - t), min(b, t))`, `a, b` in
/// `[0, 1]`.
///
/// With `f = min(a, 1 - t)`, `g = min(b, t)`: `max(f, g) = f + g - min(f, g)` and
/// `min(f, g) = min(c, t, 1 - t)` with `c = min(a, b)`, a tent clipped at
/// `c' = min(c, 1/2)`. Each of the three has a polynomial area and moment:
/// `∫f = a - a²/2`, `∫t f = a/2 - a²/2 + a³/6`; `∫g = b - b²/2`, `∫t g = b/2 - b³/6`;
/// `∫tent = c' - c'²`, `∫t tent = (c' - c'²)/2`. Branch-free (two `min`s). Since
/// `min(f, g) <= f, g` the subtraction loses at most one bit.
#[inline(always)]
pub(super) fn pair(a: f64, b: f64) -> (f64, f64) {
    const SIXTH: f64 = 1.0 / 6.0;
    // Plain compares (no NaN handling: the levels are never NaN) compile to `minsd`.
    let c = if a < b { a } else { b };
    let c = if c < 0.5 { c } else { 0.5 };
    let tent = c - c * c;
    let area = (a - 0.5 * a * a) + (b - 0.5 * b * b) - tent;
    let moment = a * (0.5 - a * (0.5 - a * SIXTH)) + b * (0.5 - b * b * SIXTH) - 0.5 * tent;
    (area, moment)
}

/// `(∫_0^τ P dt, ∫_0^τ t P dt)` for `τ` in `[0, 1]`, where `P` is [`pair`]'s sum of three
/// shapes, `min(a, 1 - t) + min(b, t) - min(c', t, 1 - t)` with `c' = min(a, b, 1/2)`.
/// Each shape is linear between its bends, so each prefix is a polynomial on each side.
#[inline(always)]
pub(super) fn pair_prefix(a: f64, b: f64, tau: f64) -> (f64, f64) {
    // min(a, 1 - t): a up to k = 1 - a, then 1 - t.
    let k = 1.0 - a;
    let (fa, fm) = if tau <= k {
        (a * tau, 0.5 * a * tau * tau)
    } else {
        (
            a * k + (tau - k) - 0.5 * (tau * tau - k * k),
            0.5 * a * k * k + 0.5 * (tau * tau - k * k) - (tau * tau * tau - k * k * k) / 3.0,
        )
    };
    // min(b, t): t up to b, then b.
    let (ga, gm) = if tau <= b {
        (0.5 * tau * tau, tau * tau * tau / 3.0)
    } else {
        (
            0.5 * b * b + b * (tau - b),
            b * b * b / 3.0 + 0.5 * b * (tau * tau - b * b),
        )
    };
    // The tent min(c', t, 1 - t): t up to c', c' up to 1 - c', then 1 - t.
    let c = a.min(b).min(0.5);
    let e = 1.0 - c;
    let (ta, tm) = if tau <= c {
        (0.5 * tau * tau, tau * tau * tau / 3.0)
    } else if tau <= e {
        (
            0.5 * c * c + c * (tau - c),
            c * c * c / 3.0 + 0.5 * c * (tau * tau - c * c),
        )
    } else {
        (
            0.5 * c * c + c * (e - c) + (tau - e) - 0.5 * (tau * tau - e * e),
            c * c * c / 3.0 + 0.5 * c * (e * e - c * c) + 0.5 * (tau * tau - e * e)
                - (tau * tau * tau - e * e * e) / 3.0,
        )
    };
    (fa + ga - ta, fm + gm - tm)
}

/// `(∫H du, ∫u H du)` on `[0, 1]` for a cut pair: `H` is [`pair`]'s envelope at
/// `t = t0 + (t1 - t0) u`.
#[inline(always)]
pub(super) fn cut_pair(a: f64, b: f64, t0: f64, t1: f64) -> (f64, f64) {
    let (p1, q1) = pair_prefix(a, b, t1);
    // A pair cut by the universe's upper edge starts at t0 = 0, where the prefix is
    // exactly (+0, +0) (each of its terms is a product with tau = 0): skip computing it.
    let (p0, q0) = if t0 == 0.0 {
        (0.0, 0.0)
    } else {
        pair_prefix(a, b, t0)
    };
    let d = t1 - t0;
    let area = (p1 - p0) / d;
    let moment = ((q1 - q0) - t0 * (p1 - p0)) / (d * d);
    (area, moment)
}

/// `(∫H dt, ∫t H dt)` on `[0, 1]` for one clipped line, `H = min(a, v0 + s t)`, with
/// `a` and the line's values in `[0, 1]`.
///
/// For a rising line the line is below `a` up to `t* = clamp((a - v0) / s, 0, 1)` and `a`
/// after it: `∫H = v0 t* + s t*²/2 + a (1 - t*)`, `∫t H = v0 t*²/2 + s t*³/3 + a (1 - t*²)/2`.
/// A falling line is the rising one mirrored (`t -> 1 - t`): the same area, and moment
/// `area - (mirrored moment)`.
#[inline(always)]
pub(super) fn single(a: f64, v0: f64, s: f64) -> (f64, f64) {
    if s == 0.0 {
        let h = if a < v0 { a } else { v0 };
        return (h, 0.5 * h);
    }
    let (u0, slope) = if s > 0.0 { (v0, s) } else { (v0 + s, -s) };
    let t = ((a - u0) / slope).clamp(0.0, 1.0);
    let area = u0 * t + 0.5 * slope * t * t + a * (1.0 - t);
    let m = t * t * (0.5 * u0 + slope * t / 3.0) + 0.5 * a * (1.0 - t * t);
    if s > 0.0 {
        (area, m)
    } else {
        (area, area - m)
    }
}

/// [`pair_prefix`] without branches: every side of each of its shapes is computed, with
/// the same expressions, and the one [`pair_prefix`] takes is selected. Bit-identical to
/// it (a select does not round), and a loop over lanes of it vectorises (the branches of
/// [`pair_prefix`] depend on each lane's levels, so in a loop over lanes they
/// mispredicted).
#[inline(always)]
pub(super) fn pair_prefix_select(a: f64, b: f64, tau: f64) -> (f64, f64) {
    let k = 1.0 - a;
    let f_in = tau <= k;
    let fa = select(f_in, a * tau, a * k + (tau - k) - 0.5 * (tau * tau - k * k));
    let fm = select(
        f_in,
        0.5 * a * tau * tau,
        0.5 * a * k * k + 0.5 * (tau * tau - k * k) - (tau * tau * tau - k * k * k) / 3.0,
    );
    let g_in = tau <= b;
    let ga = select(g_in, 0.5 * tau * tau, 0.5 * b * b + b * (tau - b));
    let gm = select(
        g_in,
        tau * tau * tau / 3.0,
        b * b * b / 3.0 + 0.5 * b * (tau * tau - b * b),
    );
    // `a.min(b).min(0.5)` of levels in [0, 1] (never NaN), as plain compares.
    let c = if a < b { a } else { b };
    let c = if c < 0.5 { c } else { 0.5 };
    let e = 1.0 - c;
    let (t_rise, t_flat) = (tau <= c, tau <= e);
    let ta = select(
        t_rise,
        0.5 * tau * tau,
        select(
            t_flat,
            0.5 * c * c + c * (tau - c),
            0.5 * c * c + c * (e - c) + (tau - e) - 0.5 * (tau * tau - e * e),
        ),
    );
    let tm = select(
        t_rise,
        tau * tau * tau / 3.0,
        select(
            t_flat,
            c * c * c / 3.0 + 0.5 * c * (tau * tau - c * c),
            c * c * c / 3.0 + 0.5 * c * (e * e - c * c) + 0.5 * (tau * tau - e * e)
                - (tau * tau * tau - e * e * e) / 3.0,
        ),
    );
    (fa + ga - ta, fm + gm - tm)
}

/// `if take { x } else { y }` on computed values (both sides evaluated): a blend.
#[inline(always)]
fn select(take: bool, x: f64, y: f64) -> f64 {
    if take {
        x
    } else {
        y
    }
}

/// [`cut_pair`] of `W` lanes of levels on one interval, each lane bit-identical to
/// [`cut_pair`] (the prefixes by [`pair_prefix_select`]; `t0` is the interval's, so its
/// test is taken once for all lanes).
#[inline(always)]
pub(super) fn cut_pair_lanes<const W: usize>(
    a: &[f64; W],
    b: &[f64; W],
    t0: f64,
    t1: f64,
) -> ([f64; W], [f64; W]) {
    let (mut area, mut moment) = ([0.0f64; W], [0.0f64; W]);
    let d = t1 - t0;
    if t0 == 0.0 {
        for j in 0..W {
            let (p1, q1) = pair_prefix_select(a[j], b[j], t1);
            let (p0, q0) = (0.0, 0.0);
            area[j] = (p1 - p0) / d;
            moment[j] = ((q1 - q0) - t0 * (p1 - p0)) / (d * d);
        }
    } else {
        for j in 0..W {
            let (p1, q1) = pair_prefix_select(a[j], b[j], t1);
            let (p0, q0) = pair_prefix_select(a[j], b[j], t0);
            area[j] = (p1 - p0) / d;
            moment[j] = ((q1 - q0) - t0 * (p1 - p0)) / (d * d);
        }
    }
    (area, moment)
}

/// [`single`] of `W` lanes of levels on one line, each lane bit-identical to [`single`]
/// (the line's tests, on `s`, taken once for all lanes).
#[inline(always)]
pub(super) fn single_lanes<const W: usize>(a: &[f64; W], v0: f64, s: f64) -> ([f64; W], [f64; W]) {
    let (mut area, mut moment) = ([0.0f64; W], [0.0f64; W]);
    if s == 0.0 {
        for j in 0..W {
            let h = if a[j] < v0 { a[j] } else { v0 };
            (area[j], moment[j]) = (h, 0.5 * h);
        }
        return (area, moment);
    }
    let (u0, slope) = if s > 0.0 { (v0, s) } else { (v0 + s, -s) };
    for j in 0..W {
        let a = a[j];
        let t = clamp01((a - u0) / slope);
        area[j] = u0 * t + 0.5 * slope * t * t + a * (1.0 - t);
        moment[j] = t * t * (0.5 * u0 + slope * t / 3.0) + 0.5 * a * (1.0 - t * t);
    }
    if s > 0.0 {
        return (area, moment);
    }
    for j in 0..W {
        moment[j] = area[j] - moment[j];
    }
    (area, moment)
}

/// `x.clamp(0.0, 1.0)` for a non-NaN `x`, as two plain compares (the same value).
#[inline(always)]
fn clamp01(x: f64) -> f64 {
    let x = if x < 0.0 { 0.0 } else { x };
    if x > 1.0 {
        1.0
    } else {
        x
    }
}
