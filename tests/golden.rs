//! Golden outputs of the bundled studies: every study in `studies/`, run
//! through the binary, reproduces the committed result files byte for byte.
//!
//! The files under `tests/golden/` were written by commit 7a3c03a (after
//! the `status` column, before the pluggable-model redesign of the issue
//! "Pluggable vehicle models"), so that the redesign can show that no
//! quarter-car number moved. They are not regenerated from the code under
//! test: a difference is a change in results, to be explained, not
//! re-recorded. The redesign added output columns (`life_hours`,
//! `liftoff_probability`); every column the golden files have is compared
//! field by field, byte for byte, and the added columns are the only ones
//! allowed on top.

mod common_run;

use common_run::*;
use std::path::Path;
use std::process::Command;

/// Runs `regenopt ARGS` and asserts success.
fn regenopt(args: &[&std::ffi::OsStr], what: &str) {
    let o = Command::new(bin()).args(args).output().unwrap();
    assert_success(&o, what);
}

fn golden(study: &str, file: &str) -> Vec<u8> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(study)
        .join(file);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Columns added to the quarter car's output set after the golden files
/// were recorded.
const ADDED_COLUMNS: [&str; 2] = ["life_hours", "liftoff_probability"];

/// `got` without the [`ADDED_COLUMNS`] equals `golden` field by field
/// (every field's text byte for byte, same rows, same column order).
fn assert_same_columns(got: &[u8], golden: &[u8], what: &str) {
    let records = |bytes: &[u8]| -> Vec<csv::StringRecord> {
        csv::ReaderBuilder::new()
            .has_headers(false)
            .from_reader(bytes)
            .records()
            .map(|r| r.unwrap())
            .collect()
    };
    let (got, golden) = (records(got), records(golden));
    let keep: Vec<usize> = got[0]
        .iter()
        .enumerate()
        .filter(|(_, name)| !ADDED_COLUMNS.contains(name))
        .map(|(i, _)| i)
        .collect();
    assert_eq!(got.len(), golden.len(), "{what}: row count");
    for (line, (g, want)) in got.iter().zip(&golden).enumerate() {
        let kept: Vec<&str> = keep.iter().map(|&i| &g[i]).collect();
        let want: Vec<&str> = want.iter().collect();
        assert_eq!(kept, want, "{what}: line {} differs", line + 1);
    }
}

fn study_path(study: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("studies/{study}.toml"))
}

#[test]
fn bundled_run_studies_reproduce_their_golden_files() {
    let cases: [(&str, &[&str]); 3] = [
        ("quickstart", &["points.csv"]),
        ("pareto-quickstart", &["points.csv", "pareto.csv"]),
        ("paper-smooth-highway", &["points.csv"]),
    ];
    for (study, files) in cases {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        let path = study_path(study);
        regenopt(
            &[
                "run".as_ref(),
                path.as_os_str(),
                "--out".as_ref(),
                out.as_os_str(),
                "--quiet".as_ref(),
            ],
            study,
        );
        for file in files {
            let got = std::fs::read(out.join(file)).unwrap();
            assert_same_columns(&got, &golden(study, file), &format!("{study}/{file}"));
        }
    }
}

#[test]
fn bundled_schedule_study_reproduces_its_golden_file() {
    let study = "schedule-smooth-highway";
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let path = study_path(study);
    regenopt(
        &[
            "schedule".as_ref(),
            path.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ],
        study,
    );
    let got = std::fs::read(out.join("schedule.csv")).unwrap();
    assert_same_columns(&got, &golden(study, "schedule.csv"), "schedule.csv");
}
