//! Sharded runs and `regenopt merge` (DESIGN.md §6 "identical whatever the
//! thread count or shard split", README "run"): every split merges to the
//! bytes of a single run, shard sizes differ by at most one point, and merge
//! refuses anything that is not exactly the complete shards of one study,
//! naming the offending directory or shard. Bad `--shard` values are
//! rejected before anything is written.

mod common_run;

use common_run::*;
use rand::{rngs::StdRng, seq::SliceRandom, SeedableRng};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::Duration;

const TIMEOUT: Duration = Duration::from_secs(120);

/// 37 x 53 x 61 = 119 621 points: odd for every split used (mod 2 = 1,
/// mod 3 = 2, mod 4 = 1, mod 7 = 5), so shard sizes really differ. Negative
/// load resistances give some invalid rows (empty cells).
const GRID: &str = r#""actuator.motor_constant" = { start = 100.0, stop = 300.0, count = 37 }
"actuator.load_resistance" = { start = -4.5, stop = 200.0, count = 53 }
"actuator.skyhook_gain" = { start = 0.0, stop = 3000.0, count = 61 }
"#;
const POINTS: usize = 119_621;

/// 7 x 11 x 13 = 1001 points, for the merge refusals.
const SMALL_GRID: &str = r#""actuator.motor_constant" = { start = 100.0, stop = 300.0, count = 7 }
"actuator.load_resistance" = { start = 5.0, stop = 200.0, count = 11, scale = "log" }
"actuator.skyhook_gain" = { start = 0.0, stop = 3000.0, count = 13 }
"#;

fn study() -> String {
    study_text("shards", 280.0, GRID)
}

fn small_study() -> String {
    study_text("merge-small", 280.0, SMALL_GRID)
}

fn reference() -> &'static [u8] {
    static R: OnceLock<Vec<u8>> = OnceLock::new();
    R.get_or_init(|| {
        let tmp = tempfile::tempdir().unwrap();
        let s = write_study(tmp.path(), "study.toml", &study());
        let a = tmp.path().join("single");
        assert_success(&run(&s, &a, &["--threads", "2"]), "single run");
        let r = read(&a.join("points.csv"));
        assert_eq!(data_rows(&r), POINTS);
        r
    })
}

/// Header line (with newline) and data bytes of a CSV file.
fn split_header(bytes: &[u8]) -> (&[u8], &[u8]) {
    let end = bytes.iter().position(|&b| b == b'\n').expect("header line") + 1;
    bytes.split_at(end)
}

/// No output was written: the directory is absent or empty.
fn assert_nothing_written(out: &Path, what: &str) {
    assert!(
        !out.exists() || entries(out).is_empty(),
        "{what}: {} was written to: {:?}",
        out.display(),
        entries(out)
    );
}

/// Runs every shard `K/n` of `study` into `root/s{n}-{K}`, alternating 1 and
/// 2 threads, and returns the directories in shard order.
fn run_shards(study: &Path, root: &Path, n: usize) -> Vec<PathBuf> {
    (1..=n)
        .map(|k| {
            let dir = root.join(format!("s{n}-{k}"));
            let threads = if (k + n).is_multiple_of(2) { "1" } else { "2" };
            let o = run(
                study,
                &dir,
                &["--shard", &format!("{k}/{n}"), "--threads", threads],
            );
            assert_success(&o, &format!("shard {k}/{n}"));
            dir
        })
        .collect()
}

/// `dirs` in a seeded shuffled order that differs from the given one (when
/// there are at least two).
fn shuffled(dirs: &[PathBuf], seed: u64) -> Vec<PathBuf> {
    let mut v = dirs.to_vec();
    let mut rng = StdRng::seed_from_u64(seed);
    v.shuffle(&mut rng);
    if v.len() > 1 && v == dirs {
        v.reverse();
    }
    v
}

fn check_split(n: usize) {
    let reference = reference();
    let (ref_header, ref_data) = split_header(reference);
    let tmp = tempfile::tempdir().unwrap();
    let s = write_study(tmp.path(), "study.toml", &study());
    let dirs = run_shards(&s, tmp.path(), n);

    let mut counts = Vec::new();
    let mut concatenated = Vec::with_capacity(ref_data.len());
    for (i, dir) in dirs.iter().enumerate() {
        let what = format!("shard {}/{n}", i + 1);
        // Shard 1/1 is the whole grid: it gets the overview too.
        let expected: &[&str] = if n == 1 { &RUN_FILES } else { &SHARD_FILES };
        assert_eq!(
            entries(dir),
            expected,
            "{what}: files of the shard directory"
        );
        let bytes = read(&dir.join("points.csv"));
        let (header, data) = split_header(&bytes);
        assert_same_bytes(header, ref_header, &format!("{what}: header"));
        let rows = data_rows(&bytes);
        let m = manifest(dir).unwrap();
        assert!(field_bool(&m, "complete"), "{what}: run.toml not complete");
        assert_eq!(
            field_u64(&m, "rows_done") as usize,
            rows,
            "{what}: rows_done"
        );
        assert_eq!(field_u64(&m, "shard") as usize, i + 1, "{what}: shard");
        assert_eq!(field_u64(&m, "shards") as usize, n, "{what}: shards");
        counts.push(rows);
        concatenated.extend_from_slice(data);
    }
    let (min, max) = (*counts.iter().min().unwrap(), *counts.iter().max().unwrap());
    assert!(
        max - min <= 1,
        "N = {n}: shard sizes {counts:?} differ by more than one"
    );
    assert_eq!(
        counts.iter().sum::<usize>(),
        POINTS,
        "N = {n}: shard sizes {counts:?} do not sum to the grid"
    );
    // The shards are the contiguous slices of the single run, in order.
    assert_same_bytes(
        &concatenated,
        ref_data,
        &format!("N = {n}: shards concatenated in order vs single run"),
    );

    let order = shuffled(&dirs, 0x5a4d + n as u64);
    let out = tmp.path().join("merged");
    let o = merge(&order, &out);
    assert_success(&o, &format!("merge of {n} shards"));
    assert_eq!(
        entries(&out),
        RUN_FILES,
        "N = {n}: files of the merged directory"
    );
    assert_same_bytes(
        &read(&out.join("points.csv")),
        reference,
        &format!("N = {n}: merged points.csv vs single run"),
    );
    let m = manifest(&out).unwrap();
    assert!(field_bool(&m, "complete"), "merged run.toml not complete");
    assert_eq!(field_u64(&m, "rows_done") as usize, POINTS);
    assert_eq!(field_u64(&m, "bytes_done") as usize, reference.len());
}

#[test]
fn split_1_merges_to_the_single_run() {
    check_split(1);
}

#[test]
fn split_2_merges_to_the_single_run() {
    check_split(2);
}

#[test]
fn split_3_merges_to_the_single_run() {
    check_split(3);
}

#[test]
fn split_7_merges_to_the_single_run() {
    check_split(7);
}

#[test]
fn sharded_run_is_thread_count_independent() {
    let reference = reference();
    let tmp = tempfile::tempdir().unwrap();
    let s = write_study(tmp.path(), "study.toml", &study());
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let dir = tmp.path().join(format!("t{threads}"));
        assert_success(
            &run(&s, &dir, &["--shard", "2/3", "--threads", threads]),
            &format!("shard 2/3 with {threads} thread(s)"),
        );
        outputs.push(read(&dir.join("points.csv")));
    }
    assert_same_bytes(
        &outputs[0],
        &outputs[1],
        "shard 2/3: --threads 1 vs --threads 2",
    );
    // And it is the middle third of the single run.
    let (_, data) = split_header(&outputs[0]);
    let (_, ref_data) = split_header(reference);
    let (lo, hi) = (POINTS / 3, 2 * POINTS / 3);
    let rows: Vec<&[u8]> = ref_data.split_inclusive(|&b| b == b'\n').collect();
    assert!(
        (data_rows(&outputs[0]) as isize - (hi - lo) as isize).abs() <= 1,
        "shard 2/3 has {} rows, expected about {}",
        data_rows(&outputs[0]),
        hi - lo
    );
    let first = rows
        .iter()
        .position(|r| data.starts_with(r))
        .expect("first row of shard 2/3 not in the single run");
    let expected: Vec<u8> = rows[first..first + data_rows(&outputs[0])].concat();
    assert_same_bytes(data, &expected, "shard 2/3 vs its slice of the single run");
}

#[test]
fn more_shards_than_points_still_merge() {
    let tmp = tempfile::tempdir().unwrap();
    let text = study_text(
        "tiny",
        280.0,
        "\"actuator.load_resistance\" = [5.0, 10.0, 20.0, 35.0, 60.0]\n",
    );
    let s = write_study(tmp.path(), "study.toml", &text);
    let single = tmp.path().join("single");
    assert_success(&run(&s, &single, &[]), "single run");
    let dirs = run_shards(&s, tmp.path(), 7);
    let counts: Vec<usize> = dirs
        .iter()
        .map(|d| data_rows(&read(&d.join("points.csv"))))
        .collect();
    assert!(counts.iter().all(|&c| c <= 1), "shard sizes {counts:?}");
    assert_eq!(counts.iter().sum::<usize>(), 5, "shard sizes {counts:?}");
    let out = tmp.path().join("merged");
    assert_success(
        &merge(&shuffled(&dirs, 7), &out),
        "merge of 7 shards of 5 points",
    );
    assert_same_bytes(
        &read(&out.join("points.csv")),
        &read(&single.join("points.csv")),
        "merged vs single run (5 points, 7 shards)",
    );
}

/// Complete shards `1..=n` of the small study in `root/name-K`.
fn small_shards(root: &Path, text: &str, name: &str, n: usize) -> Vec<PathBuf> {
    let s = write_study(root, &format!("{name}.toml"), text);
    (1..=n)
        .map(|k| {
            let dir = root.join(format!("{name}-{k}"));
            assert_success(
                &run(
                    &s,
                    &dir,
                    &["--shard", &format!("{k}/{n}"), "--threads", "1"],
                ),
                &format!("{name} shard {k}/{n}"),
            );
            dir
        })
        .collect()
}

/// Runs a merge that must be refused; checks nothing is written to `out` and
/// the inputs are unchanged. Returns the error line.
fn refused_merge(dirs: &[PathBuf], out: &Path, what: &str) -> String {
    let before: Vec<_> = dirs.iter().map(|d| snapshot(d)).collect();
    let o = merge(dirs, out);
    let line = assert_refused(&o, what);
    assert_nothing_written(out, what);
    for (d, b) in dirs.iter().zip(&before) {
        assert_snapshot_unchanged(b, d, what);
    }
    line
}

fn path_text(p: &Path) -> String {
    p.display().to_string()
}

#[test]
fn merge_refuses_a_missing_shard() {
    let tmp = tempfile::tempdir().unwrap();
    let d = small_shards(tmp.path(), &small_study(), "a", 4);
    let out = tmp.path().join("out");
    let line = refused_merge(
        &[d[0].clone(), d[3].clone(), d[1].clone()],
        &out,
        "merge without shard 3/4",
    );
    assert!(
        line.contains("3/4"),
        "should name the missing shard 3/4: {line:?}"
    );
    let line = refused_merge(
        &[d[2].clone(), d[0].clone()],
        &out,
        "merge without 2/4 and 4/4",
    );
    assert!(
        line.contains("2/4") && line.contains("4/4"),
        "should name the missing shards 2/4 and 4/4: {line:?}"
    );
    // The complete set merges.
    assert_success(&merge(&d, &out), "merge of all four");
}

#[test]
fn merge_refuses_a_repeated_shard() {
    let tmp = tempfile::tempdir().unwrap();
    let text = small_study();
    let d = small_shards(tmp.path(), &text, "a", 4);
    // A second, separately run copy of shard 2/4.
    let again = small_shards(tmp.path(), &text, "again", 4)[1].clone();
    let out = tmp.path().join("out");
    let line = refused_merge(
        &[
            d[0].clone(),
            d[1].clone(),
            again.clone(),
            d[2].clone(),
            d[3].clone(),
        ],
        &out,
        "shard 2/4 from two directories",
    );
    assert!(
        line.contains("2/4"),
        "should name the repeated shard 2/4: {line:?}"
    );
    let line = refused_merge(
        &[
            d[0].clone(),
            d[1].clone(),
            d[2].clone(),
            d[3].clone(),
            d[0].clone(),
        ],
        &out,
        "the same directory twice",
    );
    assert!(
        line.contains("1/4"),
        "should name the repeated shard 1/4: {line:?}"
    );
}

#[test]
fn merge_refuses_a_shard_of_another_study() {
    let tmp = tempfile::tempdir().unwrap();
    let a = small_shards(tmp.path(), &small_study(), "a", 4);
    // Same name, same grid and header, only a base value differs.
    let other_text = small_study().replace("sprung_mass = 280.0", "sprung_mass = 300.0");
    assert_ne!(other_text, small_study());
    let b = small_shards(tmp.path(), &other_text, "b", 4);
    let out = tmp.path().join("out");
    let line = refused_merge(
        &[a[0].clone(), a[1].clone(), b[2].clone(), a[3].clone()],
        &out,
        "shard 3/4 of another study",
    );
    assert!(
        line.contains(&path_text(&b[2])),
        "should name the directory of the other study ({}): {line:?}",
        b[2].display()
    );
    let line = refused_merge(
        &[b[2].clone(), a[0].clone(), a[1].clone(), a[3].clone()],
        &out,
        "shard 3/4 of another study, given first",
    );
    assert!(
        line.contains(&path_text(&b[2])),
        "should name the directory of the other study ({}): {line:?}",
        b[2].display()
    );
}

#[test]
fn merge_refuses_shards_of_different_splits() {
    let tmp = tempfile::tempdir().unwrap();
    let text = small_study();
    let halves = small_shards(tmp.path(), &text, "half", 2);
    let thirds = small_shards(tmp.path(), &text, "third", 3);
    let out = tmp.path().join("out");
    let line = refused_merge(
        &[halves[0].clone(), thirds[1].clone()],
        &out,
        "1/2 with 2/3",
    );
    assert!(
        line.contains(&path_text(&thirds[1])) || line.contains("2/3"),
        "should name the 2/3 directory or shard: {line:?}"
    );
    let line = refused_merge(
        &[halves[0].clone(), halves[1].clone(), thirds[2].clone()],
        &out,
        "1/2, 2/2 with 3/3",
    );
    assert!(
        line.contains(&path_text(&thirds[2])) || line.contains("3/3"),
        "should name the 3/3 directory or shard: {line:?}"
    );
}

#[test]
fn merge_refuses_an_incomplete_shard() {
    let reference = reference();
    let tmp = tempfile::tempdir().unwrap();
    let s = write_study(tmp.path(), "study.toml", &study());
    let first = tmp.path().join("k1");
    assert_success(&run(&s, &first, &["--shard", "1/2"]), "shard 1/2");
    let second = tmp.path().join("k2");
    let r = spawn_run(
        &s,
        &second,
        &["--shard", "2/2", "--threads", "1"],
        &tmp.path().join("k2.log"),
        4.0,
    );
    let k = kill_at(r, &second, KillAt::ManifestExists, TIMEOUT);
    assert!(
        !k.finished_first && !second.join("points.csv").exists(),
        "shard 2/2 was not interrupted: {k:?}"
    );
    let out = tmp.path().join("out");
    let line = refused_merge(
        &[first.clone(), second.clone()],
        &out,
        "merge with an interrupted shard",
    );
    assert!(
        line.contains("incomplete"),
        "should say the shard is incomplete: {line:?}"
    );
    assert!(
        line.contains(&path_text(&second)) || line.contains("2/2"),
        "should name the incomplete directory or shard: {line:?}"
    );
    // Once resumed, the same merge succeeds and equals the single run.
    assert_success(
        &run(&s, &second, &["--shard", "2/2", "--resume"]),
        "--resume of shard 2/2",
    );
    assert_success(&merge(&[second, first], &out), "merge after resume");
    assert_same_bytes(
        &read(&out.join("points.csv")),
        reference,
        "merge after resume vs single run",
    );
}

#[test]
fn merge_refuses_a_non_run_directory() {
    let tmp = tempfile::tempdir().unwrap();
    let d = small_shards(tmp.path(), &small_study(), "a", 2);
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let stray = tmp.path().join("stray");
    std::fs::create_dir(&stray).unwrap();
    std::fs::write(stray.join("points.csv"), read(&d[0].join("points.csv"))).unwrap();
    let missing = tmp.path().join("missing");
    let out = tmp.path().join("out");
    for bad in [&empty, &stray, &missing] {
        let what = format!("merge with non-run dir {}", bad.display());
        let line = refused_merge(&[d[0].clone(), bad.clone(), d[1].clone()], &out, &what);
        assert!(
            line.contains(&path_text(bad)),
            "{what}: should name the directory: {line:?}"
        );
    }
}

#[test]
fn merge_refuses_an_out_that_holds_a_run() {
    let tmp = tempfile::tempdir().unwrap();
    let text = small_study();
    let d = small_shards(tmp.path(), &text, "a", 2);
    let s = write_study(tmp.path(), "single.toml", &text);
    let single = tmp.path().join("single");
    assert_success(&run(&s, &single, &[]), "single run");
    let merged = tmp.path().join("merged");
    assert_success(&merge(&d, &merged), "first merge");
    assert_same_bytes(
        &read(&merged.join("points.csv")),
        &read(&single.join("points.csv")),
        "merged vs single",
    );
    for out in [&single, &merged, &d[0]] {
        let what = format!("merge into {}", out.display());
        let before = snapshot(out);
        let inputs: Vec<_> = d.iter().map(|x| snapshot(x)).collect();
        let o = merge(&d, out);
        let line = assert_refused(&o, &what);
        assert!(
            line.contains(&path_text(out)),
            "{what}: should name the --out directory: {line:?}"
        );
        assert_snapshot_unchanged(&before, out, &what);
        for (x, b) in d.iter().zip(&inputs) {
            assert_snapshot_unchanged(b, x, &what);
        }
    }
}

#[test]
fn bad_shard_values_are_rejected_before_writing() {
    let tmp = tempfile::tempdir().unwrap();
    let s = write_study(tmp.path(), "study.toml", &small_study());
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    for (i, value) in ["0/4", "5/4", "abc", "3", "1/0", "-1/4"]
        .into_iter()
        .enumerate()
    {
        for out in [tmp.path().join(format!("out{i}")), empty.clone()] {
            let what = format!("--shard {value:?} --out {}", out.display());
            let o = run(&s, &out, &["--shard", value]);
            let line = assert_refused(&o, &what);
            assert!(
                line.contains("--shard") && line.contains("K/N"),
                "{what}: the message should name --shard and the form K/N: {line:?}"
            );
            assert_nothing_written(&out, &what);
        }
    }
}
