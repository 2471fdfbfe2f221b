//! Placeholder replaced by the Pareto benchmark (issue 4).
fn main() {}
