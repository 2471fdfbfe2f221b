//! Interrupted runs lose nothing (DESIGN.md §6, README "run"): a real
//! `regenopt run` is killed with SIGKILL at several moments (before the
//! first commit, after it, at seeded random delays, late), then finished with
//! `--resume`; the result must be byte-identical to an uninterrupted run.
//! Also: bytes beyond the last commit (a torn write) are discarded, the
//! refusals around `--resume`, and `points.csv` never exists half-written.

mod common_run;

use common_run::*;
use rand::{rngs::StdRng, Rng, SeedableRng};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// Kill conditions that are not reached in this time fail the test.
const TIMEOUT: Duration = Duration::from_secs(120);

/// 60 x 50 x 100 = 300 000 points (about 1.5 s): long enough for several
/// commits (every ~0.5 s), so kills land mid-run. The lin load-resistance
/// axis starts negative: a few points are invalid (`stable = false`, empty
/// cells), so those rows are part of the byte comparison too.
const BIG_GRID: &str = r#""actuator.motor_constant" = { start = 100.0, stop = 300.0, count = 60 }
"actuator.load_resistance" = { start = -4.5, stop = 200.0, count = 50 }
"actuator.skyhook_gain" = { start = 0.0, stop = 3000.0, count = 100 }
"#;
const BIG_POINTS: u64 = 300_000;

/// 30 000 points, for the refusal tests (no kill timing needed beyond
/// "before it finishes").
const SMALL_GRID: &str = r#""actuator.motor_constant" = { start = 100.0, stop = 300.0, count = 30 }
"actuator.load_resistance" = { start = -4.5, stop = 200.0, count = 20 }
"actuator.skyhook_gain" = { start = 0.0, stop = 3000.0, count = 50 }
"#;

fn big_study() -> String {
    study_text("resume-big", 280.0, BIG_GRID)
}

fn small_study() -> String {
    study_text("resume-small", 280.0, SMALL_GRID)
}

/// An uninterrupted run (dir A): its `points.csv` and how long it took.
struct Reference {
    bytes: Vec<u8>,
    took: Duration,
}

impl Reference {
    /// How much to slow down a run of the same study that is to be killed
    /// (see [`slowdown_for`]).
    fn slowdown(&self) -> f64 {
        slowdown_for(self.took)
    }
}

/// Runs `text` uninterrupted (computed once per test binary; the run
/// directory is removed afterwards).
fn reference_of(text: &str) -> Reference {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(tmp.path(), "study.toml", text);
    let a = tmp.path().join("A");
    let t = Instant::now();
    let o = run(&study, &a, &["--threads", "2"]);
    let took = t.elapsed();
    assert_success(&o, "reference run");
    assert_eq!(entries(&a), RUN_FILES);
    Reference {
        bytes: read(&a.join("points.csv")),
        took,
    }
}

fn big_reference() -> &'static Reference {
    static R: OnceLock<Reference> = OnceLock::new();
    R.get_or_init(|| {
        let r = reference_of(&big_study());
        assert_eq!(data_rows(&r.bytes) as u64, BIG_POINTS);
        eprintln!(
            "big reference run: {BIG_POINTS} points in {:?}; killed runs slowed down {:.1}x",
            r.took,
            r.slowdown()
        );
        r
    })
}

fn small_reference() -> &'static Reference {
    static R: OnceLock<Reference> = OnceLock::new();
    R.get_or_init(|| reference_of(&small_study()))
}

/// After a kill: the committed prefix `bytes_done` of `points.csv.partial`
/// is exactly the reference's first `rows_done` rows (header included), and
/// a `points.csv` exists only for a run whose manifest says complete.
/// Returns whether the kill landed mid-run (no `points.csv`).
fn check_killed_state(dir: &Path, k: &Killed, reference: &[u8], what: &str) -> bool {
    let m = k
        .manifest
        .clone()
        .unwrap_or_else(|| panic!("{what}: no run.toml after the kill ({k:?})"));
    let complete = field_bool(&m, "complete");
    let rows = field_u64(&m, "rows_done") as usize;
    let bytes = field_u64(&m, "bytes_done") as usize;
    let points = dir.join("points.csv");
    let partial = dir.join("points.csv.partial");
    if points.exists() {
        assert!(
            complete,
            "{what}: points.csv exists but run.toml is not complete: {m:?}"
        );
        assert!(
            !partial.exists(),
            "{what}: both points.csv and points.csv.partial exist"
        );
        return false;
    }
    if bytes > 0 {
        let data = read(&partial);
        assert!(
            data.len() >= bytes,
            "{what}: points.csv.partial has {} bytes but run.toml commits {bytes}",
            data.len()
        );
        let prefix = &data[..bytes];
        assert_same_bytes(
            prefix,
            &reference[..bytes.min(reference.len())],
            &format!("{what}: committed prefix of points.csv.partial"),
        );
        assert_eq!(
            prefix.last(),
            Some(&b'\n'),
            "{what}: a commit must end at a row boundary"
        );
        assert_eq!(
            data_rows(prefix),
            rows,
            "{what}: rows_done does not match the committed bytes"
        );
    } else {
        assert_eq!(rows, 0, "{what}: rows_done > 0 with bytes_done = 0: {m:?}");
    }
    !complete
}

/// Resumes `dir` and checks the finished directory against `reference`.
fn resume_and_check(study: &Path, dir: &Path, threads: &str, reference: &[u8], what: &str) {
    let o = run(study, dir, &["--resume", "--threads", threads]);
    assert_success(&o, &format!("{what}: --resume"));
    assert_eq!(
        entries(dir),
        RUN_FILES,
        "{what}: after --resume the directory should hold exactly the files of a finished run (no points.csv.partial)"
    );
    assert_same_bytes(
        &read(&dir.join("points.csv")),
        reference,
        &format!("{what}: resumed points.csv vs uninterrupted run"),
    );
    let m = manifest(dir).expect("run.toml");
    assert!(field_bool(&m, "complete"), "{what}: run.toml not complete");
    assert_eq!(
        field_u64(&m, "rows_done") as usize,
        data_rows(reference),
        "{what}"
    );
    assert_eq!(
        field_u64(&m, "bytes_done") as usize,
        reference.len(),
        "{what}"
    );
}

#[test]
fn kill_9_at_several_moments_then_resume_is_byte_identical() {
    let t0 = Instant::now();
    let big = big_reference();
    let (reference, slow) = (&big.bytes[..], big.slowdown());
    // Expected duration of a slowed-down run; the random kills fall in it.
    let span = big.took.mul_f64(slow);
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(tmp.path(), "study.toml", &big_study());
    let mut rng = StdRng::seed_from_u64(0x5eed_0405);
    let late = BIG_POINTS * 55 / 100;
    let mut random_delay = || span.mul_f64(rng.random_range(0.02..0.9));
    // (name, when, threads of the killed run, threads of the resume,
    //  whether the kill must land mid-run)
    let moments: Vec<(&str, KillAt, &str, &str, bool)> = vec![
        (
            "very early (run.toml just written)",
            KillAt::ManifestExists,
            "2",
            "1",
            true,
        ),
        (
            "right after the first commit",
            KillAt::RowsDone(1),
            "1",
            "2",
            true,
        ),
        (
            "seeded random delay #1",
            KillAt::After(random_delay()),
            "2",
            "2",
            false,
        ),
        (
            "seeded random delay #2",
            KillAt::After(random_delay()),
            "2",
            "1",
            false,
        ),
        (
            "late (>= 55% committed)",
            KillAt::RowsDone(late),
            "2",
            "2",
            true,
        ),
    ];
    let mut summary = Vec::new();
    for (i, (name, at, threads, resume_threads, must_be_mid_run)) in moments.into_iter().enumerate()
    {
        let dir = tmp.path().join(format!("B{i}"));
        // The slowdown comes from the reference run's duration; if the
        // machine sped up since (CI's load varies), a kill that must land
        // mid-run may find the run finished: run it again slower (at most
        // twice more, 4x each time), never loosen what is checked.
        let mut slowdown = slow;
        let k = loop {
            let r = spawn_run(
                &study,
                &dir,
                &["--threads", threads],
                &tmp.path().join(format!("B{i}.log")),
                slowdown,
            );
            let k = kill_at(r, &dir, at, TIMEOUT);
            if !(must_be_mid_run && k.finished_first) || slowdown >= 16.0 * slow {
                break k;
            }
            std::fs::remove_dir_all(&dir).expect("remove the finished run");
            slowdown *= 4.0;
        };
        let what = format!("kill {name}");
        let mid_run = !k.finished_first && check_killed_state(&dir, &k, reference, &what);
        if must_be_mid_run {
            assert!(
                mid_run,
                "{what}: the kill did not land mid-run ({k:?}); the test needs it to"
            );
        }
        summary.push(format!(
            "{name}: killed at {:?}, mid-run {mid_run}, rows committed {}",
            k.at,
            k.manifest
                .as_ref()
                .and_then(|m| m.get("rows_done").cloned())
                .unwrap_or_default()
        ));
        resume_and_check(&study, &dir, resume_threads, reference, &what);
        std::fs::remove_dir_all(&dir).unwrap();
    }
    eprintln!(
        "kill moments ({:?} in all):\n  {}",
        t0.elapsed(),
        summary.join("\n  ")
    );
}

#[test]
fn torn_write_beyond_last_commit_is_discarded() {
    let big = big_reference();
    let reference = &big.bytes[..];
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(tmp.path(), "study.toml", &big_study());
    let mut rng = StdRng::seed_from_u64(0x7041);
    for round in 0..2 {
        let dir = tmp.path().join(format!("torn{round}"));
        let r = spawn_run(
            &study,
            &dir,
            &["--threads", "2"],
            &tmp.path().join(format!("torn{round}.log")),
            big.slowdown(),
        );
        let k = kill_at(r, &dir, KillAt::RowsDone(1), TIMEOUT);
        let what = format!("torn write, round {round}");
        assert!(
            !k.finished_first && check_killed_state(&dir, &k, reference, &what),
            "{what}: kill did not land mid-run: {k:?}"
        );
        let bytes = field_u64(k.manifest.as_ref().unwrap(), "bytes_done") as usize;
        let partial = dir.join("points.csv.partial");
        let mut data = read(&partial);
        if round == 1 {
            // A torn page: the uncommitted tail is overwritten with noise
            // (the committed prefix stays intact).
            for b in &mut data[bytes..] {
                *b = rng.random();
            }
        }
        // Garbage after the data: a half row, random bytes, stray newlines.
        data.extend_from_slice(b"100.0,5.0,30.30303");
        data.extend((0..4096).map(|_| rng.random::<u8>()));
        data.extend_from_slice(b"\n,,,true,\n1e308,NaN");
        std::fs::write(&partial, &data).unwrap();
        resume_and_check(&study, &dir, "2", reference, &what);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn points_csv_is_never_half_written() {
    let big = big_reference();
    let reference = &big.bytes[..];
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(tmp.path(), "study.toml", &big_study());
    let dir = tmp.path().join("live");
    let mut r = spawn_run(
        &study,
        &dir,
        &["--threads", "2"],
        &tmp.path().join("live.log"),
        big.slowdown(),
    );
    let points = dir.join("points.csv");
    let partial = dir.join("points.csv.partial");
    let (mut in_progress_polls, mut polls_with_data) = (0, 0);
    loop {
        let running = r.child.try_wait().unwrap().is_none();
        // Order matters: points.csv is looked at before run.toml, so a
        // points.csv seen here implies a complete manifest read afterwards.
        let points_seen = points.exists();
        let m = manifest(&dir);
        if points_seen {
            let m = m.expect("points.csv exists without run.toml");
            assert!(
                field_bool(&m, "complete"),
                "points.csv exists while run.toml says incomplete: {m:?}"
            );
            let len = std::fs::metadata(&points).unwrap().len() as usize;
            assert_eq!(len, reference.len(), "points.csv seen with a wrong length");
        } else if let Some(m) = m {
            if running && !field_bool(&m, "complete") {
                in_progress_polls += 1;
                let committed = field_u64(&m, "bytes_done");
                match std::fs::metadata(&partial) {
                    Ok(meta) => {
                        assert!(
                            meta.len() >= committed,
                            "points.csv.partial ({} bytes) shorter than committed {committed}",
                            meta.len()
                        );
                        if committed > 0 {
                            polls_with_data += 1;
                        }
                    }
                    Err(_) => assert!(
                        committed == 0 || points.exists(),
                        "run.toml commits {committed} bytes but there is neither points.csv.partial nor points.csv"
                    ),
                }
                let names = entries(&dir);
                assert!(
                    !names.iter().any(|n| n == "points.csv")
                        || field_bool(&manifest(&dir).unwrap(), "complete"),
                    "points.csv appeared before the run completed: {names:?}"
                );
            }
        }
        if !running {
            break;
        }
        assert!(r.started.elapsed() < TIMEOUT, "run did not finish");
        r.step();
        std::thread::sleep(Duration::from_millis(5));
    }
    let status = r.child.wait().unwrap();
    assert!(
        status.success(),
        "run failed: {}",
        std::fs::read_to_string(&r.log).unwrap_or_default()
    );
    assert!(
        in_progress_polls >= 5,
        "only {in_progress_polls} polls saw the run in progress; the grid is too small for this test"
    );
    assert!(
        polls_with_data >= 1,
        "no poll saw committed rows in points.csv.partial while the run was in progress"
    );
    assert_eq!(entries(&dir), RUN_FILES);
    assert_same_bytes(&read(&points), reference, "points.csv after the run");
}

/// A complete small run and an interrupted one, for the refusal tests.
struct Dirs {
    _tmp: tempfile::TempDir,
    study: PathBuf,
    study_text: String,
    complete: PathBuf,
    interrupted: PathBuf,
}

fn small_dirs() -> Dirs {
    let tmp = tempfile::tempdir().unwrap();
    let text = small_study();
    let study = write_study(tmp.path(), "study.toml", &text);
    let complete = tmp.path().join("complete");
    assert_success(&run(&study, &complete, &["--threads", "2"]), "small run");
    let interrupted = tmp.path().join("interrupted");
    let r = spawn_run(
        &study,
        &interrupted,
        &["--threads", "1"],
        &tmp.path().join("i.log"),
        small_reference().slowdown(),
    );
    let k = kill_at(r, &interrupted, KillAt::ManifestExists, TIMEOUT);
    assert!(
        !k.finished_first
            && check_killed_state(&interrupted, &k, &small_reference().bytes, "interrupted"),
        "small run was not interrupted: {k:?}"
    );
    Dirs {
        _tmp: tmp,
        study,
        study_text: text,
        complete,
        interrupted,
    }
}

#[test]
fn run_without_resume_into_a_run_is_refused_and_changes_nothing() {
    let d = small_dirs();
    for dir in [&d.complete, &d.interrupted] {
        let before = snapshot(dir);
        let o = run(&d.study, dir, &["--threads", "2"]);
        let line = assert_refused(&o, &format!("second run into {}", dir.display()));
        assert!(
            line.contains("--resume"),
            "the refusal should mention --resume: {line:?}"
        );
        assert!(
            line.contains(&dir.display().to_string()),
            "the refusal should name the directory: {line:?}"
        );
        assert_snapshot_unchanged(&before, dir, "refused second run");
    }
}

#[test]
fn resume_of_a_complete_run_is_a_no_op() {
    let d = small_dirs();
    let before = snapshot(&d.complete);
    for threads in ["1", "2"] {
        let o = run(&d.study, &d.complete, &["--resume", "--threads", threads]);
        assert_success(&o, "--resume of a complete run");
        assert_snapshot_unchanged(&before, &d.complete, "--resume of a complete run");
    }
    assert_same_bytes(
        &read(&d.complete.join("points.csv")),
        &small_reference().bytes,
        "complete run",
    );
}

#[test]
fn resume_into_an_empty_or_missing_dir_errors_clearly() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(tmp.path(), "study.toml", &small_study());
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let missing = tmp.path().join("missing");
    for dir in [&empty, &missing] {
        let o = run(&study, dir, &["--resume"]);
        let line = assert_refused(&o, &format!("--resume into {}", dir.display()));
        assert!(
            line.contains(&dir.display().to_string()),
            "the error should name the directory: {line:?}"
        );
        assert!(
            line.contains("resume"),
            "the error should say there is nothing to resume: {line:?}"
        );
    }
    assert!(
        entries(&empty).is_empty(),
        "empty dir gained files: {:?}",
        entries(&empty)
    );
    assert!(!missing.exists(), "--resume into a missing dir created it");
}

#[test]
fn resume_with_a_different_study_is_refused() {
    let d = small_dirs();
    // Change one grid value (the skyhook axis ends at 3001 instead of 3000).
    let changed_text = d.study_text.replace("stop = 3000.0", "stop = 3001.0");
    assert_ne!(changed_text, d.study_text);
    let changed = write_study(d.study.parent().unwrap(), "changed.toml", &changed_text);
    // Change a base value only (same grid, same header, same row count).
    let base_text = d
        .study_text
        .replace("sprung_mass = 280.0", "sprung_mass = 281.0");
    assert_ne!(base_text, d.study_text);
    let base = write_study(d.study.parent().unwrap(), "base.toml", &base_text);
    for dir in [&d.interrupted, &d.complete] {
        for other in [&changed, &base] {
            let before = snapshot(dir);
            let o = run(other, dir, &["--resume"]);
            let what = format!("--resume of {} with {}", dir.display(), other.display());
            let line = assert_refused(&o, &what);
            assert!(
                line.contains("different study"),
                "{what}: the refusal should say it is a different study: {line:?}"
            );
            assert_snapshot_unchanged(&before, dir, &what);
        }
    }
}

#[test]
fn resume_with_a_reformatted_study_is_accepted() {
    // README: the fingerprint is a hash of the validated study, "so comments
    // and formatting do not matter".
    let d = small_dirs();
    let text = reformatted(&d.study_text);
    assert_ne!(text, d.study_text);
    let copy = write_study(d.study.parent().unwrap(), "reformatted.toml", &text);
    resume_and_check(
        &copy,
        &d.interrupted,
        "2",
        &small_reference().bytes,
        "reformatted study",
    );
}

#[test]
fn resume_of_another_shard_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(tmp.path(), "study.toml", &big_study());
    // Shard 1/4 of the big study: complete, and interrupted.
    let complete = tmp.path().join("s1-complete");
    assert_success(
        &run(&study, &complete, &["--shard", "1/4", "--threads", "2"]),
        "shard 1/4",
    );
    let interrupted = tmp.path().join("s1-interrupted");
    let r = spawn_run(
        &study,
        &interrupted,
        &["--shard", "1/4", "--threads", "1"],
        &tmp.path().join("s1.log"),
        4.0,
    );
    let k = kill_at(r, &interrupted, KillAt::ManifestExists, TIMEOUT);
    assert!(!k.finished_first, "shard 1/4 finished before the kill");
    for dir in [&interrupted, &complete] {
        for (shard, what) in [
            ("2/4", "another shard"),
            ("1/2", "another split"),
            ("1/1", "no shard"),
        ] {
            let before = snapshot(dir);
            let mut args = vec!["--resume"];
            if shard != "1/1" {
                args.extend(["--shard", shard]);
            }
            let o = run(&study, dir, &args);
            let ctx = format!(
                "--resume {args:?} ({what}) into {} holding shard 1/4",
                dir.display()
            );
            let line = assert_refused(&o, &ctx);
            assert!(
                line.contains("1/4"),
                "{ctx}: the refusal should name the shard the directory holds (1/4): {line:?}"
            );
            assert_snapshot_unchanged(&before, dir, &ctx);
        }
    }
    // The right shard resumes fine.
    let o = run(&study, &interrupted, &["--resume", "--shard", "1/4"]);
    assert_success(&o, "--resume --shard 1/4");
    assert_same_bytes(
        &read(&interrupted.join("points.csv")),
        &read(&complete.join("points.csv")),
        "resumed shard 1/4",
    );
}

#[test]
fn kill_before_run_toml_existed_leaves_nothing_to_resume() {
    // README: "A task killed within its first milliseconds, before it wrote
    // run.toml, has done nothing: --resume says "nothing to resume"; run it
    // again without --resume." The first manifest is written atomically
    // (run.toml.partial, synced, renamed), so such a kill can leave the
    // directory holding only a torn run.toml.partial — that state, made
    // here byte for byte from a real manifest cut short.
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(tmp.path(), "study.toml", &small_study());
    let dir = tmp.path().join("killed-early");
    std::fs::create_dir(&dir).unwrap();
    let manifest = format!(
        "study = \"resume-small\"\nfingerprint = \"{}\"\nshard = 1\n",
        "0".repeat(16)
    );
    // What this version leaves: write_atomic's randomly named temporary.
    std::fs::write(dir.join(".regenopt-Xk3q9Z.tmp"), &manifest[..25]).unwrap();
    let before = snapshot(&dir);
    let o = run(&study, &dir, &["--resume"]);
    let line = assert_refused(&o, "--resume after a kill before run.toml existed");
    assert!(line.contains("nothing to resume"), "{line:?}");
    assert!(line.contains("without --resume"), "{line:?}");
    assert_snapshot_unchanged(&before, &dir, "refused --resume");
    // Run again without --resume: the stale partial is no obstacle and is
    // replaced; the result is the uninterrupted run's.
    assert_success(&run(&study, &dir, &["--threads", "2"]), "run again");
    assert_eq!(entries(&dir), RUN_FILES);
    assert_same_bytes(
        &read(&dir.join("points.csv")),
        &small_reference().bytes,
        "run after an early kill",
    );
}
