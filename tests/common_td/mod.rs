//! Small dense linear algebra for the time-domain reference simulation:
//! fixed-size matrices, a scaling-and-squaring Taylor matrix exponential,
//! Van Loan's exact discretisation of a linear system driven by white noise,
//! and a Cholesky factorisation. Independent of the library's own solvers.
// Dense matrix code (exponentials, Cholesky) reads best with explicit indices.
#![allow(clippy::needless_range_loop)]
#![allow(dead_code)]

/// Row-major N×N matrix.
pub type Mat<const N: usize> = [[f64; N]; N];

pub fn zeros<const N: usize>() -> Mat<N> {
    [[0.0; N]; N]
}

pub fn identity<const N: usize>() -> Mat<N> {
    let mut m = zeros::<N>();
    for (i, row) in m.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    m
}

pub fn matmul<const N: usize>(a: &Mat<N>, b: &Mat<N>) -> Mat<N> {
    let mut c = zeros::<N>();
    for i in 0..N {
        for k in 0..N {
            let aik = a[i][k];
            if aik == 0.0 {
                continue;
            }
            for j in 0..N {
                c[i][j] += aik * b[k][j];
            }
        }
    }
    c
}

pub fn transpose<const N: usize>(a: &Mat<N>) -> Mat<N> {
    let mut t = zeros::<N>();
    for i in 0..N {
        for j in 0..N {
            t[j][i] = a[i][j];
        }
    }
    t
}

pub fn add<const N: usize>(a: &Mat<N>, b: &Mat<N>) -> Mat<N> {
    let mut c = *a;
    for i in 0..N {
        for j in 0..N {
            c[i][j] += b[i][j];
        }
    }
    c
}

pub fn scale<const N: usize>(a: &Mat<N>, s: f64) -> Mat<N> {
    let mut c = *a;
    for row in c.iter_mut() {
        for v in row.iter_mut() {
            *v *= s;
        }
    }
    c
}

/// Induced 1-norm (max column sum).
pub fn norm1<const N: usize>(a: &Mat<N>) -> f64 {
    (0..N)
        .map(|j| (0..N).map(|i| a[i][j].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Largest absolute entry of `a - b`.
pub fn max_abs_diff<const N: usize>(a: &Mat<N>, b: &Mat<N>) -> f64 {
    let mut m: f64 = 0.0;
    for i in 0..N {
        for j in 0..N {
            m = m.max((a[i][j] - b[i][j]).abs());
        }
    }
    m
}

/// Matrix exponential by scaling and squaring with a truncated Taylor series:
/// `e^A = (e^{A/2^s})^{2^s}` with `‖A/2^s‖₁ ≤ 1/4`, and the series of
/// `e^{A/2^s}` summed until its terms fall below 1e-20 relative (at most 30
/// terms; the remainder after k terms is below `(1/4)^k / k!`).
pub fn expm<const N: usize>(a: &Mat<N>) -> Mat<N> {
    let norm = norm1(a);
    let mut s = 0i32;
    if norm > 0.25 {
        s = (norm / 0.25).log2().ceil() as i32;
    }
    let x = scale(a, 0.5f64.powi(s));
    let mut sum = identity::<N>();
    let mut term = identity::<N>();
    for k in 1..=30 {
        term = scale(&matmul(&term, &x), 1.0 / k as f64);
        sum = add(&sum, &term);
        if norm1(&term) < 1e-20 * norm1(&sum) {
            break;
        }
    }
    for _ in 0..s {
        sum = matmul(&sum, &sum);
    }
    sum
}

/// Exact discretisation of `x' = A x + b ξ`, `E[ξ(t)ξ(t+τ)] = q δ(τ)`, over a
/// step `dt` (Van Loan 1978): with
/// `M = [[-A, b q bᵀ], [0, Aᵀ]] dt` and `e^M = [[F11, F12], [0, F22]]`,
/// `Φ = e^{A dt} = F22ᵀ` and `Qd = ∫₀^dt e^{As} b q bᵀ e^{Aᵀs} ds = Φ F12`.
/// `N2` must be `2 N`.
pub fn van_loan<const N: usize, const N2: usize>(
    a: &Mat<N>,
    b: &[f64; N],
    q: f64,
    dt: f64,
) -> (Mat<N>, Mat<N>) {
    assert_eq!(N2, 2 * N);
    let mut m = zeros::<N2>();
    for i in 0..N {
        for j in 0..N {
            m[i][j] = -a[i][j] * dt;
            m[i][N + j] = b[i] * q * b[j] * dt;
            m[N + i][N + j] = a[j][i] * dt;
        }
    }
    let e = expm(&m);
    let mut f12 = zeros::<N>();
    let mut f22 = zeros::<N>();
    for i in 0..N {
        for j in 0..N {
            f12[i][j] = e[i][N + j];
            f22[i][j] = e[N + i][N + j];
        }
    }
    let phi = transpose(&f22);
    let mut qd = matmul(&phi, &f12);
    // Exactly symmetric.
    for i in 0..N {
        for j in 0..i {
            let v = 0.5 * (qd[i][j] + qd[j][i]);
            qd[i][j] = v;
            qd[j][i] = v;
        }
    }
    (phi, qd)
}

/// Lower-triangular `L` with `L Lᵀ = S` (S symmetric positive definite).
/// Panics on a non-positive pivot.
pub fn cholesky<const N: usize>(s: &Mat<N>) -> Mat<N> {
    let mut l = zeros::<N>();
    for j in 0..N {
        let mut d = s[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        assert!(
            d > 0.0,
            "Cholesky: non-positive pivot {d:e} at {j} (matrix {s:?})"
        );
        let djj = d.sqrt();
        l[j][j] = djj;
        for i in j + 1..N {
            let mut v = s[i][j];
            for k in 0..j {
                v -= l[i][k] * l[j][k];
            }
            l[i][j] = v / djj;
        }
    }
    l
}

/// Stationary covariance of `x_{k+1} = Φ x_k + w_k`, `Cov w = Qd`, by the
/// doubling iteration `P ← P + Ψ P Ψᵀ`, `Ψ ← Ψ²` (exact for ρ(Φ) < 1).
pub fn discrete_stationary_covariance<const N: usize>(phi: &Mat<N>, qd: &Mat<N>) -> Mat<N> {
    let mut p = *qd;
    let mut psi = *phi;
    for _ in 0..64 {
        let next = add(&p, &matmul(&matmul(&psi, &p), &transpose(&psi)));
        psi = matmul(&psi, &psi);
        let change = max_abs_diff(&next, &p);
        let size = next.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        p = next;
        if change <= 1e-16 * size && norm1(&psi) < 1e-30 {
            break;
        }
    }
    p
}
