//! Golden outputs of the bundled studies: every study in `studies/`, run
//! through the binary, reproduces the committed result files byte for byte.
//!
//! The files under `tests/golden/` were written by commit 7a3c03a (after
//! the `status` column, before the pluggable-model redesign of the issue
//! "Pluggable vehicle models"), so that the redesign can show that no
//! quarter-car number moved. They are not regenerated from the code under
//! test: a difference is a change in results, to be explained, not
//! re-recorded.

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
            assert_same_bytes(&got, &golden(study, file), &format!("{study}/{file}"));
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
    assert_same_bytes(&got, &golden(study, "schedule.csv"), "schedule.csv");
}
