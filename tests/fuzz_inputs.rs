//! Property tests (proptest, seeded, so deterministic): random and mutated
//! study files, CSVs and constraint expressions fed to the parsers.
//!
//! Through the library: never a panic; every error displays as one line;
//! a study that validates has a grid within the documented maximum and its
//! base design evaluates. Through the binary (fewer cases: a process each):
//! exit code 0 or 2, never a crash (101, 134, a signal) or a hang (a
//! watchdog kills a run after 120 s and fails the case); on exit 2 exactly
//! one `error: ` line and nothing in the output directory.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use regenopt::expr::{Constraint, Expr};
use regenopt::study::MAX_GRID_POINTS;
use regenopt::Study;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BASE: &str = include_str!("../studies/pareto-quickstart.toml");

/// Replacement values that probe the validators' edges.
const EXTREMES: [&str; 18] = [
    "0",
    "-1",
    "1e-310",
    "1e-300",
    "1e300",
    "1.7976931348623157e308",
    "nan",
    "inf",
    "-inf",
    "9223372036854775807",
    "1000000000000",
    "65536",
    "2.1",
    "[1e-300, 1e300]",
    "[1, 2, 3]",
    "\"x\\ny\"",
    "{ start = 1, stop = 2, count = 65536 }",
    "\"((((((((a))))))))\"",
];

/// A mutation of a study text: which line, and what is done to it.
#[derive(Debug, Clone)]
enum Mutation {
    /// Replace the value of the `line`-th `key = value` line.
    Value(usize, usize),
    /// Delete a line.
    Delete(usize),
    /// Duplicate a line.
    Duplicate(usize),
    /// Overwrite one byte.
    Byte(usize, u8),
    /// Cut the text at a byte offset.
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 0..EXTREMES.len()).prop_map(|(l, v)| Mutation::Value(l, v)),
        any::<usize>().prop_map(Mutation::Delete),
        any::<usize>().prop_map(Mutation::Duplicate),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Byte(i, b)),
        any::<usize>().prop_map(Mutation::Truncate),
    ]
}

fn apply(text: &str, mutations: &[Mutation]) -> String {
    let mut bytes = text.as_bytes().to_vec();
    for m in mutations {
        let s = String::from_utf8_lossy(&bytes).into_owned();
        let lines: Vec<&str> = s.lines().collect();
        let n = lines.len().max(1);
        bytes = match m {
            Mutation::Value(l, v) => {
                let values: Vec<usize> = (0..lines.len())
                    .filter(|&i| lines[i].contains(" = ") && !lines[i].starts_with('#'))
                    .collect();
                if values.is_empty() {
                    continue;
                }
                let i = values[l % values.len()];
                let key = lines[i].split(" = ").next().unwrap_or("");
                let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
                out[i] = format!("{key} = {}", EXTREMES[*v]);
                (out.join("\n") + "\n").into_bytes()
            }
            Mutation::Delete(l) => {
                let mut out: Vec<&str> = lines.clone();
                if !out.is_empty() {
                    out.remove(l % n);
                }
                (out.join("\n") + "\n").into_bytes()
            }
            Mutation::Duplicate(l) => {
                let mut out: Vec<&str> = lines.clone();
                if !out.is_empty() {
                    out.insert(l % n, lines[l % n]);
                }
                (out.join("\n") + "\n").into_bytes()
            }
            Mutation::Byte(i, b) => {
                let mut out = bytes.clone();
                if !out.is_empty() {
                    let k = i % out.len();
                    out[k] = *b;
                }
                out
            }
            Mutation::Truncate(i) => bytes[..i % (bytes.len() + 1)].to_vec(),
        };
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

fn runner(cases: u32) -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]),
    )
}

/// Library level: no panic, one-line errors, bounded grids.
#[test]
fn mutated_study_files_never_panic_and_errors_are_one_line() {
    runner(600)
        .run(&prop::collection::vec(mutation(), 1..4), |ms| {
            let text = apply(BASE, &ms);
            match Study::from_toml(&text, "fuzz.toml") {
                Ok(study) => {
                    let count = study
                        .axes
                        .iter()
                        .try_fold(1u128, |p, a| p.checked_mul(a.values.len() as u128));
                    prop_assert!(count.is_some_and(|c| c <= MAX_GRID_POINTS as u128));
                    // The base design and the first grid point evaluate
                    // (a status, never a panic).
                    let _ = study.base.evaluate();
                    if let Ok(d) = study.design(0) {
                        let _ = d.evaluate();
                    }
                }
                Err(e) => {
                    let line = e.to_string();
                    prop_assert!(!line.contains('\n'), "multi-line error: {line:?}");
                }
            }
            Ok(())
        })
        .unwrap();
}

/// Random expressions over a small alphabet, and deep nestings.
#[test]
fn random_expressions_never_panic_and_errors_are_one_line() {
    let alphabet: Vec<char> = "()+-*/<=> .0123456789eE_ab\n".chars().collect();
    let text = prop::collection::vec(0..alphabet.len(), 0..200)
        .prop_map(move |ix| ix.into_iter().map(|i| alphabet[i]).collect::<String>());
    let known = |n: &str| n == "a" || n == "b" || n == "a_b";
    runner(3000)
        .run(&text, |t| {
            for result in [
                Expr::parse(&t, known).map(|_| ()),
                Constraint::parse(&t, known).map(|_| ()),
            ] {
                if let Err(e) = result {
                    prop_assert!(!e.to_string().contains('\n'));
                }
            }
            Ok(())
        })
        .unwrap();
    for depth in [63, 64, 65, 1_000, 30_000] {
        for (open, close) in [("(", ")"), ("-", ""), ("-(", ")")] {
            let t = format!("{}a{} <= 1", open.repeat(depth), close.repeat(depth));
            let r = Constraint::parse(&t, known);
            if depth > 64 {
                let e = r.expect_err("beyond the nesting limit");
                assert!(e.to_string().contains("nested too deeply"), "{e}");
            }
        }
    }
    let long = vec!["a"; 5_000].join(" + ") + " <= 1";
    assert!(Constraint::parse(&long, known)
        .unwrap_err()
        .to_string()
        .contains("too long"));
}

/// Runs the binary with a watchdog and checks the contract; `out` is the
/// output directory, which a failure leaves absent or empty.
fn run_contract(args: &[&std::ffi::OsStr], out: &Path, what: &str) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_regenopt"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start regenopt");
    let start = Instant::now();
    while child.try_wait().expect("try_wait").is_none() {
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: no result within 120 s (hang)");
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    match o.status.code() {
        Some(0) => {}
        Some(2) => {
            assert!(
                err.starts_with("error: ") && err.ends_with('\n') && err.lines().count() == 1,
                "{what}: not one error line: {err:?}"
            );
            let written: Vec<_> = std::fs::read_dir(out)
                .map(|rd| rd.flatten().map(|e| e.file_name()).collect())
                .unwrap_or_default();
            assert!(
                written.is_empty(),
                "{what}: wrote {written:?} into {} although it failed",
                out.display()
            );
        }
        other => panic!("{what}: exit {other:?} (crash?)\nstderr: {err}"),
    }
}

#[test]
fn mutated_studies_through_the_binary_exit_0_or_2_with_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    let counter = std::cell::Cell::new(0usize);
    // Small grids only, so that a valid mutation runs in milliseconds.
    let base = BASE.to_string();
    runner(40)
        .run(&prop::collection::vec(mutation(), 1..3), |ms| {
            let i = counter.get();
            counter.set(i + 1);
            let text = apply(&base, &ms);
            if Study::from_toml(&text, "x").is_ok_and(|s| s.point_count() > 20_000) {
                return Ok(());
            }
            let study = tmp.path().join(format!("s{i}.toml"));
            std::fs::write(&study, &text).unwrap();
            let out = tmp.path().join(format!("out{i}"));
            run_contract(
                &[
                    "run".as_ref(),
                    study.as_os_str(),
                    "--out".as_ref(),
                    out.as_os_str(),
                    "--quiet".as_ref(),
                ],
                &out,
                &format!("study {ms:?}"),
            );
            Ok(())
        })
        .unwrap();
}

#[test]
fn random_csvs_through_pareto_exit_0_or_2_with_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    let counter = std::cell::Cell::new(0usize);
    let cell = prop_oneof![
        Just("".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-1.7976931348623157e308".to_string()),
        Just("1.7976931348623157e308".to_string()),
        Just("x\"y".to_string()),
        any::<f64>().prop_map(|v| v.to_string()),
        (-1e3f64..1e3).prop_map(|v| v.to_string()),
    ];
    let row = prop::collection::vec(cell, 1..5).prop_map(|c| c.join(","));
    let csv =
        prop::collection::vec(row, 0..30).prop_map(|rows| format!("a,b,c\n{}\n", rows.join("\n")));
    runner(40)
        .run(&csv, |text| {
            let i = counter.get();
            counter.set(i + 1);
            let input = tmp.path().join(format!("in{i}.csv"));
            std::fs::write(&input, &text).unwrap();
            let out = tmp.path().join(format!("out{i}"));
            std::fs::create_dir(&out).unwrap();
            let front = out.join("front.csv");
            run_contract(
                &[
                    "pareto".as_ref(),
                    input.as_os_str(),
                    "--min".as_ref(),
                    "a".as_ref(),
                    "--max".as_ref(),
                    "b".as_ref(),
                    "--where".as_ref(),
                    "c <= 100".as_ref(),
                    "--out".as_ref(),
                    front.as_os_str(),
                ],
                &out,
                &format!("csv {text:?}"),
            );
            Ok(())
        })
        .unwrap();
}
