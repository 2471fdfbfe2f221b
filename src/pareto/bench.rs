//! Benchmark data: reproducible random objective sets for the front
//! benchmarks.

use super::nondominated::nondominated_mask;

/// The two point sets of the front benchmark.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BenchCase {
    /// Uniform in the unit cube (a front of ~10² points at n = 10⁶).
    Cube,
    /// Uniform on the simplex x+y+z = 1, each coordinate perturbed by
    /// U(−δ, δ), δ = [`SIMPLEX_NOISE`] (~80 % on the front).
    Simplex,
}

/// Perturbation of the simplex benchmark points.
pub const SIMPLEX_NOISE: f64 = 5e-4;

/// `n` seeded random 3-objective points (row-major) of `case`.
pub fn bench_points(n: usize, case: BenchCase, seed: u64) -> Vec<f64> {
    let mut state = seed ^ 0x9e37_79b9_7f4a_7c15;
    let mut next = move || {
        // SplitMix64, then 53 bits to (0, 1).
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let mut out = Vec::with_capacity(3 * n);
    for _ in 0..n {
        match case {
            BenchCase::Cube => {
                for _ in 0..3 {
                    out.push(next());
                }
            }
            BenchCase::Simplex => {
                let e = [-next().ln(), -next().ln(), -next().ln()];
                let s = e[0] + e[1] + e[2];
                for v in e {
                    out.push(v / s + SIMPLEX_NOISE * (2.0 * next() - 1.0));
                }
            }
        }
    }
    out
}

/// Times the first front of `n` points of `case` (best of `repeat`):
/// returns the front size and the seconds.
pub fn bench_front(case: BenchCase, n: usize, repeat: usize) -> (usize, f64) {
    let points = bench_points(n, case, 1);
    let mut best = f64::INFINITY;
    let mut front = 0;
    for _ in 0..repeat.max(1) {
        let t = std::time::Instant::now();
        let mask = std::hint::black_box(nondominated_mask(std::hint::black_box(&points), 3));
        best = best.min(t.elapsed().as_secs_f64());
        front = mask.iter().filter(|m| **m).count();
    }
    (front, best)
}
