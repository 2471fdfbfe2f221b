//! Constraint limits that a picture can draw as a line.

use super::selection::Selection;
use crate::expr::{Constraint, Expr};

/// The column and value of a constraint's limit when it has the form
/// `column OP c`, `k * column OP c`, `column * k OP c` or `c OP column`,
/// `c` an expression of constants and `baseline.*` values.
pub fn simple_limit(c: &Constraint, selection: &Selection) -> Option<(String, f64)> {
    let constant = |e: &Expr| -> Option<f64> {
        if e.variables().iter().any(|v| !v.starts_with("baseline.")) {
            return None;
        }
        let v = e.eval(&|n: &str| selection.baseline_value(n.strip_prefix("baseline.")?));
        v.is_finite().then_some(v)
    };
    let scaled = |e: &Expr| -> Option<(String, f64)> {
        match e {
            Expr::Var(n) => Some((n.clone(), 1.0)),
            Expr::Binary(a, '*', b) => match (a.as_ref(), b.as_ref()) {
                (Expr::Var(n), Expr::Number(k)) | (Expr::Number(k), Expr::Var(n)) => {
                    Some((n.clone(), *k))
                }
                _ => None,
            },
            _ => None,
        }
    };
    let (col, k, value) = match (scaled(&c.lhs), constant(&c.rhs)) {
        (Some((n, k)), Some(v)) => (n, k, v),
        _ => {
            let (n, k) = scaled(&c.rhs)?;
            (n, k, constant(&c.lhs)?)
        }
    };
    (k != 0.0).then(|| (col, value / k))
}
