//! Issue 10 reproductions, each kept as a regression test: two processes on
//! one run directory, `merge` of damaged or inconsistent shards, an
//! interrupted merge, manifests of another format, orphaned data without
//! `run.toml`, planted symlinks, `pareto` over its own input and plot axes
//! spanning more than f64 can subtract.

mod common_run;

use common_run::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

const TIMEOUT: Duration = Duration::from_secs(120);

/// A small study: 24 points, fast.
fn small_study(dir: &Path) -> PathBuf {
    let grid = "\"actuator.load_resistance\" = { start = 5.0, stop = 200.0, count = 6, scale = \"log\" }\n\"actuator.skyhook_gain\" = [0.0, 500.0, 1000.0, 2000.0]";
    write_study(dir, "small.toml", &study_text("small", 280.0, grid))
}

/// A study that takes seconds even at full speed (throttled further).
fn big_study(dir: &Path) -> PathBuf {
    let grid = "\"actuator.load_resistance\" = { start = 5.0, stop = 200.0, count = 400, scale = \"log\" }\n\"actuator.skyhook_gain\" = { start = 0.0, stop = 3000.0, count = 500 }";
    write_study(dir, "big.toml", &study_text("big", 280.0, grid))
}

/// Runs the binary with a watchdog: a hang fails the test instead of
/// blocking the suite.
fn run_bounded(args: &[&std::ffi::OsStr]) -> Output {
    let mut child = Command::new(bin())
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("start regenopt");
    let start = Instant::now();
    while child.try_wait().expect("try_wait").is_none() {
        if start.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("regenopt {args:?} did not finish within {TIMEOUT:?} (hang)");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child.wait_with_output().expect("output")
}

#[test]
fn a_second_process_is_refused_and_a_killed_holder_does_not_block_resume() {
    let tmp = tempfile::tempdir().unwrap();
    let study = big_study(tmp.path());
    let dir = tmp.path().join("run");
    let mut first = spawn_run(
        &study,
        &dir,
        &["--threads", "1"],
        &tmp.path().join("1.log"),
        50.0,
    );
    let pid = first.child.id();
    let start = Instant::now();
    while manifest(&dir).is_none() {
        assert!(
            start.elapsed() < TIMEOUT,
            "the first run never wrote run.toml"
        );
        first.step();
        std::thread::sleep(Duration::from_millis(1));
    }
    for extra in [&["--resume"][..], &[][..]] {
        let o = run(&study, &dir, extra);
        let line = assert_refused(&o, &format!("second run {extra:?} while the first runs"));
        assert!(
            line.contains(&format!("in use by pid {pid}")),
            "the refusal should name the holder's pid {pid}: {line}"
        );
    }
    // kill -9 of the holder leaves its lock file; it must not block.
    let killed = kill_at(first, &dir, KillAt::ManifestExists, TIMEOUT);
    assert!(
        !killed.finished_first,
        "the throttled run finished before the kill"
    );
    assert_success(&run(&study, &dir, &["--resume"]), "--resume after kill -9");
    let reference = tmp.path().join("reference");
    assert_success(&run(&study, &reference, &[]), "reference run");
    assert_same_bytes(
        &read(&dir.join("points.csv")),
        &read(&reference.join("points.csv")),
        "resumed points.csv",
    );
    assert_eq!(entries(&dir), RUN_FILES);
}

/// Two complete shards of the small study and the unsharded reference.
struct Shards {
    tmp: tempfile::TempDir,
    dirs: Vec<PathBuf>,
    reference: Vec<u8>,
}

fn shards() -> Shards {
    let tmp = tempfile::tempdir().unwrap();
    let study = small_study(tmp.path());
    let dirs: Vec<PathBuf> = (1..=2)
        .map(|k| {
            let d = tmp.path().join(format!("s{k}"));
            assert_success(&run(&study, &d, &["--shard", &format!("{k}/2")]), "shard");
            d
        })
        .collect();
    let whole = tmp.path().join("whole");
    assert_success(&run(&study, &whole, &[]), "whole");
    let reference = read(&whole.join("points.csv"));
    Shards {
        tmp,
        dirs,
        reference,
    }
}

fn assert_merge_refused(s: &Shards, dirs: &[PathBuf], what: &str, needle: &str) {
    let out = s
        .tmp
        .path()
        .join(format!("merged-{}", what.replace(' ', "-")));
    let line = assert_refused(&merge(dirs, &out), what);
    assert!(
        line.contains(needle),
        "{what}: expected {needle:?} in {line}"
    );
    assert!(!out.exists(), "{what}: merge created {}", out.display());
}

#[test]
fn merge_verifies_every_shard_before_writing_anything() {
    let s = shards();
    let points = s.dirs[0].join("points.csv");
    let good = read(&points);

    // Truncated data.
    std::fs::write(&points, &good[..good.len() / 2]).unwrap();
    assert_merge_refused(&s, &s.dirs, "truncated shard", "bytes");
    // Appended junk row (same length is impossible to keep: also caught by
    // the hash when the length is restored by cutting a row).
    let mut junk = good.clone();
    junk.extend_from_slice(b"1,2,true,3,4,5,6,7,8,9,10,11\n");
    std::fs::write(&points, &junk).unwrap();
    assert_merge_refused(&s, &s.dirs, "appended row", "bytes");
    // An edit that keeps the length: one digit changed.
    let mut edited = good.clone();
    let at = edited.len() - 3;
    edited[at] = if edited[at] == b'1' { b'2' } else { b'1' };
    std::fs::write(&points, &edited).unwrap();
    assert_merge_refused(&s, &s.dirs, "edited digit", "content hash");
    // A changed header (same length): used to leave points.csv.partial.
    let mut header = good.clone();
    header[0] = b'X';
    std::fs::write(&points, &header).unwrap();
    assert_merge_refused(&s, &s.dirs, "changed header", "content hash");
    std::fs::write(&points, &good).unwrap();

    // Swapped shard numbers in the manifests.
    let m1 = std::fs::read_to_string(s.dirs[0].join("run.toml")).unwrap();
    let m2 = std::fs::read_to_string(s.dirs[1].join("run.toml")).unwrap();
    std::fs::write(
        s.dirs[0].join("run.toml"),
        m1.replace("shard = 1", "shard = 2"),
    )
    .unwrap();
    std::fs::write(
        s.dirs[1].join("run.toml"),
        m2.replace("shard = 2", "shard = 1"),
    )
    .unwrap();
    assert_merge_refused(&s, &s.dirs, "swapped shard numbers", "does not match");
    std::fs::write(s.dirs[0].join("run.toml"), &m1).unwrap();
    std::fs::write(s.dirs[1].join("run.toml"), &m2).unwrap();

    // Intact again: the merge equals the unsharded run.
    let out = s.tmp.path().join("merged");
    assert_success(&merge(&s.dirs, &out), "merge of intact shards");
    assert_same_bytes(&read(&out.join("points.csv")), &s.reference, "merged");
    assert_eq!(entries(&out), RUN_FILES);
}

#[test]
fn a_merge_interrupted_before_its_rename_can_be_redone() {
    let s = shards();
    let out = s.tmp.path().join("merged");
    assert_success(&merge(&s.dirs, &out), "merge");
    // The state a kill just before the final rename leaves.
    std::fs::rename(out.join("points.csv"), out.join("points.csv.partial")).unwrap();
    assert_success(&merge(&s.dirs, &out), "merge redone");
    assert_same_bytes(&read(&out.join("points.csv")), &s.reference, "redone merge");
    assert_eq!(entries(&out), RUN_FILES);
    // A finished merge is not overwritten.
    let before = snapshot(&out);
    assert_refused(&merge(&s.dirs, &out), "merge over a finished one");
    assert_snapshot_unchanged(&before, &out, "merge over a finished one");
}

#[test]
fn manifests_of_another_format_are_refused_naming_the_version() {
    let s = shards();
    let m = std::fs::read_to_string(s.dirs[0].join("run.toml")).unwrap();
    assert!(m.contains("format_version = 3"), "{m}");
    let old: String = m
        .lines()
        .filter(|l| !l.starts_with("format_version") && !l.starts_with("data_hash"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(s.dirs[0].join("run.toml"), &old).unwrap();
    assert_merge_refused(&s, &s.dirs, "format 1 shard", "run format 1");
    let study = s.tmp.path().join("small.toml");
    let before = snapshot(&s.dirs[0]);
    let line = assert_refused(
        &run(&study, &s.dirs[0], &["--resume", "--shard", "1/2"]),
        "resume of format 1",
    );
    assert!(
        line.contains("run format 1") && line.contains("reads run format 3"),
        "{line}"
    );
    assert_snapshot_unchanged(&before, &s.dirs[0], "resume of format 1");
    std::fs::write(
        s.dirs[0].join("run.toml"),
        m.replace("format_version = 3", "format_version = 7"),
    )
    .unwrap();
    assert_merge_refused(&s, &s.dirs, "format 7 shard", "run format 7");
}

#[test]
fn without_run_toml_fresh_run_and_resume_give_one_consistent_message() {
    let tmp = tempfile::tempdir().unwrap();
    let study = small_study(tmp.path());
    let dir = tmp.path().join("run");
    assert_success(&run(&study, &dir, &[]), "run");
    std::fs::remove_file(dir.join("run.toml")).unwrap();
    let before = snapshot(&dir);
    let fresh = assert_refused(&run(&study, &dir, &[]), "fresh run");
    let resume = assert_refused(&run(&study, &dir, &["--resume"]), "--resume");
    assert_eq!(fresh, resume, "both must say the same");
    assert!(
        fresh.contains("no run.toml") && fresh.contains("choose another --out"),
        "{fresh}"
    );
    assert!(
        !fresh.contains("--resume"),
        "must not send the user to the other: {fresh}"
    );
    assert_snapshot_unchanged(&before, &dir, "refused runs");
}

#[test]
fn planted_symlinks_are_never_followed() {
    let tmp = tempfile::tempdir().unwrap();
    let study = small_study(tmp.path());
    let victim = tmp.path().join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    // The run's data file.
    let dir = tmp.path().join("run");
    std::fs::create_dir(&dir).unwrap();
    std::os::unix::fs::symlink(&victim, dir.join("points.csv.partial")).unwrap();
    assert_refused(&run(&study, &dir, &[]), "run over a planted partial");
    // A dangling link must not create its target either.
    let dangling = tmp.path().join("created-through-link.txt");
    let dir2 = tmp.path().join("run2");
    std::fs::create_dir(&dir2).unwrap();
    std::os::unix::fs::symlink(&dangling, dir2.join("points.csv.partial")).unwrap();
    assert_refused(&run(&study, &dir2, &[]), "run over a dangling partial link");
    assert!(
        !dangling.exists(),
        "the run wrote through a dangling symlink"
    );
    // pareto's atomic writes used a fixed temporary name next to --out.
    let whole = tmp.path().join("whole");
    assert_success(&run(&study, &whole, &[]), "run");
    let front = tmp.path().join("front.csv");
    std::os::unix::fs::symlink(&victim, tmp.path().join("front.csv.partial")).unwrap();
    std::os::unix::fs::symlink(&victim, tmp.path().join("front.svg.partial")).unwrap();
    let o = Command::new(bin())
        .args(["pareto".as_ref(), whole.join("points.csv").as_os_str()])
        .args(["--min", "a_rms", "--max", "power_mean", "--out"])
        .arg(&front)
        .output()
        .unwrap();
    assert_success(&o, "pareto with planted temporaries");
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
}

#[test]
fn pareto_refuses_to_overwrite_its_input() {
    let tmp = tempfile::tempdir().unwrap();
    let study = small_study(tmp.path());
    let dir = tmp.path().join("run");
    assert_success(&run(&study, &dir, &[]), "run");
    let points = dir.join("points.csv");
    let before = snapshot(&dir);
    let o = Command::new(bin())
        .arg("pareto")
        .arg(&points)
        .args(["--min", "a_rms", "--max", "power_mean", "--out"])
        .arg(dir.join(".").join("points.csv"))
        .output()
        .unwrap();
    let line = assert_refused(&o, "pareto X.csv --out X.csv");
    assert!(line.contains("overwrite the input"), "{line}");
    assert_snapshot_unchanged(&before, &dir, "pareto over its input");
}

#[test]
fn plot_axes_spanning_more_than_f64_max_are_drawn() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("sentinels.csv");
    let m = f64::MAX;
    std::fs::write(
        &csv,
        format!(
            "a,b\n{},1.0\n{},2.0\n1.0,{}\n2.0,{}\n0.5,0.5\n",
            -m, m, -m, m
        ),
    )
    .unwrap();
    let out = tmp.path().join("front.csv");
    let o = run_bounded(&[
        "pareto".as_ref(),
        csv.as_os_str(),
        "--min".as_ref(),
        "a".as_ref(),
        "--min".as_ref(),
        "b".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_success(&o, "pareto of DBL_MAX sentinels");
    let svg = std::fs::read_to_string(out.with_extension("svg")).unwrap();
    assert!(svg.starts_with("<svg"), "not an SVG");
}

#[test]
fn usage_errors_are_one_line_and_help_stays_rich() {
    let tmp = tempfile::tempdir().unwrap();
    let study = small_study(tmp.path());
    let out = tmp.path().join("out");
    let cases: Vec<Vec<std::ffi::OsString>> = vec![
        vec![],
        vec!["frobnicate".into()],
        vec!["run".into()],
        vec!["run".into(), study.clone().into()],
        vec![
            "run".into(),
            study.clone().into(),
            "--out".into(),
            out.clone().into(),
            "--bogus".into(),
        ],
        vec![
            "run".into(),
            study.clone().into(),
            "--out".into(),
            out.clone().into(),
            "--threads".into(),
            "many".into(),
        ],
        vec!["pareto".into(), "x.csv".into()],
        vec!["merge".into(), "--out".into(), out.clone().into()],
    ];
    for args in cases {
        let o = Command::new(bin()).args(&args).output().unwrap();
        let line = assert_refused(&o, &format!("regenopt {args:?}"));
        assert!(line.contains("--help"), "{line}");
        assert!(!out.exists(), "{args:?} created the output directory");
    }
    let help = Command::new(bin())
        .args(["run", "--help"])
        .output()
        .unwrap();
    assert_success(&help, "run --help");
    let text = String::from_utf8_lossy(&help.stdout);
    assert!(
        text.lines().count() > 10 && text.contains("--resume"),
        "{text}"
    );
}

#[test]
fn a_grid_point_out_of_the_valid_range_is_an_invalid_row_not_a_hang() {
    let tmp = tempfile::tempdir().unwrap();
    let mut text = study_text("speeds", 280.0, "\"road.speed\" = [1e-310, 30.0, 1e9]");
    text = text.replace("waviness = 2.0", "waviness = 2.1");
    let study = write_study(tmp.path(), "speeds.toml", &text);
    let dir = tmp.path().join("run");
    let o = run_bounded(&[
        "run".as_ref(),
        study.as_os_str(),
        "--out".as_ref(),
        dir.as_os_str(),
        "--quiet".as_ref(),
    ]);
    assert_success(&o, "run over out-of-range speeds");
    let csv = String::from_utf8(read(&dir.join("points.csv"))).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 3);
    assert!(
        rows[0].contains(",false,") && rows[2].contains(",false,"),
        "{csv}"
    );
    assert!(rows[1].contains(",true,"), "{csv}");
}
