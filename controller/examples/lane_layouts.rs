//! Which lanes the fuzzy PID's vector loops run over: the evidence for the layout
//! `FuzzyPid::gains_all` uses.
//!
//! `cargo run --release -p cosim-controller --example lane_layouts`
//!
//! The stage measured is the max-aggregation (each output term's clip level is the max of
//! the firings of the cells whose rule concludes it), the one stage whose work depends on
//! the layout:
//!
//! - **joints** (what the controller does): the lanes are the six joints of one particle.
//!   They share one FIS, so each output term's list of cells is walked once for all six
//!   lanes, in chunks of four cells (the loop of `Grid::infer_lanes`, copied here since it
//!   is private to the crate).
//! - **particles**: the lanes are one joint of four particles. A study tunes each
//!   particle's rule consequents, so a cell's output term differs from lane to lane and
//!   there is no shared list: either every (cell, term) pair is visited with a lane mask
//!   (plain Rust, and with AVX2 intrinsics, three vector instructions per pair, the floor
//!   of that formulation), or each lane's firing is scattered to its term one by one.
//!
//! Every layout's levels are checked equal to the joints layout's before timing. The
//! figure is nanoseconds per joint-inference (one joint of one particle), the median of
//! seven rounds, and each layout's ratio to the joints layout in the same process.

#![allow(clippy::needless_range_loop)] // lanes, cells and terms index several arrays at once

use std::hint::black_box;
use std::time::Instant;

const CELLS: usize = 49;
const TERMS: usize = 7;
const OUTS: usize = 3;
const JOINTS: usize = 6;
/// Lanes of the across-particle layout: four particles, one AVX2 vector of `f64`.
const P: usize = 4;
const PARTICLES: usize = 64;

/// Clip levels: `[output][term][lane]`.
type Levels<const W: usize> = [[[f64; W]; TERMS]; OUTS];

/// A small deterministic generator (xorshift).
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn term(&mut self) -> u8 {
        ((self.unit() * TERMS as f64) as usize).min(TERMS - 1) as u8
    }
}

/// One particle's rule consequents, `table[cell][output]`.
type Table = [[u8; OUTS]; CELLS];

/// Four cells of one output term's list, as in `Grid`: `acc = max(keep * acc, F[cells])`.
#[derive(Clone, Copy)]
struct Chunk {
    cells: [u8; 4],
    term: u8,
    keep: f64,
}

/// The joints layout's lists for one particle: chunks of four cells per output term, the
/// last one padded by repeating a cell; offsets per output.
fn chunks(table: &Table) -> (Vec<Chunk>, [usize; OUTS + 1]) {
    let mut out = Vec::new();
    let mut off = [0; OUTS + 1];
    for o in 0..OUTS {
        for t in 0..TERMS {
            let list: Vec<u8> = (0..CELLS)
                .filter(|&c| table[c][o] as usize == t)
                .map(|c| c as u8)
                .collect();
            if list.is_empty() {
                // A term no rule concludes: level 0 (cell 63 is a zero padding cell).
                out.push(Chunk {
                    cells: [63; 4],
                    term: t as u8,
                    keep: 0.0,
                });
            }
            for (n, ch) in list.chunks(4).enumerate() {
                let mut cells = [ch[ch.len() - 1]; 4];
                cells[..ch.len()].copy_from_slice(ch);
                out.push(Chunk {
                    cells,
                    term: t as u8,
                    keep: if n == 0 { 0.0 } else { 1.0 },
                });
            }
        }
        off[o + 1] = out.len();
    }
    (out, off)
}

fn max(x: f64, y: f64) -> f64 {
    if x > y {
        x
    } else {
        y
    }
}

/// Joints layout: firings `f[cell][joint]` (64 cells, those past 49 zero).
#[inline(always)]
fn joints(f: &[[f64; JOINTS]; 64], list: &[Chunk], off: &[usize; OUTS + 1]) -> Levels<JOINTS> {
    let mut out = [[[0.0; JOINTS]; TERMS]; OUTS];
    for o in 0..OUTS {
        let mut acc = [0.0f64; JOINTS];
        for ch in &list[off[o]..off[o + 1]] {
            let c = ch.cells.map(|c| &f[c as usize & 63]);
            for l in 0..JOINTS {
                let m = max(max(c[0][l], c[1][l]), max(c[2][l], c[3][l]));
                acc[l] = max(m, ch.keep * acc[l]);
            }
            out[o][ch.term as usize % TERMS] = acc;
        }
    }
    out
}

/// Particles layout, masked: firings `f[cell][particle]`, consequents `cons[o][cell][particle]`
/// as `f64` term indices.
#[inline(always)]
fn particles_masked(f: &[[f64; P]; CELLS], cons: &[[[f64; P]; CELLS]; OUTS]) -> Levels<P> {
    let mut out = [[[0.0; P]; TERMS]; OUTS];
    for o in 0..OUTS {
        for c in 0..CELLS {
            for t in 0..TERMS {
                for l in 0..P {
                    let v = if cons[o][c][l] == t as f64 {
                        f[c][l]
                    } else {
                        0.0
                    };
                    out[o][t][l] = max(v, out[o][t][l]);
                }
            }
        }
    }
    out
}

/// Particles layout, scattered: each lane's firing to its own term, lane by lane.
#[inline(always)]
fn particles_scatter(f: &[[f64; P]; CELLS], cons: &[[[u8; P]; CELLS]; OUTS]) -> Levels<P> {
    let mut out = [[[0.0; P]; TERMS]; OUTS];
    for o in 0..OUTS {
        for c in 0..CELLS {
            for l in 0..P {
                let t = cons[o][c][l] as usize % TERMS;
                out[o][t][l] = max(f[c][l], out[o][t][l]);
            }
        }
    }
    out
}

/// Particles layout, masked, with AVX2 intrinsics: compare, and, max per (cell, term).
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline(never)]
unsafe fn particles_avx2(f: &[[f64; P]; CELLS], cons: &[[[f64; P]; CELLS]; OUTS]) -> Levels<P> {
    use std::arch::x86_64::*;
    let mut out = [[[0.0; P]; TERMS]; OUTS];
    let terms: [__m256d; TERMS] = std::array::from_fn(|t| _mm256_set1_pd(t as f64));
    for o in 0..OUTS {
        let mut acc = [_mm256_setzero_pd(); TERMS];
        for c in 0..CELLS {
            // SAFETY: each row is P = 4 contiguous f64.
            let (fv, k) = unsafe {
                (
                    _mm256_loadu_pd(f[c].as_ptr()),
                    _mm256_loadu_pd(cons[o][c].as_ptr()),
                )
            };
            for t in 0..TERMS {
                let m = _mm256_cmp_pd::<_CMP_EQ_OQ>(k, terms[t]);
                acc[t] = _mm256_max_pd(acc[t], _mm256_and_pd(m, fv));
            }
        }
        for t in 0..TERMS {
            // SAFETY: each row is P = 4 contiguous f64.
            unsafe { _mm256_storeu_pd(out[o][t].as_mut_ptr(), acc[t]) };
        }
    }
    out
}

/// The three plain-Rust layouts compiled for AVX2, as the controller's `gains_from_avx2`
/// is (four `f64` lanes per vector instead of two).
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::*;

    /// # Safety
    /// The CPU must support AVX2.
    #[target_feature(enable = "avx2")]
    #[inline(never)]
    pub unsafe fn joints(
        f: &[[f64; JOINTS]; 64],
        list: &[Chunk],
        off: &[usize; OUTS + 1],
    ) -> Levels<JOINTS> {
        super::joints(f, list, off)
    }

    /// # Safety
    /// The CPU must support AVX2.
    #[target_feature(enable = "avx2")]
    #[inline(never)]
    pub unsafe fn particles_masked(
        f: &[[f64; P]; CELLS],
        cons: &[[[f64; P]; CELLS]; OUTS],
    ) -> Levels<P> {
        super::particles_masked(f, cons)
    }

    /// # Safety
    /// The CPU must support AVX2.
    #[target_feature(enable = "avx2")]
    #[inline(never)]
    pub unsafe fn particles_scatter(
        f: &[[f64; P]; CELLS],
        cons: &[[[u8; P]; CELLS]; OUTS],
    ) -> Levels<P> {
        super::particles_scatter(f, cons)
    }
}

/// Median nanoseconds per joint-inference over seven rounds of `f` (one call of which
/// does `per_call` joint-inferences).
fn time(per_call: usize, mut f: impl FnMut(usize)) -> f64 {
    let calls = 200_000;
    let mut ns: Vec<f64> = (0..7)
        .map(|_| {
            let t = Instant::now();
            for i in 0..calls {
                f(i);
            }
            t.elapsed().as_secs_f64() * 1e9 / (calls * per_call) as f64
        })
        .collect();
    ns.sort_by(f64::total_cmp);
    ns[3]
}

fn main() {
    let mut r = Rng(0x9e37_79b9_7f4a_7c15);
    let tables: Vec<Table> = (0..PARTICLES)
        .map(|_| std::array::from_fn(|_| [r.term(), r.term(), r.term()]))
        .collect();
    let lists: Vec<_> = tables.iter().map(chunks).collect();
    // Eight sets of firings in [0, 1) to cycle through, in both layouts.
    let fj: Vec<[[f64; JOINTS]; 64]> = (0..8)
        .map(|_| {
            std::array::from_fn(|c| std::array::from_fn(|_| if c < CELLS { r.unit() } else { 0.0 }))
        })
        .collect();
    let fp: Vec<[[f64; P]; CELLS]> = (0..8)
        .map(|_| std::array::from_fn(|_| std::array::from_fn(|_| r.unit())))
        .collect();
    let groups = PARTICLES / P;
    let masked: Vec<[[[f64; P]; CELLS]; OUTS]> = (0..groups)
        .map(|g| {
            std::array::from_fn(|o| {
                std::array::from_fn(|c| std::array::from_fn(|l| tables[P * g + l][c][o] as f64))
            })
        })
        .collect();
    let scatter: Vec<[[[u8; P]; CELLS]; OUTS]> = (0..groups)
        .map(|g| {
            std::array::from_fn(|o| {
                std::array::from_fn(|c| std::array::from_fn(|l| tables[P * g + l][c][o]))
            })
        })
        .collect();
    #[cfg(target_arch = "x86_64")]
    let avx2 = std::is_x86_feature_detected!("avx2");

    // Every layout gives the joints layout's levels: lane l of group g is particle P g + l.
    for g in 0..groups {
        let m = particles_masked(&fp[0], &masked[g]);
        let s = particles_scatter(&fp[0], &scatter[g]);
        #[cfg(target_arch = "x86_64")]
        // SAFETY: only with AVX2.
        let v = avx2.then(|| unsafe { particles_avx2(&fp[0], &masked[g]) });
        for l in 0..P {
            let p = P * g + l;
            let mut one = [[0.0; JOINTS]; 64];
            for c in 0..CELLS {
                one[c][0] = fp[0][c][l];
            }
            let want = joints(&one, &lists[p].0, &lists[p].1);
            for o in 0..OUTS {
                for t in 0..TERMS {
                    assert_eq!(m[o][t][l], want[o][t][0], "masked, particle {p}");
                    assert_eq!(s[o][t][l], want[o][t][0], "scatter, particle {p}");
                    #[cfg(target_arch = "x86_64")]
                    if let Some(v) = &v {
                        assert_eq!(v[o][t][l], want[o][t][0], "AVX2, particle {p}");
                    }
                }
            }
        }
    }

    #[cfg(not(target_arch = "x86_64"))]
    let avx2 = false;
    // SAFETY (every `unsafe` below): the AVX2 functions run only if the CPU has AVX2.
    let base = time(JOINTS, |i| {
        let (p, f) = (i % PARTICLES, black_box(&fj[i % 8]));
        #[cfg(target_arch = "x86_64")]
        if avx2 {
            black_box(unsafe { avx2::joints(f, &lists[p].0, &lists[p].1) });
            return;
        }
        black_box(joints(f, &lists[p].0, &lists[p].1));
    });
    let isa = if avx2 { "AVX2" } else { "portable" };
    println!("max-aggregation per joint-inference ({isa} build), {PARTICLES} particles with their own tuned rule consequents:");
    println!("  joints of one particle (the controller's layout): {base:6.1} ns");
    let row = |name: &str, ns: f64| println!("  {name:<48} {ns:6.1} ns ({:.2}x)", ns / base);
    row(
        "four particles, masked:",
        time(P, |i| {
            let (f, c) = (black_box(&fp[i % 8]), &masked[i % groups]);
            #[cfg(target_arch = "x86_64")]
            if avx2 {
                black_box(unsafe { avx2::particles_masked(f, c) });
                return;
            }
            black_box(particles_masked(f, c));
        }),
    );
    row(
        "four particles, scattered:",
        time(P, |i| {
            let (f, c) = (black_box(&fp[i % 8]), &scatter[i % groups]);
            #[cfg(target_arch = "x86_64")]
            if avx2 {
                black_box(unsafe { avx2::particles_scatter(f, c) });
                return;
            }
            black_box(particles_scatter(f, c));
        }),
    );
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        row(
            "four particles, masked, AVX2 intrinsics:",
            time(P, |i| {
                black_box(unsafe { particles_avx2(black_box(&fp[i % 8]), &masked[i % groups]) });
            }),
        );
    }
}
