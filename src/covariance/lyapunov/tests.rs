use super::balance::balance;
use super::bartels_stewart::solve_small;
use super::kernels::{norm2, scaled_norm};
use super::schur::{householder, standardize_2x2};

use super::*;
use faer::complex::Complex;

/// Deterministic pseudo-random numbers in [-1, 1) (no dev-dependency
/// needed inside the library).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

fn random(n: usize, rng: &mut Lcg) -> Mat<f64> {
    Mat::from_fn(n, n, |_, _| rng.next())
}

fn to_mat(n: usize, v: &[f64]) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| v[i + n * j])
}

/// Eigenvalues read off the computed Schur form.
fn schur_eigenvalues(solver: &LyapunovSolver) -> Vec<Complex<f64>> {
    let n = solver.n;
    let r = |i: usize, j: usize| solver.h[i + n * j];
    let mut out = Vec::new();
    for w in solver.blocks.windows(2) {
        let k = w[0];
        if w[1] - k == 1 {
            out.push(Complex::new(r(k, k), 0.0));
        } else {
            let im = (r(k, k + 1) * r(k + 1, k)).abs().sqrt();
            out.push(Complex::new(r(k, k), im));
            out.push(Complex::new(r(k, k), -im));
        }
    }
    out
}

/// Checks `Uᵀ A_b U = R` (R quasi-triangular with standardised 2×2
/// blocks), `UᵀU = I`, and that `A_b = D⁻¹ A D`; returns the solver.
fn check_schur(a: &Mat<f64>) -> LyapunovSolver {
    let n = a.nrows();
    let mut solver = LyapunovSolver::new(n);
    solver.schur(a.as_ref()).unwrap();
    let d = &solver.scale;
    for &s in d {
        assert_eq!(s.log2().fract(), 0.0, "scale factors are powers of two");
    }
    let ab = Mat::from_fn(n, n, |i, j| a[(i, j)] * d[j] / d[i]);
    let u = to_mat(n, &solver.u);
    let r = Mat::from_fn(n, n, |i, j| solver.h[i + n * j]);
    for j in 0..n {
        for i in j + 2..n {
            assert_eq!(r[(i, j)], 0.0);
        }
    }
    for w in solver.blocks.windows(2) {
        let k = w[0];
        if w[1] - k == 2 {
            assert_eq!(r[(k, k)], r[(k + 1, k + 1)], "2×2 block not standardised");
            assert!(
                r[(k, k + 1)] * r[(k + 1, k)] < 0.0,
                "2×2 block with real eigenvalues"
            );
        } else if k + 1 < n {
            assert_eq!(r[(k + 1, k)], 0.0);
        }
    }
    let utu = u.transpose() * &u;
    let eye = Mat::<f64>::identity(n, n);
    let orth = frobenius((&utu - &eye).as_ref());
    assert!(
        orth < 1e-14 * (n as f64).max(1.0),
        "n = {n}: ‖UᵀU − I‖ = {orth:e}"
    );
    let diff = u.transpose() * &ab * &u - &r;
    let nab = frobenius(ab.as_ref()).max(f64::MIN_POSITIVE);
    assert!(
        frobenius(diff.as_ref()) <= 1e-14 * (n as f64) * nab,
        "n = {n}: ‖UᵀAU − R‖/‖A‖ = {:e}",
        frobenius(diff.as_ref()) / nab
    );
    solver
}

#[test]
fn schur_form_of_random_badly_scaled_matrices() {
    let mut rng = Lcg(7);
    for &n in &[1usize, 2, 3, 4, 5, 8, 13, 14, 30, 60, 100] {
        for _ in 0..3 {
            let mut a = random(n, &mut rng);
            // Badly scaled rows/columns to exercise the balancing.
            for i in 0..n {
                let s = 2f64.powi((i as i32 % 5) * 4 - 8);
                for k in 0..n {
                    a[(i, k)] *= s;
                    a[(k, i)] /= s;
                }
            }
            check_schur(&a);
        }
    }
}

#[test]
fn schur_form_of_structured_matrices() {
    let mut cases: Vec<Mat<f64>> = vec![
        Mat::zeros(4, 4),
        Mat::identity(5, 5),
        Mat::from_fn(6, 6, |i, j| if j == i + 1 { 1.0 } else { 0.0 }), // nilpotent
        Mat::from_fn(6, 6, |i, j| if j >= i { 1.0 + (i + j) as f64 } else { 0.0 }),
        Mat::from_fn(5, 5, |i, j| if i == j { -1.0 } else { 1e-300 }),
        Mat::from_fn(4, 4, |i, j| {
            [
                [0., 1., 0., 0.],
                [-1., 0., 0., 0.],
                [0., 0., 0., 2.],
                [0., 0., -2., 0.],
            ][i][j]
        }),
    ];
    // Cyclic permutations: all eigenvalues on the unit circle; standard
    // shifts stall and the exceptional shifts are needed.
    for n in 2..=9 {
        cases.push(Mat::from_fn(
            n,
            n,
            |i, j| if i == (j + 1) % n { 1.0 } else { 0.0 },
        ));
    }
    // Symmetric tridiagonal (real spectrum, many 2×2 splits).
    cases.push(Mat::from_fn(12, 12, |i, j| {
        if i == j {
            2.0
        } else if i.abs_diff(j) == 1 {
            -1.0
        } else {
            0.0
        }
    }));
    for a in &cases {
        let solver = check_schur(a);
        // Defective eigenvalues are only determined to ~ε^(1/m).
        compare_with_faer_eigenvalues(a, &solver, 1e-6 * frobenius(a.as_ref()).max(1.0));
    }
}

/// Matches the Schur form's eigenvalues one to one with faer's
/// `eigenvalues()`, each within `tol`; returns faer's.
fn compare_with_faer_eigenvalues(
    a: &Mat<f64>,
    solver: &LyapunovSolver,
    tol: f64,
) -> Vec<faer::c64> {
    let mine = schur_eigenvalues(solver);
    let reference = a.eigenvalues().unwrap();
    assert_eq!(mine.len(), reference.len());
    let mut used = vec![false; reference.len()];
    for z in &mine {
        let (best, dist) = reference
            .iter()
            .enumerate()
            .filter(|(k, _)| !used[*k])
            .map(|(k, w)| (k, (z - w).norm()))
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .unwrap();
        used[best] = true;
        assert!(
            dist <= tol,
            "eigenvalue {z} vs {} (tolerance {tol:e})",
            reference[best]
        );
    }
    reference
}

#[test]
fn eigenvalues_agree_with_faer() {
    let mut rng = Lcg(11);
    for &n in &[2usize, 3, 5, 8, 14, 30, 60] {
        let a = random(n, &mut rng);
        let mut solver = LyapunovSolver::new(n);
        solver.schur(a.as_ref()).unwrap();
        let reference = compare_with_faer_eigenvalues(&a, &solver, 1e-10 * n as f64);
        let abscissa = spectral_abscissa(a.as_ref()).unwrap();
        let expected = reference
            .iter()
            .map(|z| z.re)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!((abscissa - expected).abs() <= 1e-10 * (n as f64));
    }
}

#[test]
fn standardize_2x2_cases() {
    let cases = [
        (1.0, 2.0, 0.0, 3.0),
        (1.0, 0.0, 2.0, 3.0),
        (1.0, 2.0, -3.0, 1.0),
        (1.0, 2.0, 3.0, 4.0),
        (-1.0, 5.0, -0.1, 2.0),
        (0.0, 1.0, -1.0, 0.0),
        (2.0, 1e-20, 1e-20, 2.0),
        (1.0, 1.0, -1e-17, 1.0),
        (3.0, -4.0, 1e-12, -2.0),
    ];
    for &(a, b, c, d) in &cases {
        let (aa, bb, cc, dd, cs, sn) = standardize_2x2(a, b, c, d);
        assert!((cs * cs + sn * sn - 1.0).abs() < 1e-15);
        // [a b; c d] = [cs −sn; sn cs] [aa bb; cc dd] [cs sn; −sn cs]
        let g = [[cs, -sn], [sn, cs]];
        let t = [[aa, bb], [cc, dd]];
        let mut rec = [[0.0; 2]; 2];
        for (i, row) in rec.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                for k in 0..2 {
                    for l in 0..2 {
                        *v += g[i][k] * t[k][l] * g[j][l];
                    }
                }
            }
        }
        let orig = [[a, b], [c, d]];
        let scale = a.abs() + b.abs() + c.abs() + d.abs();
        for i in 0..2 {
            for j in 0..2 {
                assert!(
                    (rec[i][j] - orig[i][j]).abs() <= 4e-16 * scale,
                    "{orig:?} → {t:?}"
                );
            }
        }
        assert!(cc == 0.0 || (aa == dd && bb * cc < 0.0), "{orig:?} → {t:?}");
    }
}

#[test]
fn balancing_reduces_badly_scaled_norm() {
    let n = 3;
    let mut a = Mat::from_fn(n, n, |i, j| if i == j { -1.0 } else { 0.5 });
    a[(0, 1)] = 1e6;
    a[(1, 0)] = 1e-6;
    let mut v: Vec<f64> = (0..n * n).map(|k| a[(k % n, k / n)]).collect();
    let before = norm2(&v);
    let mut scale = vec![0.0; n];
    balance(n, &mut v, &mut scale);
    assert!(norm2(&v) < 1e-2 * before);
    for (k, &x) in v.iter().enumerate() {
        let (i, j) = (k % n, k / n);
        assert_eq!(
            x,
            a[(i, j)] * scale[j] / scale[i],
            "exact power-of-two scaling"
        );
    }
}

#[test]
fn norms_and_reflectors_at_extreme_scales() {
    for &s in &[1e-300, 1e-200, 1e-160, 1.0, 1e150, 1e300] {
        let x = [3.0 * s, 4.0 * s];
        assert!((norm2(&x) / (5.0 * s) - 1.0).abs() < 1e-15, "scale {s}");
        for &alpha0 in &[2.0 * s, -2.0 * s, 0.0] {
            let orig = [alpha0, 3.0 * s, -4.0 * s];
            let mut alpha = alpha0;
            let mut tail = [orig[1], orig[2]];
            let tau = householder(&mut alpha, &mut tail);
            // Apply H = I − τ v vᵀ, v = [1, tail], to the original vector.
            let v = [1.0, tail[0], tail[1]];
            let vx: f64 = v.iter().zip(&orig).map(|(a, b)| a * b).sum();
            let hx: Vec<f64> = (0..3).map(|k| orig[k] - tau * v[k] * vx).collect();
            let norm = scaled_norm(orig.iter().copied());
            assert!((hx[0] - alpha).abs() <= 1e-15 * norm, "scale {s}");
            assert!(hx[1].abs() <= 1e-15 * norm && hx[2].abs() <= 1e-15 * norm);
            assert!((alpha.abs() / norm - 1.0).abs() < 1e-15);
        }
    }
}

#[test]
fn all_instruction_set_levels_agree_bitwise() {
    let mut rng = Lcg(5);
    for &n in &[1usize, 2, 3, 4, 5, 7, 8, 13, 14, 30] {
        let mut a = random(n, &mut rng);
        for i in 0..n {
            a[(i, i)] -= n as f64;
        }
        let b = random(n, &mut rng);
        let q = &b * b.transpose();
        for method in [LyapunovMethod::Auto, LyapunovMethod::BartelsStewart] {
            let solve_at = |simd: Simd| {
                let mut solver = LyapunovSolver::with_method(n, method);
                solver.simd = simd;
                let mut x = Mat::zeros(n, n);
                solver.solve(a.as_ref(), q.as_ref(), x.as_mut()).unwrap();
                x
            };
            let x0 = solve_at(Simd::Baseline);
            let levels: &[Simd] = match Simd::detect() {
                Simd::Avx512 => &[Simd::Avx2, Simd::Avx512],
                Simd::Avx2 => &[Simd::Avx2],
                Simd::Baseline => &[],
            };
            for &level in levels {
                let x1 = solve_at(level);
                for j in 0..n {
                    for i in 0..n {
                        assert_eq!(
                            x0[(i, j)].to_bits(),
                            x1[(i, j)].to_bits(),
                            "n = {n}, {method:?}, {level:?}"
                        );
                    }
                }
            }
            assert!(relative_residual(a.as_ref(), x0.as_ref(), q.as_ref()) < 1e-14);
        }
    }
}

#[test]
fn small_solver_pivots() {
    let mut m = [[0.0; 4]; 4];
    m[0] = [0.0, 1.0, 0.0, 0.0];
    m[1] = [1.0, 0.0, 0.0, 0.0];
    m[2] = [0.0, 0.0, 0.0, 2.0];
    m[3] = [0.0, 0.0, 3.0, 0.0];
    let mut b = [1.0, 2.0, 4.0, 6.0];
    solve_small(&mut m, &mut b);
    assert_eq!(b, [2.0, 1.0, 2.0, 2.0]);
}
