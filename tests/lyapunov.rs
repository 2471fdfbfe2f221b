//! Integration tests of the continuous Lyapunov solver
//! `A X + X Aᵀ + Q = 0`.
//!
//! Independent checks: the residual (computed in plain loops, in the
//! original coordinates), the vectorised Kronecker system solved by faer's
//! dense LU, the closed-form energy balance of a quarter car, and the two
//! methods of the solver (sign iteration, Bartels–Stewart) against each
//! other.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use faer::prelude::Solve;
use faer::{Mat, MatRef, Side};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use regenopt::covariance::lyapunov::{
    relative_residual, solve_lyapunov, spectral_abscissa, LyapunovError, LyapunovMethod,
    LyapunovPath, LyapunovSolver, STABILITY_TOLERANCE,
};

// ---------------------------------------------------------------------------
// Allocation counter (per thread, so parallel tests do not interfere).

struct CountingAllocator;

thread_local! {
    static TRACKING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn note_allocation() {
    let tracking = TRACKING.try_with(Cell::get).unwrap_or(false);
    if tracking {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
    }
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        System.alloc(layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note_allocation();
        System.realloc(ptr, layout, new_size)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Number of heap allocations made by `f` on the current thread.
fn count_allocations(f: impl FnOnce()) -> usize {
    ALLOCATIONS.with(|c| c.set(0));
    TRACKING.with(|t| t.set(true));
    f();
    TRACKING.with(|t| t.set(false));
    ALLOCATIONS.with(Cell::get)
}

// ---------------------------------------------------------------------------
// Helpers.

const SIZES: [usize; 11] = [2, 3, 4, 5, 8, 13, 14, 20, 30, 45, 60];

fn fro(m: MatRef<'_, f64>) -> f64 {
    let mut s = 0.0;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            s += m[(i, j)] * m[(i, j)];
        }
    }
    s.sqrt()
}

fn rel_diff(x: MatRef<'_, f64>, reference: MatRef<'_, f64>) -> f64 {
    let d = Mat::from_fn(x.nrows(), x.ncols(), |i, j| x[(i, j)] - reference[(i, j)]);
    fro(d.as_ref()) / fro(reference)
}

fn normal_mat(rng: &mut StdRng, r: usize, c: usize) -> Mat<f64> {
    Mat::from_fn(r, c, |_, _| rng.sample::<f64, _>(StandardNormal))
}

fn gram(b: &Mat<f64>) -> Mat<f64> {
    b * b.transpose()
}

fn random_orthogonal(rng: &mut StdRng, n: usize) -> Mat<f64> {
    normal_mat(rng, n, n).qr().compute_Q()
}

/// `G − shift·I` with the shift from Gershgorin's theorem: Hurwitz by
/// construction, independently of the solver.
fn gershgorin_stable(rng: &mut StdRng, n: usize) -> Mat<f64> {
    let mut a = normal_mat(rng, n, n);
    let mut shift = 0.0f64;
    for i in 0..n {
        let radius: f64 = (0..n).filter(|&j| j != i).map(|j| a[(i, j)].abs()).sum();
        shift = shift.max(a[(i, i)] + radius);
    }
    for i in 0..n {
        a[(i, i)] -= shift + 0.1;
    }
    a
}

/// `Z T Zᵀ` with `Z` random orthogonal and `T` quasi-triangular with known
/// stable eigenvalues (real ones and complex pairs) and a strongly
/// non-normal strictly upper part with entries `offdiag·N(0,1)/√n` (the
/// `1/√n` keeps the eigenvalue condition numbers finite in double precision
/// for n = 60; ‖X‖ still reaches ~1e17 for `offdiag = 10`).
fn nonnormal_stable(rng: &mut StdRng, n: usize, offdiag: f64) -> Mat<f64> {
    let mut t = Mat::<f64>::zeros(n, n);
    for j in 0..n {
        for i in 0..j {
            t[(i, j)] = offdiag / (n as f64).sqrt() * rng.sample::<f64, _>(StandardNormal);
        }
    }
    let mut i = 0;
    while i < n {
        let alpha = -rng.random_range(0.05..3.0);
        if i + 1 < n && rng.random_bool(0.5) {
            // [[α, β], [−γ, α]] with βγ > 0: eigenvalues α ± i√(βγ).
            let beta = rng.random_range(0.2..5.0);
            let gamma = rng.random_range(0.2..5.0);
            t[(i, i)] = alpha;
            t[(i + 1, i + 1)] = alpha;
            t[(i, i + 1)] = beta;
            t[(i + 1, i)] = -gamma;
            i += 2;
        } else {
            t[(i, i)] = alpha;
            i += 1;
        }
    }
    let z = random_orthogonal(rng, n);
    &z * &t * z.transpose()
}

/// Diagonal similarity `S A S⁻¹` with `S` spanning `10^±decades`.
fn badly_scaled(rng: &mut StdRng, a: &Mat<f64>, decades: f64) -> Mat<f64> {
    let n = a.nrows();
    let s: Vec<f64> = (0..n)
        .map(|_| 10f64.powf(rng.random_range(-decades..decades)))
        .collect();
    Mat::from_fn(n, n, |i, j| s[i] * a[(i, j)] / s[j])
}

/// Reference solution from `(I⊗A + A⊗I) vec(X) = −vec(Q)` by dense LU.
fn kronecker_solution(a: MatRef<'_, f64>, q: MatRef<'_, f64>) -> Mat<f64> {
    let n = a.nrows();
    let nn = n * n;
    let mut m = Mat::<f64>::zeros(nn, nn);
    for j in 0..n {
        for i in 0..n {
            let row = i + n * j;
            for k in 0..n {
                // (A X)_{ij} = Σ_k A_ik X_kj
                m[(row, k + n * j)] += a[(i, k)];
                // (X Aᵀ)_{ij} = Σ_k X_ik A_jk
                m[(row, i + n * k)] += a[(j, k)];
            }
        }
    }
    let rhs = Mat::from_fn(nn, 1, |r, _| -q[(r % n, r / n)]);
    let v = m.partial_piv_lu().solve(&rhs);
    Mat::from_fn(n, n, |i, j| v[(i + n * j, 0)])
}

fn assert_symmetric(x: MatRef<'_, f64>) {
    for j in 0..x.ncols() {
        for i in 0..j {
            assert_eq!(x[(i, j)], x[(j, i)], "X not exactly symmetric at ({i},{j})");
        }
    }
}

fn min_eigenvalue(x: &Mat<f64>) -> f64 {
    x.self_adjoint_eigenvalues(Side::Lower)
        .unwrap()
        .into_iter()
        .fold(f64::INFINITY, f64::min)
}

/// Solves with a fresh solver and asserts the residual bound.
fn solve_checked(a: &Mat<f64>, q: &Mat<f64>, tol: f64, what: &str) -> Mat<f64> {
    let x = solve_lyapunov(a.as_ref(), q.as_ref())
        .unwrap_or_else(|e| panic!("{what}: unexpected error {e}"));
    let res = relative_residual(a.as_ref(), x.as_ref(), q.as_ref());
    assert!(res <= tol, "{what}: relative residual {res:e} > {tol:e}");
    assert_symmetric(x.as_ref());
    x
}

// ---------------------------------------------------------------------------
// Random systems.

#[test]
fn random_gershgorin_systems_have_tiny_residual() {
    let mut rng = StdRng::seed_from_u64(0x5eed_0001);
    for &n in &SIZES {
        for rep in 0..3 {
            let a = gershgorin_stable(&mut rng, n);
            let b = normal_mat(&mut rng, n, if rep == 0 { 1 } else { n });
            let q = gram(&b);
            let x = solve_checked(&a, &q, 1e-12, &format!("gershgorin n={n} rep={rep}"));
            assert!(min_eigenvalue(&x) >= -1e-12 * fro(x.as_ref()));
        }
    }
}

#[test]
fn random_nonnormal_systems_have_tiny_residual() {
    let mut rng = StdRng::seed_from_u64(0x5eed_0002);
    for &n in &SIZES {
        for &off in &[1.0, 10.0] {
            let a = nonnormal_stable(&mut rng, n, off);
            let q = gram(&normal_mat(&mut rng, n, 2.min(n)));
            let x = solve_checked(&a, &q, 1e-12, &format!("non-normal n={n} off={off}"));
            assert!(min_eigenvalue(&x) >= -1e-12 * fro(x.as_ref()));
        }
    }
}

#[test]
fn badly_scaled_systems_have_tiny_residual() {
    let mut rng = StdRng::seed_from_u64(0x5eed_0003);
    for &n in &SIZES {
        let a0 = nonnormal_stable(&mut rng, n, 1.0);
        let a = badly_scaled(&mut rng, &a0, 3.0);
        let q = gram(&normal_mat(&mut rng, n, n));
        solve_checked(&a, &q, 1e-12, &format!("badly scaled n={n}"));
    }
}

#[test]
fn matches_kronecker_reference_for_small_n() {
    let mut rng = StdRng::seed_from_u64(0x5eed_0004);
    for n in 1..=8 {
        for kind in 0..4 {
            let a = match kind {
                0 => gershgorin_stable(&mut rng, n),
                1 => nonnormal_stable(&mut rng, n, 1.0),
                2 => nonnormal_stable(&mut rng, n, 5.0),
                _ => {
                    let a0 = nonnormal_stable(&mut rng, n, 1.0);
                    badly_scaled(&mut rng, &a0, 2.0)
                }
            };
            let q = gram(&normal_mat(&mut rng, n, n));
            let x = solve_checked(&a, &q, 1e-12, &format!("kron n={n} kind={kind}"));
            let xr = kronecker_solution(a.as_ref(), q.as_ref());
            let d = rel_diff(x.as_ref(), xr.as_ref());
            assert!(
                d <= 1e-10,
                "n={n} kind={kind}: differs from Kronecker by {d:e}"
            );
        }
    }
}

#[test]
fn reused_solver_matches_fresh_solves() {
    let mut rng = StdRng::seed_from_u64(0x5eed_0005);
    for &n in &[3usize, 5, 14] {
        let mut solver = LyapunovSolver::new(n);
        assert_eq!(solver.dim(), n);
        let mut x = Mat::<f64>::zeros(n, n);
        for _ in 0..5 {
            let a = nonnormal_stable(&mut rng, n, 2.0);
            let q = gram(&normal_mat(&mut rng, n, 1));
            solver.solve(a.as_ref(), q.as_ref(), x.as_mut()).unwrap();
            let fresh = solve_lyapunov(a.as_ref(), q.as_ref()).unwrap();
            assert_eq!(x, fresh, "reused solver must be stateless between calls");
        }
    }
}

#[test]
fn only_symmetric_part_of_q_is_used() {
    let mut rng = StdRng::seed_from_u64(0x5eed_0006);
    let n = 6;
    let a = nonnormal_stable(&mut rng, n, 1.0);
    let q = normal_mat(&mut rng, n, n);
    let qs = Mat::from_fn(n, n, |i, j| 0.5 * (q[(i, j)] + q[(j, i)]));
    let x = solve_lyapunov(a.as_ref(), q.as_ref()).unwrap();
    let xs = solve_checked(&a, &qs, 1e-12, "symmetrised Q");
    assert!(rel_diff(x.as_ref(), xs.as_ref()) <= 1e-15);
}

#[test]
fn strided_views_are_accepted() {
    let mut rng = StdRng::seed_from_u64(0x5eed_000b);
    let n = 7;
    let a = nonnormal_stable(&mut rng, n, 2.0);
    let q = gram(&normal_mat(&mut rng, n, n));
    let reference = solve_lyapunov(a.as_ref(), q.as_ref()).unwrap();
    // Aᵀ stored transposed (row-major view), X written into a sub-block.
    let at = a.transpose().to_owned();
    let mut big = Mat::<f64>::from_fn(n + 3, n + 5, |_, _| 7.0);
    let mut solver = LyapunovSolver::new(n);
    solver
        .solve(
            at.as_ref().transpose(),
            q.as_ref(),
            big.as_mut().submatrix_mut(2, 3, n, n),
        )
        .unwrap();
    let x = big.as_ref().submatrix(2, 3, n, n).to_owned();
    assert_eq!(x, reference);
    // Untouched outside the sub-block.
    assert_eq!(big[(0, 0)], 7.0);
    assert_eq!(big[(n + 2, n + 4)], 7.0);
}

#[test]
fn trivial_sizes() {
    // n = 0
    let e = Mat::<f64>::zeros(0, 0);
    let x = solve_lyapunov(e.as_ref(), e.as_ref()).unwrap();
    assert_eq!(x.nrows(), 0);
    // n = 1: a x + x a + q = 0 → x = −q / (2a)
    let a = Mat::from_fn(1, 1, |_, _| -4.0);
    let q = Mat::from_fn(1, 1, |_, _| 3.0);
    let x = solve_lyapunov(a.as_ref(), q.as_ref()).unwrap();
    assert!((x[(0, 0)] - 0.375).abs() <= 1e-16);
    assert_eq!(spectral_abscissa(a.as_ref()).unwrap(), -4.0);
}

#[test]
fn relative_residual_definition() {
    let a = Mat::from_fn(2, 2, |i, j| if i == j { -1.0 - i as f64 } else { 0.0 });
    let q = Mat::from_fn(2, 2, |i, j| if i == j { 2.0 } else { 0.0 });
    // Exact solution of the diagonal system: x_ii = q_ii / (2 |a_ii|).
    let exact = Mat::from_fn(
        2,
        2,
        |i, j| if i == j { 1.0 / (1.0 + i as f64) } else { 0.0 },
    );
    assert_eq!(
        relative_residual(a.as_ref(), exact.as_ref(), q.as_ref()),
        0.0
    );
    // X = 0 leaves the whole of Q: ‖Q‖ / ‖Q‖ = 1.
    let zero = Mat::<f64>::zeros(2, 2);
    assert_eq!(
        relative_residual(a.as_ref(), zero.as_ref(), q.as_ref()),
        1.0
    );
    // X = 2·exact gives residual ‖Q‖ / (2‖A‖‖2X‖ + ‖Q‖).
    let twice = Mat::from_fn(2, 2, |i, j| 2.0 * exact[(i, j)]);
    let expected =
        fro(q.as_ref()) / (2.0 * fro(a.as_ref()) * fro(twice.as_ref()) + fro(q.as_ref()));
    let got = relative_residual(a.as_ref(), twice.as_ref(), q.as_ref());
    assert!((got - expected).abs() <= 1e-15 * expected);
    assert!(relative_residual(a.as_ref(), Mat::<f64>::zeros(3, 3).as_ref(), q.as_ref()).is_nan());
}

// ---------------------------------------------------------------------------
// Physical quarter car.

/// States `[z1 z2 v1 v2]` (suspension deflection, tyre deflection, sprung
/// and unsprung velocity), input = road velocity `u`.
fn quarter_car(c: f64) -> (Mat<f64>, Mat<f64>) {
    let (m1, m2, k1, k2) = (280.0, 28.0, 16_000.0, 128_000.0);
    let a = Mat::from_fn(4, 4, |i, j| match (i, j) {
        (0, 2) => 1.0,
        (0, 3) => -1.0,
        (1, 3) => 1.0,
        (2, 0) => -k1 / m1,
        (2, 2) => -c / m1,
        (2, 3) => c / m1,
        (3, 0) => k1 / m2,
        (3, 1) => -k2 / m2,
        (3, 2) => c / m2,
        (3, 3) => -c / m2,
        _ => 0.0,
    });
    let b = Mat::from_fn(4, 1, |i, _| if i == 1 { -1.0 } else { 0.0 });
    (a, gram(&b))
}

#[test]
fn quarter_car_damping_sweep_matches_energy_balance() {
    let k2 = 128_000.0;
    let mut solver = LyapunovSolver::new(4);
    let mut x = Mat::<f64>::zeros(4, 4);
    let steps = 40;
    for s in 0..=steps {
        // log-spaced 200 … 40 000 N·s/m
        let c = 200.0 * (200.0f64).powf(s as f64 / steps as f64);
        let (a, q) = quarter_car(c);
        solver.solve(a.as_ref(), q.as_ref(), x.as_mut()).unwrap();
        let res = relative_residual(a.as_ref(), x.as_ref(), q.as_ref());
        assert!(res <= 1e-12, "c={c}: residual {res:e}");
        assert_symmetric(x.as_ref());
        assert!(
            min_eigenvalue(&x) >= -1e-12 * fro(x.as_ref()),
            "c={c}: X not PSD"
        );
        // Stationary energy balance: mean damper power c·E[(v1−v2)²] equals
        // the mean power injected by the white road velocity, k2/2.
        let rel_speed_var = x[(2, 2)] + x[(3, 3)] - 2.0 * x[(2, 3)];
        let power = c * rel_speed_var;
        let err = (power - 0.5 * k2).abs() / (0.5 * k2);
        assert!(
            err <= 1e-10,
            "c={c}: c·var(v1−v2) = {power}, expected {}, rel err {err:e}",
            0.5 * k2
        );
    }
}

// ---------------------------------------------------------------------------
// Near-defective matrices.

#[test]
fn critically_damped_oscillator() {
    for &omega in &[1e-2, 1.0, 10.0, 1e3] {
        let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
            (0, 1) => 1.0,
            (1, 0) => -omega * omega,
            (1, 1) => -2.0 * omega,
            _ => 0.0,
        });
        let q = Mat::from_fn(2, 2, |i, j| if i == 1 && j == 1 { 1.0 } else { 0.0 });
        let x = solve_checked(&a, &q, 1e-12, &format!("critical ω={omega}"));
        // Closed form for ẍ + 2ζω ẋ + ω² x = w, ζ = 1:
        // var(x) = 1/(4ζω³), var(ẋ) = 1/(4ζω), cov = 0.
        let vx = 1.0 / (4.0 * omega.powi(3));
        let vv = 1.0 / (4.0 * omega);
        assert!(
            (x[(0, 0)] - vx).abs() <= 1e-12 * vx,
            "ω={omega}: var x {}",
            x[(0, 0)]
        );
        assert!(
            (x[(1, 1)] - vv).abs() <= 1e-12 * vv,
            "ω={omega}: var v {}",
            x[(1, 1)]
        );
        assert!(x[(0, 1)].abs() <= 1e-12 * vv.max(vx));
        let xr = kronecker_solution(a.as_ref(), q.as_ref());
        assert!(rel_diff(x.as_ref(), xr.as_ref()) <= 1e-10);
    }
}

#[test]
fn perturbed_jordan_blocks() {
    let mut rng = StdRng::seed_from_u64(0x5eed_0007);
    for &n in &[2usize, 3, 4, 6, 8] {
        for &eps in &[0.0, 1e-14, 1e-10, 1e-6] {
            // J = −I + N (one Jordan block at −1), tiny dense perturbation,
            // then an orthogonal similarity to make it dense.
            let mut j = Mat::<f64>::zeros(n, n);
            for i in 0..n {
                j[(i, i)] = -1.0;
                if i + 1 < n {
                    j[(i, i + 1)] = 1.0;
                }
            }
            let e = normal_mat(&mut rng, n, n);
            let z = random_orthogonal(&mut rng, n);
            let jp = Mat::from_fn(n, n, |r, c| j[(r, c)] + eps * e[(r, c)]);
            let a = &z * &jp * z.transpose();
            let q = gram(&normal_mat(&mut rng, n, n));
            let x = solve_checked(&a, &q, 1e-12, &format!("jordan n={n} eps={eps}"));
            let xr = kronecker_solution(a.as_ref(), q.as_ref());
            let d = rel_diff(x.as_ref(), xr.as_ref());
            assert!(d <= 1e-10, "jordan n={n} eps={eps}: Kronecker diff {d:e}");
        }
    }
}

// ---------------------------------------------------------------------------
// Spectral abscissa.

#[test]
fn spectral_abscissa_of_known_spectra() {
    let mut rng = StdRng::seed_from_u64(0x5eed_0008);
    for &n in &[2usize, 5, 14, 30] {
        // Block-triangular with known eigenvalues, hidden by an orthogonal
        // similarity.
        let mut t = Mat::<f64>::zeros(n, n);
        let mut expected = f64::NEG_INFINITY;
        let mut i = 0;
        while i < n {
            let alpha = rng.random_range(-5.0..2.0);
            expected = expected.max(alpha);
            if i + 1 < n {
                t[(i, i)] = alpha;
                t[(i + 1, i + 1)] = alpha;
                t[(i, i + 1)] = 2.0;
                t[(i + 1, i)] = -3.0;
                i += 2;
            } else {
                t[(i, i)] = alpha;
                i += 1;
            }
        }
        for c in 0..n {
            for r in 0..c {
                if t[(r, c)] == 0.0 {
                    t[(r, c)] = rng.random_range(-1.0..1.0);
                }
            }
        }
        let z = random_orthogonal(&mut rng, n);
        let a = &z * &t * z.transpose();
        let got = spectral_abscissa(a.as_ref()).unwrap();
        assert!(
            (got - expected).abs() <= 1e-10,
            "n={n}: {got} vs {expected}"
        );
    }
    let (a, _) = quarter_car(1500.0);
    let sa = spectral_abscissa(a.as_ref()).unwrap();
    assert!(sa < 0.0 && sa > -100.0, "quarter car abscissa {sa}");
}

// ---------------------------------------------------------------------------
// Errors.

fn mat2(v: [[f64; 2]; 2]) -> Mat<f64> {
    Mat::from_fn(2, 2, |i, j| v[i][j])
}

#[test]
fn unstable_system_is_rejected() {
    let q = Mat::<f64>::identity(2, 2);
    let a = mat2([[0.5, 3.0], [0.0, -1.0]]);
    match solve_lyapunov(a.as_ref(), q.as_ref()) {
        Err(LyapunovError::NotStable { max_real_part }) => {
            assert!((max_real_part - 0.5).abs() < 1e-12, "{max_real_part}")
        }
        other => panic!("expected NotStable, got {other:?}"),
    }
    // Unstable complex pair hidden in a dense 6×6 matrix.
    let mut rng = StdRng::seed_from_u64(0x5eed_0009);
    let mut t = nonnormal_stable(&mut rng, 6, 0.0);
    let z = random_orthogonal(&mut rng, 6);
    t[(4, 4)] = 1e-3;
    t[(5, 5)] = 1e-3;
    t[(4, 5)] = 1.0;
    t[(5, 4)] = -1.0;
    for r in 0..4 {
        t[(r, 4)] = 0.0;
        t[(r, 5)] = 0.0;
        t[(4, r)] = 0.0;
        t[(5, r)] = 0.0;
    }
    let a = &z * &t * z.transpose();
    let q6 = Mat::<f64>::identity(6, 6);
    let e = solve_lyapunov(a.as_ref(), q6.as_ref()).unwrap_err();
    assert!(
        matches!(e, LyapunovError::NotStable { max_real_part } if (max_real_part - 1e-3).abs() < 1e-12),
        "{e:?}"
    );
}

#[test]
fn marginal_systems_are_rejected() {
    let q = Mat::<f64>::identity(2, 2);
    let cases = [
        ("imaginary pair", mat2([[0.0, 1.0], [-1.0, 0.0]])),
        ("stiff imaginary pair", mat2([[0.0, 1.0], [-1e8, 0.0]])),
        ("zero eigenvalue", mat2([[0.0, 1.0], [0.0, -1.0]])),
        ("double integrator", mat2([[0.0, 1.0], [0.0, 0.0]])),
        ("zero matrix", Mat::zeros(2, 2)),
    ];
    for (name, a) in cases {
        match solve_lyapunov(a.as_ref(), q.as_ref()) {
            Err(LyapunovError::NotStable { max_real_part }) => {
                let scale = fro(a.as_ref()).max(1.0);
                assert!(
                    max_real_part.abs() <= 1e-12 * scale,
                    "{name}: {max_real_part}"
                );
            }
            other => panic!("{name}: expected NotStable, got {other:?}"),
        }
    }
    // Undamped quarter car (c = 0): two imaginary pairs.
    let (a, q) = quarter_car(0.0);
    assert!(matches!(
        solve_lyapunov(a.as_ref(), q.as_ref()),
        Err(LyapunovError::NotStable { .. })
    ));
    // Quarter car without tyre spring: a zero eigenvalue.
    let (mut a, q) = quarter_car(1500.0);
    a[(3, 1)] = 0.0;
    assert!(matches!(
        solve_lyapunov(a.as_ref(), q.as_ref()),
        Err(LyapunovError::NotStable { .. })
    ));
}

#[test]
fn non_finite_input_is_rejected() {
    let a = mat2([[-1.0, 0.0], [0.0, -2.0]]);
    let q = Mat::<f64>::identity(2, 2);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut ab = a.clone();
        ab[(1, 0)] = bad;
        assert_eq!(
            solve_lyapunov(ab.as_ref(), q.as_ref()),
            Err(LyapunovError::NonFinite)
        );
        assert_eq!(
            spectral_abscissa(ab.as_ref()),
            Err(LyapunovError::NonFinite)
        );
        let mut qb = q.clone();
        qb[(0, 1)] = bad;
        assert_eq!(
            solve_lyapunov(a.as_ref(), qb.as_ref()),
            Err(LyapunovError::NonFinite)
        );
    }
    // A solver that saw a NaN keeps working.
    let mut solver = LyapunovSolver::new(2);
    let mut x = Mat::<f64>::zeros(2, 2);
    let mut ab = a.clone();
    ab[(0, 0)] = f64::NAN;
    assert!(solver.solve(ab.as_ref(), q.as_ref(), x.as_mut()).is_err());
    solver.solve(a.as_ref(), q.as_ref(), x.as_mut()).unwrap();
    assert!((x[(0, 0)] - 0.5).abs() < 1e-15 && (x[(1, 1)] - 0.25).abs() < 1e-15);
}

#[test]
fn dimension_mismatches_are_rejected() {
    let a3 = Mat::<f64>::identity(3, 3) * -1.0;
    let q3 = Mat::<f64>::identity(3, 3);
    let q2 = Mat::<f64>::identity(2, 2);
    let a32 = Mat::<f64>::zeros(3, 2);
    let is_dim = |r: Result<Mat<f64>, LyapunovError>| matches!(r, Err(LyapunovError::Dimension(_)));
    assert!(is_dim(solve_lyapunov(a32.as_ref(), q3.as_ref())));
    assert!(is_dim(solve_lyapunov(a3.as_ref(), q2.as_ref())));
    assert!(is_dim(solve_lyapunov(a3.as_ref(), a32.as_ref())));
    assert!(matches!(
        spectral_abscissa(a32.as_ref()),
        Err(LyapunovError::Dimension(_))
    ));

    let mut solver = LyapunovSolver::new(3);
    let mut x3 = Mat::<f64>::zeros(3, 3);
    let mut x2 = Mat::<f64>::zeros(2, 2);
    let a2 = Mat::<f64>::identity(2, 2) * -1.0;
    let dim = |r: Result<(), LyapunovError>| matches!(r, Err(LyapunovError::Dimension(_)));
    assert!(dim(solver.solve(a2.as_ref(), q2.as_ref(), x2.as_mut())));
    assert!(dim(solver.solve(a3.as_ref(), q3.as_ref(), x2.as_mut())));
    assert!(dim(solver.solve(a3.as_ref(), q2.as_ref(), x3.as_mut())));
    assert!(dim(solver.solve(a32.as_ref(), q3.as_ref(), x3.as_mut())));
    // Error messages are informative.
    let msg = solver
        .solve(a3.as_ref(), q2.as_ref(), x3.as_mut())
        .unwrap_err()
        .to_string();
    assert!(msg.contains("2x2") && msg.contains("3x3"), "{msg}");
    // Still usable afterwards.
    solver.solve(a3.as_ref(), q3.as_ref(), x3.as_mut()).unwrap();
    assert!((x3[(1, 1)] - 0.5).abs() < 1e-15);
}

// ---------------------------------------------------------------------------
// Workspace reuse.

#[test]
fn solve_does_not_allocate() {
    let mut rng = StdRng::seed_from_u64(0x5eed_000a);
    for &n in &SIZES {
        let a = nonnormal_stable(&mut rng, n, 1.0);
        let q = gram(&normal_mat(&mut rng, n, n));
        let mut solver = LyapunovSolver::new(n);
        let mut x = Mat::<f64>::zeros(n, n);
        let count = count_allocations(|| {
            solver.solve(a.as_ref(), q.as_ref(), x.as_mut()).unwrap();
            solver.solve(a.as_ref(), q.as_ref(), x.as_mut()).unwrap();
        });
        assert_eq!(count, 0, "n={n}: solve() allocated {count} times");
        // Error paths without a message do not allocate either.
        let mut bad = a.clone();
        bad[(0, 0)] = f64::NAN;
        let count = count_allocations(|| {
            assert!(solver.solve(bad.as_ref(), q.as_ref(), x.as_mut()).is_err());
        });
        assert_eq!(count, 0);
    }
    // The counter itself works.
    assert!(count_allocations(|| drop(vec![1u8; 16])) >= 1);
}

/// Non-contiguous (transposed) views of `A`, `Q` and `X` take the indexed
/// copy path and must give exactly the result of contiguous copies.
#[test]
fn strided_views_match_contiguous_copies() {
    for n in [3usize, 9, 14] {
        let (a, q) = regenopt::bench::random_stable(n, 3 + n as u64);
        let at = a.transpose().to_owned();
        let mut solver = LyapunovSolver::new(n);
        let mut x1 = Mat::<f64>::zeros(n, n);
        solver.solve(at.as_ref(), q.as_ref(), x1.as_mut()).unwrap();
        let mut x2 = Mat::<f64>::zeros(n, n);
        solver
            .solve(a.transpose(), q.transpose(), x2.as_mut().transpose_mut())
            .unwrap();
        for j in 0..n {
            for i in 0..n {
                assert_eq!(x1[(i, j)].to_bits(), x2[(i, j)].to_bits(), "n = {n}");
            }
        }
        assert!(relative_residual(at.as_ref(), x1.as_ref(), q.as_ref()) < 1e-14);
    }
}

// ---------------------------------------------------------------------------
// The sign-iteration fast path and its fallback to Bartels–Stewart.

/// Solves with `method`; returns the result and the path taken.
fn solve_with(
    method: LyapunovMethod,
    a: &Mat<f64>,
    q: &Mat<f64>,
) -> (Result<Mat<f64>, LyapunovError>, Option<LyapunovPath>) {
    let n = a.nrows();
    let mut solver = LyapunovSolver::with_method(n, method);
    let mut x = Mat::zeros(n, n);
    let result = solver.solve(a.as_ref(), q.as_ref(), x.as_mut()).map(|()| x);
    (result, solver.last_path())
}

/// `Z diag(blocks) Zᵀ` for a random orthogonal `Z`, where each block is a
/// real eigenvalue `(re, 0)` or the 2×2 block of `re ± i·im`.
fn with_spectrum(rng: &mut StdRng, spectrum: &[(f64, f64)]) -> Mat<f64> {
    let n: usize = spectrum
        .iter()
        .map(|&(_, im)| if im == 0.0 { 1 } else { 2 })
        .sum();
    let mut t = Mat::<f64>::zeros(n, n);
    let mut i = 0;
    for &(re, im) in spectrum {
        t[(i, i)] = re;
        if im != 0.0 {
            t[(i + 1, i + 1)] = re;
            t[(i, i + 1)] = im;
            t[(i + 1, i)] = -im;
            i += 2;
        } else {
            i += 1;
        }
    }
    let z = random_orthogonal(rng, n);
    &z * &t * z.transpose()
}

/// The default solver must hand `a` to Bartels–Stewart: the same bits as
/// Bartels–Stewart alone, or the same error.
fn assert_decided_by_bartels_stewart(a: &Mat<f64>, q: &Mat<f64>, what: &str) {
    let (auto, path) = solve_with(LyapunovMethod::Auto, a, q);
    let (reference, _) = solve_with(LyapunovMethod::BartelsStewart, a, q);
    match (auto, reference) {
        (Ok(x), Ok(xr)) => {
            assert_eq!(path, Some(LyapunovPath::BartelsStewart), "{what}");
            assert_eq!(rel_diff(x.as_ref(), xr.as_ref()), 0.0, "{what}");
        }
        (Err(e), Err(er)) => {
            assert_eq!(e, er, "{what}");
            assert!(matches!(e, LyapunovError::NotStable { .. }), "{what}: {e}");
        }
        (auto, reference) => panic!("{what}: {auto:?} vs {reference:?}"),
    }
}

#[test]
fn sign_iteration_is_taken_and_agrees_with_bartels_stewart() {
    let mut rng = StdRng::seed_from_u64(0x5eed_0101);
    let mut cases: Vec<(String, Mat<f64>, Mat<f64>)> = Vec::new();
    for &n in &SIZES {
        let a = gershgorin_stable(&mut rng, n);
        let q = gram(&normal_mat(&mut rng, n, 2.min(n)));
        cases.push((format!("gershgorin n={n}"), a, q));
        let a0 = nonnormal_stable(&mut rng, n, 1.0);
        let a = badly_scaled(&mut rng, &a0, 3.0);
        let q = gram(&normal_mat(&mut rng, n, n));
        cases.push((format!("badly scaled n={n}"), a, q));
    }
    for &n in &[4usize, 5, 8, 13, 14, 30, 60] {
        let (a, q) = regenopt::bench::random_stable(n, n as u64);
        cases.push((format!("benchmark n={n}"), a, q));
    }
    for &c in &[200.0, 1500.0, 40_000.0] {
        let (a, q) = quarter_car(c);
        cases.push((format!("quarter car c={c}"), a, q));
    }
    for (name, a, q) in &cases {
        let (fast, path) = solve_with(LyapunovMethod::Auto, a, q);
        let fast = fast.unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(path, Some(LyapunovPath::SignIteration), "{name}");
        let (reference, path) = solve_with(LyapunovMethod::BartelsStewart, a, q);
        assert_eq!(path, Some(LyapunovPath::BartelsStewart), "{name}");
        let reference = reference.unwrap();
        let d = rel_diff(fast.as_ref(), reference.as_ref());
        assert!(d <= 1e-12, "{name}: sign vs Bartels–Stewart {d:e}");
        let res = relative_residual(a.as_ref(), fast.as_ref(), q.as_ref());
        assert!(res <= 1e-13, "{name}: residual {res:e}");
        assert_symmetric(fast.as_ref());
    }
}

#[test]
fn sign_iteration_matches_kronecker_reference() {
    let mut rng = StdRng::seed_from_u64(0x5eed_0102);
    for n in 1..=8 {
        let a = gershgorin_stable(&mut rng, n);
        let q = gram(&normal_mat(&mut rng, n, n));
        let (x, path) = solve_with(LyapunovMethod::Auto, &a, &q);
        assert_eq!(path, Some(LyapunovPath::SignIteration), "n={n}");
        let xr = kronecker_solution(a.as_ref(), q.as_ref());
        let d = rel_diff(x.unwrap().as_ref(), xr.as_ref());
        assert!(d <= 1e-12, "n={n}: {d:e}");
    }
}

#[test]
fn doubtful_systems_fall_back_to_bartels_stewart() {
    let mut rng = StdRng::seed_from_u64(0x5eed_0103);
    let spectra: [(&str, Vec<(f64, f64)>); 4] = [
        // α = −1e-11: stable for Bartels–Stewart (its margin is
        // 1e-12·‖A_b‖_F ≈ 5e-12 here), but tr(X_I)·‖A_b‖_F ≥ 2e11, beyond
        // the fast path's limit.
        (
            "lightly damped pair",
            vec![(-1e-11, 1.0), (-0.5, 0.0), (-2.0, 3.0), (-1.0, 0.0)],
        ),
        // The same with a tiny real eigenvalue next to O(1) ones.
        (
            "tiny eigenvalue",
            vec![(-1e-11, 0.0), (-1.0, 2.0), (-3.0, 0.0)],
        ),
        // One unstable eigenvalue.
        ("unstable", vec![(0.3, 0.0), (-1.0, 2.0), (-2.0, 0.0)]),
        // An unstable pair.
        ("unstable pair", vec![(0.1, 5.0), (-1.0, 0.0), (-4.0, 1.0)]),
    ];
    for (name, spectrum) in &spectra {
        let a = with_spectrum(&mut rng, spectrum);
        let n = a.nrows();
        let q = gram(&normal_mat(&mut rng, n, n));
        assert_decided_by_bartels_stewart(&a, &q, name);
    }
}

#[test]
fn stability_margin_is_the_same_on_both_paths() {
    // An eigenvalue pair at −ratio·STABILITY_TOLERANCE·‖A‖_F ± i, around
    // the tolerance: the fast path must never accept it (Bartels–Stewart
    // decides), whichever way the verdict goes.
    let mut rng = StdRng::seed_from_u64(0x5eed_0104);
    let q = gram(&normal_mat(&mut rng, 5, 5));
    let spectrum = |re: f64| [(re, 1.0), (-1.0, 0.0), (-2.0, 0.5)];
    for (k, &ratio) in [0.1, 0.5, 2.0, 10.0, 1e3].iter().enumerate() {
        // The same orthogonal basis for the probe and the system.
        let basis =
            |spectrum: &[(f64, f64)]| with_spectrum(&mut StdRng::seed_from_u64(k as u64), spectrum);
        let norm = fro(basis(&spectrum(0.0)).as_ref());
        let a = basis(&spectrum(-ratio * STABILITY_TOLERANCE * norm));
        assert_decided_by_bartels_stewart(&a, &q, &format!("ratio {ratio}"));
    }
}
