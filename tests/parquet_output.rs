//! `run --format parquet` (README "`run`"): `points.parquet` holds
//! the rows of `points.csv`, read back by an independent reader (pyarrow,
//! `tests/python/parquet_equals_csv.py`) cell by cell, numbers to the bit;
//! it has the guarantees of `points.csv`: a run killed at any moment and
//! resumed gives the uninterrupted run's bytes, shards merge to the single
//! run's bytes, and `pareto`, `merge` and the post-run steps read it as
//! they read CSV (the same front, byte for byte).

mod common_run;

use common_run::*;
use rand::{rngs::StdRng, Rng, SeedableRng};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

const TIMEOUT: Duration = Duration::from_secs(120);

/// 60 × 50 × 50 = 150 000 points: three row groups of 65 536 rows, the
/// last one short; the negative load resistances make some rows invalid
/// (null outputs).
const GRID: &str = r#""actuator.motor_constant" = { start = 100.0, stop = 300.0, count = 60 }
"actuator.load_resistance" = { start = -4.5, stop = 200.0, count = 50 }
"actuator.skyhook_gain" = { start = 0.0, stop = 3000.0, count = 50 }
"#;
const POINTS: u64 = 150_000;

/// A front over the same study, for `pareto` and `merge`.
const OBJECTIVES: &str = r#"
[objectives]
a_rms = "minimize"
power_mean = "maximize"
tire_load_ratio = "minimize"

[constraints]
travel = "travel_rms <= 0.05"
"#;

fn study() -> String {
    study_text("parquet", 280.0, GRID)
}

fn study_with_front() -> String {
    format!("{}{OBJECTIVES}", study())
}

const PARQUET: &[&str] = &["--format", "parquet"];

/// The same study run uninterrupted in both formats (once per binary).
struct Reference {
    _tmp: tempfile::TempDir,
    csv: PathBuf,
    parquet: PathBuf,
    took: Duration,
    /// The two directories' files as the runs left them, listed before any
    /// test adds to them (`report` writes report.html beside them).
    files: (Vec<String>, Vec<String>),
}

fn reference() -> &'static Reference {
    static R: OnceLock<Reference> = OnceLock::new();
    R.get_or_init(|| {
        let tmp = tempfile::tempdir().unwrap();
        let s = write_study(tmp.path(), "study.toml", &study_with_front());
        let (csv, parquet) = (tmp.path().join("csv"), tmp.path().join("parquet"));
        assert_success(&run(&s, &csv, &["--threads", "2"]), "CSV run");
        let t = Instant::now();
        assert_success(
            &run(&s, &parquet, &["--threads", "2", "--format", "parquet"]),
            "Parquet run",
        );
        let took = t.elapsed();
        let files = (entries(&csv), entries(&parquet));
        Reference {
            _tmp: tmp,
            csv,
            parquet,
            took,
            files,
        }
    })
}

/// Python with pyarrow: installed with pip if it is missing (CI installs it
/// before the tests; this keeps `cargo test` self-contained elsewhere).
fn python_with_pyarrow() -> &'static str {
    static READY: OnceLock<()> = OnceLock::new();
    READY.get_or_init(|| {
        let has = || {
            Command::new("python3")
                .args(["-c", "import pyarrow"])
                .status()
                .is_ok_and(|s| s.success())
        };
        if !has() {
            for extra in [&[][..], &["--break-system-packages"][..]] {
                let _ = Command::new("python3")
                    .args(["-m", "pip", "install", "--quiet", "pyarrow"])
                    .args(extra)
                    .status();
                if has() {
                    break;
                }
            }
        }
        assert!(
            has(),
            "the Parquet read-back test needs python3 with pyarrow: python3 -m pip install pyarrow"
        );
    });
    "python3"
}

/// `tests/python/parquet_equals_csv.py PARQUET CSV`: its report line.
fn pyarrow_equal(parquet: &Path, csv: &Path) -> String {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/parquet_equals_csv.py");
    let o = Command::new(python_with_pyarrow())
        .arg(script)
        .arg(parquet)
        .arg(csv)
        .output()
        .expect("python3");
    assert!(
        o.status.success(),
        "pyarrow read of {} differs from {}:\n{}",
        parquet.display(),
        csv.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).trim().to_string()
}

#[test]
fn pyarrow_reads_the_rows_of_points_csv() {
    let r = reference();
    let report = pyarrow_equal(&r.parquet.join("points.parquet"), &r.csv.join("points.csv"));
    assert_eq!(
        report,
        format!("rows {POINTS} columns 16 row_groups 3"),
        "{report}"
    );
    let (csv_files, parquet_dir_files) = &r.files;
    let parquet_files: Vec<String> = csv_files
        .iter()
        .map(|f| f.replace("points.csv", "points.parquet"))
        .collect();
    assert_eq!(
        parquet_dir_files, &parquet_files,
        "the same files, the data in Parquet"
    );
    let m = manifest(&r.parquet).unwrap();
    assert_eq!(m.get("format").map(String::as_str), Some("parquet"));
    assert!(!manifest(&r.csv).unwrap().contains_key("format"));
}

/// The post-run steps read `points.parquet` as they read `points.csv`: the
/// overview picture is the same but for the file's name in its title, and
/// so is the report of the run's rows.
#[test]
fn the_overview_and_report_from_parquet_are_the_csvs() {
    let r = reference();
    let overview = |dir: &Path| String::from_utf8(read(&dir.join("overview.svg"))).unwrap();
    assert_eq!(
        overview(&r.parquet).replace("points.parquet", "points.csv"),
        overview(&r.csv)
    );
    let report = |dir: &Path| {
        let o = Command::new(bin()).arg("report").arg(dir).output().unwrap();
        assert_success(&o, "report");
        let page = String::from_utf8(read(&dir.join("report.html"))).unwrap();
        page.replace("points.parquet", "points.csv")
            .replace(&dir.display().to_string(), "DIR")
    };
    let (from_csv, from_parquet) = (report(&r.csv), report(&r.parquet));
    assert!(
        from_csv.contains("150000 rows"),
        "the report counts the rows"
    );
    assert_eq!(from_parquet, from_csv);
}

#[test]
fn the_front_from_parquet_is_the_front_from_csv() {
    let r = reference();
    for f in ["pareto.csv", "pareto.svg", "pareto.toml"] {
        assert_same_bytes(&read(&r.parquet.join(f)), &read(&r.csv.join(f)), f);
    }
    // `regenopt pareto` on either file.
    let tmp = tempfile::tempdir().unwrap();
    let front = |input: &Path, out: &str| {
        let out = tmp.path().join(out);
        let o = Command::new(bin())
            .arg("pareto")
            .arg(input)
            .args(["--min", "a_rms", "--max", "power_mean"])
            .args(["--where", "tire_load_ratio <= 0.3"])
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert_success(&o, "pareto");
        read(&out)
    };
    let from_csv = front(&r.csv.join("points.csv"), "a.csv");
    let from_parquet = front(&r.parquet.join("points.parquet"), "b.csv");
    assert!(data_rows(&from_csv) > 10);
    assert_same_bytes(&from_parquet, &from_csv, "regenopt pareto");
}

#[test]
fn parquet_shards_merge_to_the_single_run() {
    let r = reference();
    let tmp = tempfile::tempdir().unwrap();
    let s = write_study(tmp.path(), "study.toml", &study_with_front());
    let shards: Vec<PathBuf> = (1..=3)
        .map(|k| {
            let dir = tmp.path().join(format!("s{k}"));
            let shard = format!("{k}/3");
            let o = run(&s, &dir, &["--shard", &shard, "--format", "parquet"]);
            assert_success(&o, &shard);
            assert!(dir.join("points.parquet").exists());
            dir
        })
        .collect();
    let out = tmp.path().join("merged");
    assert_success(&merge(&shards, &out), "merge");
    for f in ["points.parquet", "pareto.csv", "run.toml"] {
        assert_same_bytes(&read(&out.join(f)), &read(&r.parquet.join(f)), f);
    }
    // A CSV shard does not merge with Parquet ones.
    let csv_shard = tmp.path().join("c2");
    assert_success(&run(&s, &csv_shard, &["--shard", "2/3"]), "CSV shard");
    let mixed = [shards[0].clone(), csv_shard, shards[2].clone()];
    let e = assert_refused(&merge(&mixed, &tmp.path().join("mixed")), "mixed formats");
    assert!(e.contains("one format"), "{e}");
}

/// A Parquet run of `study` killed `at`; a kill that must land mid-run
/// (`mid_run`) and found the run finished (the machine outran the reference
/// run) is retried slower, at most twice, 4× each time.
fn killed_run(study: &Path, dir: &Path, at: KillAt, mid_run: bool) -> Killed {
    let mut slow = slowdown_for(reference().took);
    for attempt in 0..3 {
        let log = dir.with_extension("log");
        let k = kill_at(spawn_run(study, dir, PARQUET, &log, slow), dir, at, TIMEOUT);
        if !(mid_run && k.finished_first) || attempt == 2 {
            assert!(
                !mid_run || !k.finished_first,
                "the kill must land mid-run: {k:?}"
            );
            return k;
        }
        std::fs::remove_dir_all(dir).unwrap();
        slow *= 4.0;
    }
    unreachable!()
}

/// After a kill: what `run.toml` commits of `points.parquet.partial` is the
/// uninterrupted file's prefix, described by `points.parquet.footer`.
fn check_committed_prefix(dir: &Path, k: &Killed, reference: &[u8], what: &str) {
    let m = k.manifest.clone().expect("run.toml");
    if dir.join("points.parquet").exists() {
        assert!(
            field_bool(&m, "complete"),
            "{what}: renamed but not complete"
        );
        return;
    }
    let bytes = field_u64(&m, "bytes_done") as usize;
    if bytes == 0 {
        return;
    }
    let data = read(&dir.join("points.parquet.partial"));
    assert!(data.len() >= bytes, "{what}: shorter than committed");
    assert_same_bytes(&data[..bytes], &reference[..bytes], what);
    assert!(
        dir.join("points.parquet.footer").exists(),
        "{what}: a commit leaves the footer of its row groups"
    );
}

#[test]
fn a_killed_parquet_run_resumes_to_the_same_bytes() {
    let r = reference();
    let reference = read(&r.parquet.join("points.parquet"));
    let tmp = tempfile::tempdir().unwrap();
    let s = write_study(tmp.path(), "study.toml", &study_with_front());
    let span = r.took.mul_f64(slowdown_for(r.took));
    let mut rng = StdRng::seed_from_u64(0x9a4e_7001);
    // (when, whether the kill must land mid-run)
    let moments = [
        (KillAt::ManifestExists, true),
        (KillAt::RowsDone(1), true),
        (
            KillAt::After(span.mul_f64(rng.random_range(0.1..0.8))),
            false,
        ),
        (KillAt::RowsDone(POINTS * 2 / 3), true),
    ];
    for (i, (at, mid_run)) in moments.into_iter().enumerate() {
        let dir = tmp.path().join(format!("k{i}"));
        let k = killed_run(&s, &dir, at, mid_run);
        let what = format!("kill at {at:?}");
        check_committed_prefix(&dir, &k, &reference, &what);
        // --resume keeps the run's format; another one is refused.
        if !k.finished_first && !dir.join("points.parquet").exists() {
            let e = assert_refused(
                &run(&s, &dir, &["--resume", "--format", "csv"]),
                "resume as CSV",
            );
            assert!(e.contains("without --format"), "{e}");
        }
        assert_success(&run(&s, &dir, &["--resume", "--threads", "1"]), &what);
        assert_same_bytes(&read(&dir.join("points.parquet")), &reference, &what);
        assert!(!dir.join("points.parquet.footer").exists(), "{what}");
        assert!(!dir.join("points.parquet.partial").exists(), "{what}");
    }
}

#[test]
fn a_damaged_footer_file_stops_the_resume_with_its_name() {
    let tmp = tempfile::tempdir().unwrap();
    let s = write_study(tmp.path(), "study.toml", &study());
    let dir = tmp.path().join("d");
    killed_run(&s, &dir, KillAt::RowsDone(65_536), true);
    let footer = dir.join("points.parquet.footer");
    let mut bytes = read(&footer);
    let n = bytes.len();
    bytes[n / 2] ^= 0x5a;
    bytes.truncate(n - 3);
    std::fs::write(&footer, bytes).unwrap();
    let e = assert_refused(&run(&s, &dir, &["--resume"]), "damaged footer");
    assert!(e.contains("points.parquet"), "{e}");
}

/// A Parquet file written by another tool (pyarrow: integer and float32
/// columns, nulls, a nullable `stable`, text that needs quoting) gives the
/// front that the same table as CSV gives: the same rows, every cell the
/// same number (or the same text). Dictionary pages are decoded; plain
/// pages (v1 uncompressed, v2 Snappy) without nulls are read in place.
#[test]
fn a_foreign_parquet_file_has_the_front_of_its_csv() {
    for layout in ["dictionary", "plain-v1", "plain-v2"] {
        foreign_front_is_the_csv_front(layout);
    }
}

fn foreign_front_is_the_csv_front(layout: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let (parquet, csv) = (tmp.path().join("t.parquet"), tmp.path().join("t.csv"));
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/foreign_parquet.py");
    let o = Command::new(python_with_pyarrow())
        .arg(script)
        .arg(&parquet)
        .arg(&csv)
        .arg(layout)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let front = |input: &Path, out: &str| {
        let out = tmp.path().join(out);
        let o = Command::new(bin())
            .arg("pareto")
            .arg(input)
            .args(["--min", "cost", "--max", "gain", "--where", "w <= 20"])
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert_success(&o, "pareto");
        let mut r = csv::Reader::from_path(&out).unwrap();
        let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
        let rows: Vec<Vec<String>> = r
            .records()
            .map(|rec| rec.unwrap().iter().map(String::from).collect())
            .collect();
        (header, rows)
    };
    let (h_csv, from_csv) = front(&csv, "a.csv");
    let (h_parquet, from_parquet) = front(&parquet, "b.csv");
    assert_eq!(h_parquet, h_csv);
    assert!(
        from_csv.len() > 3,
        "a front of a few rows: {}",
        from_csv.len()
    );
    assert_eq!(from_parquet.len(), from_csv.len());
    for (a, b) in from_parquet.iter().zip(&from_csv) {
        for (x, y) in a.iter().zip(b) {
            match (x.parse::<f64>(), y.parse::<f64>()) {
                (Ok(u), Ok(v)) => assert_eq!(u.to_bits(), v.to_bits(), "{layout}: {a:?} vs {b:?}"),
                _ => assert_eq!(x, y, "{layout}: {a:?} vs {b:?}"),
            }
        }
    }
}
