//! The error contract through the binary (README "Errors"; issue 16 item 6)
//! for `schedule`, `pareto` and `merge`: exit code 2, exactly one line
//! `error: ...` on stderr, and nothing written: the output directory is
//! unchanged (not created if it did not exist; the same files with the same
//! bytes if it did). Study-file errors of `run` are covered case by case in
//! `tests/study_errors.rs`, under the same assertions.

mod common_run;

use common_run::*;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `args`, asserts the contract, and that `out` is as before: absent
/// if it was absent, byte-identical if it existed. Returns the line.
fn assert_contract(args: &[OsString], out: &Path, what: &str) -> String {
    let existed = out.exists();
    let before = snapshot(out);
    let o = Command::new(bin())
        .args(args)
        .output()
        .expect("start regenopt");
    let line = assert_refused(&o, what);
    if existed {
        assert_snapshot_unchanged(&before, out, what);
    } else {
        assert!(!out.exists(), "{what}: created {}", out.display());
    }
    line
}

fn os(parts: &[&dyn AsRef<std::ffi::OsStr>]) -> Vec<OsString> {
    parts.iter().map(|p| p.as_ref().to_os_string()).collect()
}

const SCHEDULE_BASE: &str = r#"name = "schedule-errors"

[vehicle]
model = "quarter"
sprung_mass = 280.0
unsprung_mass = 28.0
suspension_stiffness = 16000.0
tire_stiffness = 128000.0

[actuator]
motor_constant = 209.6
coil_resistance = 3.0
load_resistance = 35.0

[road]
kind = "power-law"
roughness = 4.8e-7
waviness = 2.1
speed = 30.0

[baseline]
"actuator.load_resistance" = 35.0
"#;

const SCHEDULE: &str = r#"
[schedule]
bands = [[0.5, 1.5], [1.5, 4.0]]
bounds = [1.0, 500.0]
maximize = "power_mean"
constraints = ["tire_load_ratio <= 0.333"]
"#;

#[test]
fn schedule_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let cases = [
        ("no [schedule]", SCHEDULE_BASE.to_string(), "no [schedule]"),
        (
            "unknown key",
            format!("{SCHEDULE_BASE}{SCHEDULE}bogus = 1\n"),
            "schedule.bogus",
        ),
        (
            "inverted bounds",
            format!(
                "{SCHEDULE_BASE}{}",
                SCHEDULE.replace("[1.0, 500.0]", "[500.0, 1.0]")
            ),
            "schedule.bounds",
        ),
        (
            "unknown output",
            format!(
                "{SCHEDULE_BASE}{}",
                SCHEDULE.replace("\"power_mean\"", "\"power_man\"")
            ),
            "schedule.maximize",
        ),
        (
            "bad constraint",
            format!(
                "{SCHEDULE_BASE}{}",
                SCHEDULE.replace("<= 0.333", "<= (0.333")
            ),
            "schedule.constraints",
        ),
        (
            "study error",
            SCHEDULE_BASE.replace("speed = 30.0", "speed = -1.0"),
            "road.speed",
        ),
    ];
    for (i, (what, text, needle)) in cases.iter().enumerate() {
        let study = write_study(tmp.path(), &format!("s{i}.toml"), text);
        for out in [
            tmp.path().join(format!("new{i}")),
            fresh_dir_with_a_file(tmp.path(), i),
        ] {
            let line = assert_contract(&os(&[&"schedule", &study, &"--out", &out]), &out, what);
            assert!(
                line.contains(needle),
                "{what}: expected {needle:?} in {line}"
            );
        }
    }
    // The valid study works (so the cases above fail for their own reason).
    let study = write_study(tmp.path(), "ok.toml", &format!("{SCHEDULE_BASE}{SCHEDULE}"));
    let o = Command::new(bin())
        .args(os(&[&"schedule", &study, &"--out", &tmp.path().join("ok")]))
        .output()
        .unwrap();
    assert_success(&o, "valid schedule");
}

fn fresh_dir_with_a_file(root: &Path, i: usize) -> PathBuf {
    let d = root.join(format!("existing{i}"));
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("notes.txt"), "keep me").unwrap();
    d
}

fn small_run(root: &Path) -> (PathBuf, PathBuf) {
    let grid = "\"actuator.load_resistance\" = [5.0, 20.0, 80.0]\n\"actuator.skyhook_gain\" = [0.0, 1000.0]";
    let study = write_study(root, "small.toml", &study_text("small", 280.0, grid));
    let dir = root.join("run");
    assert_success(&run(&study, &dir, &[]), "small run");
    (study, dir)
}

#[test]
fn pareto_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let (_, dir) = small_run(tmp.path());
    let points = dir.join("points.csv");
    let junk = tmp.path().join("junk.csv");
    std::fs::write(&junk, "a_rms,power_mean\n1.0,2.0\nnot,a,row\x00\n").unwrap();
    let deep = format!("{}a_rms{} <= 1", "(".repeat(30_000), ")".repeat(30_000));
    let missing = tmp.path().join("missing.csv");
    let cases: Vec<(&str, Vec<OsString>, &str)> = vec![
        (
            "missing input",
            os(&[&"pareto", &missing, &"--min", &"a_rms"]),
            "missing.csv",
        ),
        (
            "unknown column",
            os(&[&"pareto", &points, &"--min", &"a_rmss"]),
            "a_rmss",
        ),
        ("no objective", os(&[&"pareto", &points]), "objective"),
        (
            "bad --where",
            os(&[
                &"pareto",
                &points,
                &"--min",
                &"a_rms",
                &"--where",
                &"a_rms <=",
            ]),
            "a_rms <=",
        ),
        (
            "deep --where",
            os(&[&"pareto", &points, &"--min", &"a_rms", &"--where", &deep]),
            "nested too deeply",
        ),
        (
            "newline in --where",
            os(&[
                &"pareto",
                &points,
                &"--min",
                &"a_rms",
                &"--where",
                &"a_rms\n<= x",
            ]),
            "\\n",
        ),
        (
            "malformed CSV",
            os(&[&"pareto", &junk, &"--min", &"a_rms"]),
            "junk.csv",
        ),
    ];
    for (i, (what, args, needle)) in cases.into_iter().enumerate() {
        for out in [
            tmp.path().join(format!("new{i}")),
            fresh_dir_with_a_file(tmp.path(), i),
        ] {
            let mut a = args.clone();
            a.extend(os(&[&"--out", &out.join("front.csv")]));
            let line = assert_contract(&a, &out, what);
            assert!(
                line.contains(needle),
                "{what}: expected {needle:?} in {line}"
            );
        }
    }
}

#[test]
fn merge_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let grid = "\"actuator.load_resistance\" = [5.0, 20.0, 80.0]\n\"actuator.skyhook_gain\" = [0.0, 1000.0]";
    let study = write_study(tmp.path(), "s.toml", &study_text("s", 280.0, grid));
    let other = write_study(tmp.path(), "o.toml", &study_text("o", 300.0, grid));
    let shard = |s: &Path, k: usize, n: usize, name: &str| {
        let d = tmp.path().join(name);
        assert_success(&run(s, &d, &["--shard", &format!("{k}/{n}")]), name);
        d
    };
    let s1 = shard(&study, 1, 2, "s1");
    let s2 = shard(&study, 2, 2, "s2");
    let o2 = shard(&other, 2, 2, "o2");
    let t1 = shard(&study, 1, 3, "t1");
    let not_a_run = fresh_dir_with_a_file(tmp.path(), 99);
    let incomplete = tmp.path().join("incomplete");
    std::fs::create_dir(&incomplete).unwrap();
    let m = std::fs::read_to_string(s2.join("run.toml")).unwrap();
    std::fs::write(
        incomplete.join("run.toml"),
        m.replace("complete = true", "complete = false"),
    )
    .unwrap();
    let cases: Vec<(&str, Vec<PathBuf>, &str)> = vec![
        (
            "not a run directory",
            vec![s1.clone(), not_a_run],
            "no run.toml",
        ),
        ("missing shard", vec![s1.clone()], "missing shard"),
        (
            "shard twice",
            vec![s1.clone(), s1.clone(), s2.clone()],
            "given twice",
        ),
        ("another study", vec![s1.clone(), o2], "another study"),
        (
            "another split",
            vec![s1.clone(), t1],
            "another study or split",
        ),
        (
            "incomplete shard",
            vec![s1.clone(), incomplete],
            "incomplete",
        ),
    ];
    for (i, (what, dirs, needle)) in cases.into_iter().enumerate() {
        for out in [
            tmp.path().join(format!("new{i}")),
            fresh_dir_with_a_file(tmp.path(), i),
        ] {
            let mut a = os(&[&"merge"]);
            a.extend(dirs.iter().map(|d| d.as_os_str().to_os_string()));
            a.extend(os(&[&"--out", &out]));
            let line = assert_contract(&a, &out, what);
            assert!(
                line.contains(needle),
                "{what}: expected {needle:?} in {line}"
            );
        }
    }
    // Into a directory holding a finished run: refused, unchanged.
    let root = tmp.path().join("done-root");
    std::fs::create_dir(&root).unwrap();
    let (_, done) = small_run(&root);
    let mut a = os(&[&"merge", &s1, &s2]);
    a.extend(os(&[&"--out", &done]));
    assert_contract(&a, &done, "merge over a finished run");
}
