//! Slurm batch scripts for a study split into N shards (see [`super::shards`]
//! for the directory layout):
//!
//! - `OUT/slurm/shards.sbatch`: a job array (`--array=1-N`, or only the
//!   shards still to run); task K runs `regenopt run STUDY --out
//!   OUT/shard-K --shard K/N`, with `--resume` once the shard has a
//!   manifest, so a rerun task continues where the killed one stopped.
//! - `OUT/slurm/merge.sbatch`: `regenopt merge OUT/shard-1 … --out OUT`,
//!   submitted with `--dependency=afterok:<array job id>`.
//! - `OUT/slurm/submit.sh`: both `sbatch` calls, for submitting by hand.
//!
//! Logs go to `OUT/slurm/logs/shard-<task>.<array job>.log` and
//! `merge.<job>.log`.

use crate::points_file::PointsFormat;
use std::ffi::OsStr;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What `regenopt slurm` was asked for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SlurmRequest {
    pub study: PathBuf,
    /// Number of shards N (array tasks 1..=N).
    pub shards: usize,
    pub out: PathBuf,
    pub resources: Resources,
    /// Submit with `sbatch` (otherwise only write the scripts).
    pub submit: bool,
    /// The shards' data file format (`run --format`).
    pub format: PointsFormat,
}

/// What every job asks Slurm for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Resources {
    /// `--partition` (Slurm's default partition if `None`).
    pub partition: Option<String>,
    /// `--time`, Slurm's time-limit text (`MM`, `HH:MM:SS`, `D-HH:MM`, …).
    pub time: Option<String>,
    /// CPUs per array task; the shard runs with that many threads.
    pub cpus_per_task: usize,
}

/// A typed job spec: everything the scripts say, with absolute paths.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ArrayJob {
    /// Study name (for the job names).
    pub name: String,
    /// The `regenopt` binary the tasks run.
    pub program: PathBuf,
    pub study: PathBuf,
    pub out: PathBuf,
    pub shards: usize,
    pub resources: Resources,
    /// The shards' data file format.
    pub format: PointsFormat,
}

impl ArrayJob {
    /// `OUT/slurm`, where the scripts are written.
    pub fn script_dir(&self) -> PathBuf {
        self.out.join("slurm")
    }
    pub fn log_dir(&self) -> PathBuf {
        self.script_dir().join("logs")
    }
    pub fn shards_script(&self) -> PathBuf {
        self.script_dir().join("shards.sbatch")
    }
    pub fn merge_script(&self) -> PathBuf {
        self.script_dir().join("merge.sbatch")
    }
    pub fn submit_script(&self) -> PathBuf {
        self.script_dir().join("submit.sh")
    }
    fn job_name(&self) -> String {
        let safe: String = self
            .name
            .chars()
            .map(|c| match c {
                'a'..='z' | 'A'..='Z' | '0'..='9' | '_' | '-' | '.' => c,
                _ => '_',
            })
            .collect();
        format!("regenopt-{safe}")
    }
}

/// Slurm's array index list for `shards` (increasing): runs of consecutive
/// indices as `a-b`, e.g. `[1, 3, 4, 5]` → `1,3-5`.
pub fn array_indices(shards: &[usize]) -> String {
    let mut text = String::new();
    let mut i = 0;
    while i < shards.len() {
        let mut j = i;
        while j + 1 < shards.len() && shards[j + 1] == shards[j] + 1 {
            j += 1;
        }
        if !text.is_empty() {
            text.push(',');
        }
        match j > i {
            true => write!(text, "{}-{}", shards[i], shards[j]),
            false => write!(text, "{}", shards[i]),
        }
        .expect("write to String");
        i = j + 1;
    }
    text
}

/// `text` as one word of a POSIX shell (single-quoted).
pub fn shell_word(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

fn path_word(path: &Path) -> String {
    shell_word(&path.to_string_lossy())
}

/// `#SBATCH` lines shared by both scripts.
fn directives(job: &ArrayJob, name: &str, log: &str) -> String {
    let r = &job.resources;
    let mut text = format!(
        "#SBATCH --job-name={name}\n#SBATCH --cpus-per-task={}\n#SBATCH --output={}/{log}\n",
        r.cpus_per_task,
        job.log_dir().display()
    );
    if let Some(p) = &r.partition {
        writeln!(text, "#SBATCH --partition={p}").expect("write to String");
    }
    if let Some(t) = &r.time {
        writeln!(text, "#SBATCH --time={t}").expect("write to String");
    }
    text
}

/// The job-array script for the shards `pending` (1-based, increasing).
pub fn shards_script(job: &ArrayJob, pending: &[usize]) -> String {
    format!(
        "#!/bin/bash
# Written by `regenopt slurm`: shards of study {name:?} ({n} in all). Task K
# runs shard K/{n} into OUT/shard-K; a shard that has a run.toml resumes.
#SBATCH --array={indices}
{directives}set -euo pipefail
shard=\"$SLURM_ARRAY_TASK_ID\"
dir={out}/shard-\"$shard\"
resume=
if [ -e \"$dir/run.toml\" ]; then resume=--resume; fi
exec {program} run {study} --out \"$dir\" --shard \"$shard/{n}\" --threads {threads} --quiet{format} $resume
",
        name = job.name,
        n = job.shards,
        indices = array_indices(pending),
        directives = directives(job, &job.job_name(), "shard-%a.%A.log"),
        out = path_word(&job.out),
        program = path_word(&job.program),
        study = path_word(&job.study),
        threads = job.resources.cpus_per_task,
        format = match job.format {
            PointsFormat::Csv => "",
            PointsFormat::Parquet => " --format parquet",
        },
    )
}

/// The merge job's script: every shard directory into OUT.
pub fn merge_script(job: &ArrayJob) -> String {
    let resources = Resources {
        cpus_per_task: 1,
        ..job.resources.clone()
    };
    let one_cpu = ArrayJob {
        resources,
        ..job.clone()
    };
    format!(
        "#!/bin/bash
# Written by `regenopt slurm`: merges the {n} shards of study {name:?} into
# OUT/points.csv (and the Pareto front if the study has [objectives]).
{directives}set -euo pipefail
out={out}
shards=()
for ((k = 1; k <= {n}; k++)); do shards+=(\"$out/shard-$k\"); done
exec {program} merge \"${{shards[@]}}\" --out \"$out\"
",
        name = job.name,
        n = job.shards,
        directives = directives(
            &one_cpu,
            &format!("{}-merge", job.job_name()),
            "merge.%j.log"
        ),
        out = path_word(&job.out),
        program = path_word(&job.program),
    )
}

/// `sbatch` arguments that submit the shard array.
pub fn shards_sbatch_args(job: &ArrayJob) -> Vec<String> {
    vec![
        "--parsable".into(),
        job.shards_script().to_string_lossy().into_owned(),
    ]
}

/// `sbatch` arguments that submit the merge job, after the array job
/// `after` has succeeded in every task (or at once if `None`). A failed
/// task cancels the merge instead of leaving it pending for ever.
pub fn merge_sbatch_args(job: &ArrayJob, after: Option<&str>) -> Vec<String> {
    let mut args = vec!["--parsable".to_string()];
    if let Some(id) = after {
        args.push("--kill-on-invalid-dep=yes".into());
        args.push(format!("--dependency=afterok:{id}"));
    }
    args.push(job.merge_script().to_string_lossy().into_owned());
    args
}

/// The script that submits by hand what `--submit` would: the array (if
/// `with_array`), then the merge after it (the same arguments as
/// [`shards_sbatch_args`] and [`merge_sbatch_args`]).
pub fn submit_script(job: &ArrayJob, with_array: bool) -> String {
    let head = "#!/bin/bash\n# Written by `regenopt slurm`: submits the shards still to run, then the merge.\nset -euo pipefail\n";
    let merge = path_word(&job.merge_script());
    let body = if with_array {
        format!(
            "array=$(sbatch --parsable {shards})
array=\"${{array%%;*}}\"
merge=$(sbatch --parsable --kill-on-invalid-dep=yes --dependency=afterok:\"$array\" {merge})
echo \"submitted array job $array and merge job ${{merge%%;*}}\"
",
            shards = path_word(&job.shards_script())
        )
    } else {
        format!(
            "merge=$(sbatch --parsable {merge})
echo \"submitted merge job ${{merge%%;*}}\"
"
        )
    };
    format!("{head}{body}")
}

/// The job id in `sbatch --parsable` output (`ID` or `ID;CLUSTER`).
pub fn parse_job_id(stdout: &str) -> Result<String, String> {
    let line = stdout.lines().next().unwrap_or("").trim();
    let id = line.split(';').next().unwrap_or("");
    if id.is_empty() || !id.bytes().all(|b| b.is_ascii_digit()) {
        return Err(format!(
            "sbatch --parsable printed \"{line}\", not a job id"
        ));
    }
    Ok(id.to_string())
}

/// The first executable file called `program` in the directories of
/// `path` (a `PATH` value).
pub fn find_on_path(program: &str, path: Option<&OsStr>) -> Option<PathBuf> {
    use std::os::unix::fs::PermissionsExt;
    std::env::split_paths(path?)
        .map(|d| d.join(program))
        .find(|p| {
            p.metadata()
                .map(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
                .unwrap_or(false)
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A job whose paths need quoting (an apostrophe in the study's file
    /// name) and whose study name is not a valid job name.
    fn job() -> ArrayJob {
        ArrayJob {
            name: "pareto quick".into(),
            program: "/opt/regenopt/bin/regenopt".into(),
            study: "/home/u/studies/it's.toml".into(),
            out: "/scratch/u/run".into(),
            shards: 4,
            resources: Resources {
                partition: Some("short".into()),
                time: Some("0:30:00".into()),
                cpus_per_task: 2,
            },
            format: PointsFormat::Csv,
        }
    }

    #[test]
    fn array_script_is_what_sbatch_expects() {
        let expected = r#"#!/bin/bash
# Written by `regenopt slurm`: shards of study "pareto quick" (4 in all). Task K
# runs shard K/4 into OUT/shard-K; a shard that has a run.toml resumes.
#SBATCH --array=1-4
#SBATCH --job-name=regenopt-pareto_quick
#SBATCH --cpus-per-task=2
#SBATCH --output=/scratch/u/run/slurm/logs/shard-%a.%A.log
#SBATCH --partition=short
#SBATCH --time=0:30:00
set -euo pipefail
shard="$SLURM_ARRAY_TASK_ID"
dir='/scratch/u/run'/shard-"$shard"
resume=
if [ -e "$dir/run.toml" ]; then resume=--resume; fi
exec '/opt/regenopt/bin/regenopt' run '/home/u/studies/it'\''s.toml' --out "$dir" --shard "$shard/4" --threads 2 --quiet $resume
"#;
        assert_eq!(shards_script(&job(), &[1, 2, 3, 4]), expected);
    }

    #[test]
    fn resubmission_lists_only_the_pending_tasks() {
        let text = shards_script(&job(), &[2, 4]);
        assert!(text.contains("\n#SBATCH --array=2,4\n"), "{text}");
        assert!(!text.contains("--array=1-4"));
    }

    #[test]
    fn no_partition_or_time_lines_unless_asked() {
        let mut j = job();
        j.resources = Resources {
            partition: None,
            time: None,
            cpus_per_task: 1,
        };
        let text = shards_script(&j, &[1, 2, 3, 4]);
        assert!(
            !text.contains("--partition") && !text.contains("--time"),
            "{text}"
        );
        assert!(text.contains("#SBATCH --cpus-per-task=1\n"));
        assert!(text.contains(" --threads 1 "));
    }

    #[test]
    fn a_study_name_cannot_end_the_directive_block() {
        // sbatch reads #SBATCH lines only up to the first command line.
        let mut j = job();
        j.name = "two\nlines".into();
        let text = shards_script(&j, &[1]);
        let before_set = text.split("set -euo pipefail").next().unwrap();
        assert!(
            before_set.lines().all(|l| l.starts_with('#')),
            "{before_set}"
        );
    }

    #[test]
    fn merge_script_merges_every_shard_on_one_cpu() {
        let expected = r#"#!/bin/bash
# Written by `regenopt slurm`: merges the 4 shards of study "pareto quick" into
# OUT/points.csv (and the Pareto front if the study has [objectives]).
#SBATCH --job-name=regenopt-pareto_quick-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=/scratch/u/run/slurm/logs/merge.%j.log
#SBATCH --partition=short
#SBATCH --time=0:30:00
set -euo pipefail
out='/scratch/u/run'
shards=()
for ((k = 1; k <= 4; k++)); do shards+=("$out/shard-$k"); done
exec '/opt/regenopt/bin/regenopt' merge "${shards[@]}" --out "$out"
"#;
        assert_eq!(merge_script(&job()), expected);
    }

    #[test]
    fn merge_waits_for_every_task_of_the_array() {
        assert_eq!(
            merge_sbatch_args(&job(), Some("4711")),
            [
                "--parsable",
                "--kill-on-invalid-dep=yes",
                "--dependency=afterok:4711",
                "/scratch/u/run/slurm/merge.sbatch"
            ]
        );
        assert_eq!(
            merge_sbatch_args(&job(), None),
            ["--parsable", "/scratch/u/run/slurm/merge.sbatch"]
        );
        assert_eq!(
            shards_sbatch_args(&job()),
            ["--parsable", "/scratch/u/run/slurm/shards.sbatch"]
        );
    }

    #[test]
    fn submit_script_chains_the_merge_on_the_array_id() {
        let expected = r#"#!/bin/bash
# Written by `regenopt slurm`: submits the shards still to run, then the merge.
set -euo pipefail
array=$(sbatch --parsable '/scratch/u/run/slurm/shards.sbatch')
array="${array%%;*}"
merge=$(sbatch --parsable --kill-on-invalid-dep=yes --dependency=afterok:"$array" '/scratch/u/run/slurm/merge.sbatch')
echo "submitted array job $array and merge job ${merge%%;*}"
"#;
        assert_eq!(submit_script(&job(), true), expected);
        let merge_only = submit_script(&job(), false);
        assert!(!merge_only.contains("shards.sbatch") && !merge_only.contains("afterok"));
        assert!(
            merge_only.contains("merge=$(sbatch --parsable '/scratch/u/run/slurm/merge.sbatch')")
        );
    }

    #[test]
    fn array_indices_join_runs_of_consecutive_shards() {
        assert_eq!(array_indices(&[1, 2, 3, 4]), "1-4");
        assert_eq!(array_indices(&[3]), "3");
        assert_eq!(array_indices(&[1, 3, 4, 5, 7]), "1,3-5,7");
        assert_eq!(array_indices(&[2, 4, 6]), "2,4,6");
        assert_eq!(array_indices(&[]), "");
    }

    #[test]
    fn job_id_from_parsable_output() {
        assert_eq!(parse_job_id("4711\n").unwrap(), "4711");
        assert_eq!(parse_job_id("4711;cluster-a\n").unwrap(), "4711");
        assert!(parse_job_id("").is_err());
        assert!(parse_job_id("Submitted batch job 4711\n").is_err());
    }

    #[test]
    fn shell_words_survive_a_real_shell() {
        for text in ["plain", "it's", "a b", "$HOME", "'", "back\\slash", "\"q\""] {
            let out = std::process::Command::new("sh")
                .arg("-c")
                .arg(format!("printf %s {}", shell_word(text)))
                .output()
                .unwrap();
            assert_eq!(String::from_utf8(out.stdout).unwrap(), text);
        }
    }

    #[test]
    fn find_on_path_takes_the_first_executable() {
        use std::os::unix::fs::PermissionsExt;
        let tmp = tempfile::tempdir().unwrap();
        let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
        std::fs::create_dir_all(&a).unwrap();
        std::fs::create_dir_all(&b).unwrap();
        std::fs::write(a.join("sbatch"), "not executable").unwrap();
        std::fs::write(b.join("sbatch"), "#!/bin/sh\n").unwrap();
        std::fs::set_permissions(b.join("sbatch"), std::fs::Permissions::from_mode(0o755)).unwrap();
        let path = std::env::join_paths([&a, &b]).unwrap();
        assert_eq!(find_on_path("sbatch", Some(&path)), Some(b.join("sbatch")));
        let only_a = std::env::join_paths([&a]).unwrap();
        assert_eq!(find_on_path("sbatch", Some(&only_a)), None);
        assert_eq!(find_on_path("sbatch", None), None);
    }
}
