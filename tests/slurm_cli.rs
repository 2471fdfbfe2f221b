//! `regenopt slurm` without a cluster (README "Running on a cluster"; the
//! real single-node Slurm run is scripts/slurm-local.sh): the written batch
//! scripts, run by bash as Slurm would run them (one process per array task
//! id, then the merge), give points.csv and pareto.csv byte-identical to a
//! single `regenopt run`; a re-run lists only the shards not complete; a
//! stand-in `sbatch` on PATH receives the array and then the merge with
//! `--dependency=afterok:<array id>`; without sbatch, `--submit` fails with
//! one line and writes nothing.

mod common_run;

use common_run::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bundled_study() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/pareto-quickstart.toml")
}

/// `regenopt slurm STUDY --shards N --out OUT EXTRA...` with `PATH` set to
/// `path`.
fn slurm(study: &Path, shards: usize, out: &Path, extra: &[&str], path: &str) -> Output {
    Command::new(bin())
        .arg("slurm")
        .arg(study)
        .args(["--shards", &shards.to_string(), "--out"])
        .arg(out)
        .args(extra)
        .env("PATH", path)
        .output()
        .expect("cannot start regenopt")
}

fn system_path() -> String {
    std::env::var("PATH").unwrap_or_default()
}

/// Runs a written batch script the way slurmd does: bash, with the task id
/// in the environment.
fn run_script(script: &Path, task: Option<usize>) -> Output {
    let mut cmd = Command::new("bash");
    cmd.arg(script);
    if let Some(k) = task {
        cmd.env("SLURM_ARRAY_TASK_ID", k.to_string());
    }
    cmd.output().expect("cannot start bash")
}

fn array_line(out: &Path) -> String {
    let text = std::fs::read_to_string(out.join("slurm/shards.sbatch")).unwrap();
    text.lines()
        .find(|l| l.starts_with("#SBATCH --array="))
        .unwrap_or_else(|| panic!("no --array line in\n{text}"))
        .to_string()
}

#[test]
fn scripts_run_by_task_id_merge_to_the_single_run() {
    let tmp = tempfile::tempdir().unwrap();
    let single = tmp.path().join("single");
    assert_success(&run(&bundled_study(), &single, &[]), "single run");

    let out = tmp.path().join("cluster");
    let o = slurm(&bundled_study(), 4, &out, &[], &system_path());
    assert_success(&o, "slurm");
    assert!(
        stderr_of(&o).contains("submit with: bash"),
        "{}",
        stderr_of(&o)
    );
    assert_eq!(array_line(&out), "#SBATCH --array=1-4");

    // Shard 3 first, and twice: a finished shard's rerun resumes and changes nothing.
    for k in [3, 3, 1, 4] {
        assert_success(
            &run_script(&out.join("slurm/shards.sbatch"), Some(k)),
            "task",
        );
    }
    let shard3 = read(&out.join("shard-3/points.csv"));
    assert_success(
        &slurm(&bundled_study(), 4, &out, &[], &system_path()),
        "re-run",
    );
    assert_eq!(array_line(&out), "#SBATCH --array=2");
    assert_success(
        &run_script(&out.join("slurm/shards.sbatch"), Some(2)),
        "task 2",
    );
    assert_same_bytes(
        &read(&out.join("shard-3/points.csv")),
        &shard3,
        "shard 3 after a rerun",
    );

    let o = slurm(&bundled_study(), 4, &out, &[], &system_path());
    assert_success(&o, "all complete");
    assert!(
        stderr_of(&o).contains("all 4 shards are complete"),
        "{}",
        stderr_of(&o)
    );
    assert_success(&run_script(&out.join("slurm/merge.sbatch"), None), "merge");
    for f in ["points.csv", "pareto.csv"] {
        assert_same_bytes(&read(&out.join(f)), &read(&single.join(f)), f);
    }
    // With sbatch on PATH (a stand-in, so that the test does not depend on
    // the machine having Slurm), a merged run submits nothing.
    let fake = tmp.path().join("fake");
    let o = slurm(
        &bundled_study(),
        4,
        &out,
        &["--submit"],
        &fake_slurm(&fake, ""),
    );
    assert_success(&o, "merged");
    assert!(stderr_of(&o).contains("nothing to do"), "{}", stderr_of(&o));
    assert!(!fake.join("sbatch.log").exists(), "sbatch was called");
}

/// `--format parquet`: the tasks write `points.parquet` shards (a rerun of a
/// finished one resumes it without a format clash), and the merge job
/// writes the single run's `points.parquet`.
#[test]
fn parquet_shards_by_task_id_merge_to_the_single_run() {
    let tmp = tempfile::tempdir().unwrap();
    let single = tmp.path().join("single");
    let parquet = ["--format", "parquet"];
    assert_success(&run(&bundled_study(), &single, &parquet), "single run");
    let out = tmp.path().join("cluster");
    let o = slurm(&bundled_study(), 3, &out, &parquet, &system_path());
    assert_success(&o, "slurm");
    let script = String::from_utf8(read(&out.join("slurm/shards.sbatch"))).unwrap();
    assert!(
        script.contains("--quiet --format parquet $resume"),
        "{script}"
    );
    for k in [2, 2, 1, 3] {
        assert_success(
            &run_script(&out.join("slurm/shards.sbatch"), Some(k)),
            "task",
        );
    }
    assert!(out.join("shard-2/points.parquet").exists());
    let o = slurm(&bundled_study(), 3, &out, &parquet, &system_path());
    assert!(
        stderr_of(&o).contains("all 3 shards are complete"),
        "{}",
        stderr_of(&o)
    );
    assert_success(&run_script(&out.join("slurm/merge.sbatch"), None), "merge");
    for f in ["points.parquet", "pareto.csv"] {
        assert_same_bytes(&read(&out.join(f)), &read(&single.join(f)), f);
    }
}

#[test]
fn an_interrupted_shard_is_listed_again_and_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("cluster");
    assert_success(
        &slurm(&bundled_study(), 3, &out, &[], &system_path()),
        "slurm",
    );
    for k in 1..=3 {
        assert_success(
            &run_script(&out.join("slurm/shards.sbatch"), Some(k)),
            "task",
        );
    }
    // Shard 2 as a killed task leaves it: a manifest that is not complete.
    let shard2 = out.join("shard-2");
    let complete = read(&shard2.join("points.csv"));
    std::fs::remove_dir_all(&shard2).unwrap();
    let killed = run(&bundled_study(), &shard2, &["--shard", "2/3"]);
    assert_success(&killed, "shard 2");
    std::fs::rename(shard2.join("points.csv"), shard2.join("points.csv.partial")).unwrap();
    let text = std::fs::read_to_string(shard2.join("run.toml")).unwrap();
    std::fs::write(
        shard2.join("run.toml"),
        text.replace("complete = true", "complete = false"),
    )
    .unwrap();

    let o = slurm(&bundled_study(), 3, &out, &[], &system_path());
    assert_success(&o, "re-run");
    assert_eq!(array_line(&out), "#SBATCH --array=2");
    assert!(
        stderr_of(&o).contains("shards 2 of 3; 2 already complete"),
        "{}",
        stderr_of(&o)
    );
    let task = run_script(&out.join("slurm/shards.sbatch"), Some(2));
    assert_success(&task, "task 2 again");
    assert_same_bytes(
        &read(&shard2.join("points.csv")),
        &complete,
        "resumed shard 2",
    );
}

/// A stand-in for sbatch that logs its arguments and answers like
/// `--parsable`; and a squeue that reports `queued` (or nothing).
fn fake_slurm(dir: &Path, queued: &str) -> String {
    use std::os::unix::fs::PermissionsExt;
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let log = dir.join("sbatch.log");
    let scripts = [
        (
            "sbatch",
            format!(
                "#!/bin/sh\necho \"$*\" >> '{}'\nn=$(wc -l < '{}')\necho \"$((100 + n));test-cluster\"\n",
                log.display(),
                log.display()
            ),
        ),
        ("squeue", format!("#!/bin/sh\nprintf '{queued}'\n")),
    ];
    for (name, text) in scripts {
        let p = bin.join(name);
        std::fs::write(&p, text).unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    format!("{}:{}", bin.display(), system_path())
}

#[test]
fn submit_chains_the_merge_on_the_array_job() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("cluster");
    let path = fake_slurm(tmp.path(), "");
    let o = slurm(
        &bundled_study(),
        4,
        &out,
        &[
            "--submit",
            "--partition",
            "short",
            "--time",
            "10:00",
            "--cpus-per-task",
            "2",
        ],
        &path,
    );
    assert_success(&o, "submit");
    let err = stderr_of(&o);
    assert!(
        err.contains("submitted array job 101 (shards 1-4 of 4)") && err.contains("merge job 102"),
        "{err}"
    );
    let out = out.canonicalize().unwrap();
    let log = std::fs::read_to_string(tmp.path().join("sbatch.log")).unwrap();
    let slurm_dir = out.join("slurm");
    assert_eq!(
        log,
        format!(
            "--parsable {0}/shards.sbatch\n--parsable --kill-on-invalid-dep=yes --dependency=afterok:101 {0}/merge.sbatch\n",
            slurm_dir.display()
        )
    );
    assert_eq!(
        std::fs::read_to_string(slurm_dir.join("jobs")).unwrap(),
        "101\n102\n"
    );
    let script = std::fs::read_to_string(slurm_dir.join("shards.sbatch")).unwrap();
    for line in [
        "#SBATCH --partition=short",
        "#SBATCH --time=10:00",
        "#SBATCH --cpus-per-task=2",
    ] {
        assert!(script.lines().any(|l| l == line), "{line} in\n{script}");
    }

    // While a task of the first submission is still queued, no second one.
    let path = fake_slurm(tmp.path(), "101_3\\n");
    let o = slurm(&bundled_study(), 4, &out, &["--submit"], &path);
    let line = assert_refused(&o, "still queued");
    assert!(
        line.contains("job 101 of the previous submission is still queued"),
        "{line}"
    );
    assert_eq!(
        std::fs::read_to_string(tmp.path().join("sbatch.log")).unwrap(),
        log
    );
}

#[test]
fn submit_without_sbatch_fails_with_one_line_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("cluster");
    let empty = tmp.path().join("empty-bin");
    std::fs::create_dir_all(&empty).unwrap();
    let o = slurm(
        &bundled_study(),
        4,
        &out,
        &["--submit"],
        &empty.to_string_lossy(),
    );
    let line = assert_refused(&o, "no sbatch");
    assert!(
        line.starts_with("error: --submit needs Slurm's sbatch, which is not on PATH"),
        "{line}"
    );
    assert!(!out.exists(), "nothing may be written");
}

#[test]
fn bad_requests_are_refused_naming_the_option() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("cluster");
    let p = system_path();
    let study = bundled_study();
    let cases: [(&[&str], usize, &str); 5] = [
        (&[], 0, "--shards expects a whole number N >= 1"),
        (
            &[],
            2601,
            "--shards 2601 is more than the study's 2600 grid points",
        ),
        (&["--time", "1 h"], 4, "--time expects a Slurm time limit"),
        (&["--partition", "a b"], 4, "--partition expects"),
        (&["--cpus-per-task", "0"], 4, "--cpus-per-task expects"),
    ];
    for (extra, shards, expected) in cases {
        let line = assert_refused(&slurm(&study, shards, &out, extra, &p), expected);
        assert!(line.contains(expected), "{line}");
        assert!(!out.exists(), "{expected}: nothing may be written");
    }
    let spaced = tmp.path().join("with space");
    let line = assert_refused(&slurm(&study, 4, &spaced, &[], &p), "space in --out");
    assert!(line.contains("cannot hold spaces"), "{line}");
}

#[test]
fn a_directory_of_another_split_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("cluster");
    assert_success(
        &run(&bundled_study(), &out.join("shard-1"), &["--shard", "1/2"]),
        "1/2",
    );
    let line = assert_refused(
        &slurm(&bundled_study(), 4, &out, &[], &system_path()),
        "split",
    );
    assert!(
        line.contains("shard-1 holds shard 1/2 of \"pareto-quickstart\""),
        "{line}"
    );
    assert!(line.contains("not shard 1/4 of this study"), "{line}");
    assert!(!out.join("slurm").exists());
}
