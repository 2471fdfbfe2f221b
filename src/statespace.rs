//! Single-input single-output state-space sections and their cascade.
//!
//! Shaping filters (road) and weighting filters (ISO 2631 Wk) are built as
//! cascades of low-order sections: a cascade keeps the realisation
//! block-triangular and well conditioned, where a companion form of the same
//! transfer function loses digits already at order 4.

use faer::Mat;
use num_complex::Complex64;

/// `x' = A x + b u`, `y = c x + d u` with scalar input `u` and output `y`.
#[derive(Debug, Clone)]
pub struct Siso {
    pub a: Mat<f64>,
    pub b: Vec<f64>,
    pub c: Vec<f64>,
    pub d: f64,
}

impl Siso {
    /// A pure gain `y = d u` (no states).
    pub fn gain(d: f64) -> Self {
        Siso {
            a: Mat::zeros(0, 0),
            b: Vec::new(),
            c: Vec::new(),
            d,
        }
    }

    /// `(s + zero) / (s + pole)`, realised as `1 + (zero - pole)/(s + pole)`.
    pub fn first_order(zero: f64, pole: f64) -> Self {
        Siso {
            a: Mat::from_fn(1, 1, |_, _| -pole),
            b: vec![1.0],
            c: vec![zero - pole],
            d: 1.0,
        }
    }

    /// `(n2 s² + n1 s + n0) / (s² + d1 s + d0)` with `d0 > 0`.
    ///
    /// Realised with states scaled by the natural frequency `w = sqrt(d0)`,
    /// `A = [[0, w], [-w, -d1]]`, so both states have comparable magnitude.
    pub fn second_order(num: [f64; 3], den: [f64; 2]) -> Self {
        let [n2, n1, n0] = num;
        let [d1, d0] = den;
        let w = d0.sqrt();
        let beta1 = n1 - n2 * d1;
        let beta0 = n0 - n2 * d0;
        let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
            (0, 1) => w,
            (1, 0) => -w,
            (1, 1) => -d1,
            _ => 0.0,
        });
        Siso {
            a,
            b: vec![0.0, 1.0],
            c: vec![beta0 / w, beta1],
            d: n2,
        }
    }

    /// Number of states.
    pub fn order(&self) -> usize {
        self.b.len()
    }

    /// The series connection `next ∘ self`: the output of `self` drives `next`.
    pub fn then(&self, next: &Siso) -> Siso {
        let (n1, n2) = (self.order(), next.order());
        let n = n1 + n2;
        let mut a = Mat::zeros(n, n);
        for i in 0..n1 {
            for j in 0..n1 {
                a[(i, j)] = self.a[(i, j)];
            }
        }
        for i in 0..n2 {
            for j in 0..n1 {
                a[(n1 + i, j)] = next.b[i] * self.c[j];
            }
            for j in 0..n2 {
                a[(n1 + i, n1 + j)] = next.a[(i, j)];
            }
        }
        let b = self
            .b
            .iter()
            .copied()
            .chain(next.b.iter().map(|bi| bi * self.d))
            .collect();
        let c = self
            .c
            .iter()
            .map(|cj| next.d * cj)
            .chain(next.c.iter().copied())
            .collect();
        Siso {
            a,
            b,
            c,
            d: next.d * self.d,
        }
    }

    /// Cascade of sections, applied in order.
    pub fn cascade<'a>(sections: impl IntoIterator<Item = &'a Siso>) -> Siso {
        sections
            .into_iter()
            .fold(Siso::gain(1.0), |acc, s| acc.then(s))
    }

    /// Multiplies the transfer function by `k`.
    pub fn scaled(mut self, k: f64) -> Siso {
        self.c.iter_mut().for_each(|c| *c *= k);
        self.d *= k;
        self
    }

    /// Transfer function `c (sI - A)⁻¹ b + d` at `s = j omega` (omega in rad/s),
    /// evaluated by a dense complex solve (independent of the cascade structure).
    pub fn frequency_response(&self, omega: f64) -> Complex64 {
        let n = self.order();
        let s = Complex64::new(0.0, omega);
        let mut m: Vec<Complex64> = (0..n * n)
            .map(|k| {
                let (i, j) = (k / n, k % n);
                let diag = if i == j { s } else { Complex64::new(0.0, 0.0) };
                diag - self.a[(i, j)]
            })
            .collect();
        let mut rhs: Vec<Complex64> = self.b.iter().map(|&v| Complex64::new(v, 0.0)).collect();
        crate::linalg::eliminate(&mut m, n, &mut rhs, crate::linalg::Pivoting::COMPLEX);
        let y: Complex64 = self.c.iter().zip(&rhs).map(|(c, x)| x * *c).sum();
        y + self.d
    }
}
