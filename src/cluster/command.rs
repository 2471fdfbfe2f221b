//! `regenopt slurm`: checks the request and the study, reads which shards
//! are complete, writes the batch scripts and, with `--submit`, submits the
//! shards still to run and the merge after them. Re-running it after a
//! failed task therefore reruns only the missing or unfinished shards.

use super::shards::{cluster_progress, ClusterProgress};
use super::slurm::{
    array_indices, find_on_path, merge_sbatch_args, merge_script, parse_job_id, shards_sbatch_args,
    shards_script, submit_script, ArrayJob, SlurmRequest,
};
use crate::output::write_atomic;
use crate::pareto::Selection;
use crate::study::Study;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `regenopt slurm`; returns the line to show the user.
pub fn slurm_command(req: &SlurmRequest) -> Result<String, String> {
    let sbatch = match req.submit {
        true => Some(find_sbatch()?),
        false => None,
    };
    check_resources(req)?;
    let study = Study::from_file(&req.study).map_err(|e| e.to_string())?;
    Selection::from_study(&study).map_err(|e| e.to_string())?;
    if req.shards > study.point_count() {
        return Err(format!(
            "--shards {} is more than the study's {} grid points",
            req.shards,
            study.point_count()
        ));
    }
    let job = array_job(req, &study)?;
    let progress = cluster_progress(&study, &job.out, req.shards)?;
    if progress.merged {
        return Ok(format!(
            "{} already holds the merged result of the {} shards: nothing to do",
            job.out.join(job.format.file_name()).display(),
            req.shards
        ));
    }
    if let Some(sbatch) = &sbatch {
        refuse_if_still_queued(sbatch, &job)?;
    }
    let pending = progress.pending();
    write_scripts(&job, &pending)?;
    match sbatch {
        None => Ok(written_note(&job, &progress)),
        Some(sbatch) => submit(&sbatch, &job, &progress),
    }
}

fn find_sbatch() -> Result<PathBuf, String> {
    find_on_path("sbatch", std::env::var_os("PATH").as_deref()).ok_or_else(|| {
        "--submit needs Slurm's sbatch, which is not on PATH: run this on a Slurm login node, or drop --submit to only write the scripts".to_string()
    })
}

fn check_resources(req: &SlurmRequest) -> Result<(), String> {
    let r = &req.resources;
    if req.shards == 0 {
        return Err("--shards expects a whole number N >= 1, got 0".into());
    }
    if r.cpus_per_task == 0 {
        return Err("--cpus-per-task expects a whole number >= 1, got 0".into());
    }
    let word =
        |text: &str, allowed: &dyn Fn(char) -> bool| !text.is_empty() && text.chars().all(allowed);
    if let Some(p) = &r.partition {
        if !word(p, &|c| c.is_ascii_alphanumeric() || "_-.,".contains(c)) {
            return Err(format!(
                "--partition expects Slurm partition names (letters, digits, '_', '-', '.', separated by ','), got \"{p}\""
            ));
        }
    }
    if let Some(t) = &r.time {
        if !word(t, &|c| c.is_ascii_digit() || c == ':' || c == '-') {
            return Err(format!(
                "--time expects a Slurm time limit (MM, HH:MM:SS, D-HH:MM, ...), got \"{t}\""
            ));
        }
    }
    Ok(())
}

/// The job spec with absolute paths: the scripts run elsewhere, in
/// another working directory.
fn array_job(req: &SlurmRequest, study: &Study) -> Result<ArrayJob, String> {
    let program = std::env::current_exe()
        .map_err(|e| format!("cannot tell where the regenopt binary is: {e}"))?;
    let study_path = req
        .study
        .canonicalize()
        .map_err(|e| format!("{}: {e}", req.study.display()))?;
    let out = match req.out.canonicalize() {
        Ok(out) => out,
        Err(_) => std::path::absolute(&req.out).map_err(|e| format!("--out: {e}"))?,
    };
    let text = out.to_string_lossy();
    if text
        .chars()
        .any(|c| c.is_whitespace() || c.is_control() || "%\"'\\".contains(c))
    {
        return Err(format!(
            "--out {text}: Slurm's log paths (#SBATCH --output) cannot hold spaces, quotes, '\\' or '%': choose another directory"
        ));
    }
    Ok(ArrayJob {
        name: study.name.clone(),
        program,
        study: study_path,
        out,
        shards: req.shards,
        resources: req.resources.clone(),
        format: req.format,
    })
}

fn write_scripts(job: &ArrayJob, pending: &[usize]) -> Result<(), String> {
    let logs = job.log_dir();
    std::fs::create_dir_all(&logs).map_err(|e| format!("{}: {e}", logs.display()))?;
    let files = [
        (job.shards_script(), shards_script(job, pending)),
        (job.merge_script(), merge_script(job)),
        (job.submit_script(), submit_script(job, !pending.is_empty())),
    ];
    for (path, text) in files {
        write_atomic(&path, text.as_bytes()).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(())
}

/// "shards 2,4 of 8; 6 already complete".
fn shards_phrase(job: &ArrayJob, progress: &ClusterProgress) -> String {
    let pending = progress.pending();
    let done = job.shards - pending.len();
    let already = match done {
        0 => String::new(),
        _ => format!("; {done} already complete"),
    };
    format!(
        "shards {} of {}{already}",
        array_indices(&pending),
        job.shards
    )
}

fn written_note(job: &ArrayJob, progress: &ClusterProgress) -> String {
    let what = match progress.pending().is_empty() {
        true => format!("all {} shards are complete; wrote", job.shards),
        false => format!(
            "wrote {} ({}) and",
            job.shards_script().display(),
            shards_phrase(job, progress)
        ),
    };
    format!(
        "{what} {}; submit with: bash {}",
        job.merge_script().display(),
        job.submit_script().display()
    )
}

fn submit(sbatch: &Path, job: &ArrayJob, progress: &ClusterProgress) -> Result<String, String> {
    let pending = progress.pending();
    let array = match pending.is_empty() {
        true => None,
        false => Some(sbatch_job(
            sbatch,
            &shards_sbatch_args(job),
            &job.shards_script(),
        )?),
    };
    let merge = sbatch_job(sbatch, &merge_sbatch_args(job, array.as_deref()), &job.merge_script())
        .map_err(|e| match &array {
            Some(id) => format!(
                "{e} (array job {id} was submitted: submit the merge with sbatch --kill-on-invalid-dep=yes --dependency=afterok:{id} {})",
                job.merge_script().display()
            ),
            None => e,
        })?;
    let jobs = job.script_dir().join("jobs");
    let ids = array.iter().chain([&merge]).cloned().collect::<Vec<_>>();
    write_atomic(&jobs, format!("{}\n", ids.join("\n")).as_bytes())
        .map_err(|e| format!("{}: {e}", jobs.display()))?;
    let result = job.out.join(job.format.file_name());
    Ok(match array {
        Some(id) => format!(
            "submitted array job {id} ({}) and merge job {merge} (runs when every task has succeeded) -> {}; logs in {}",
            shards_phrase(job, progress),
            result.display(),
            job.log_dir().display()
        ),
        None => format!(
            "all {} shards are complete; submitted merge job {merge} -> {}",
            job.shards,
            result.display()
        ),
    })
}

/// Submits `script` with `args`; returns the job id.
fn sbatch_job(sbatch: &Path, args: &[String], script: &Path) -> Result<String, String> {
    let out = Command::new(sbatch)
        .args(args)
        .output()
        .map_err(|e| format!("cannot run {}: {e}", sbatch.display()))?;
    if !out.status.success() {
        let stderr = String::from_utf8_lossy(&out.stderr);
        let reason = stderr.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
        return Err(format!(
            "sbatch refused {} ({}): {}",
            script.display(),
            out.status,
            reason.trim()
        ));
    }
    parse_job_id(&String::from_utf8_lossy(&out.stdout))
}

/// Two submissions running one shard at once would write the same files:
/// the jobs of the previous submission (`OUT/slurm/jobs`) must have left
/// the queue first.
fn refuse_if_still_queued(sbatch: &Path, job: &ArrayJob) -> Result<(), String> {
    let Ok(text) = std::fs::read_to_string(job.script_dir().join("jobs")) else {
        return Ok(());
    };
    let squeue = sbatch.with_file_name("squeue");
    for id in text.split_whitespace() {
        let out = Command::new(&squeue)
            .args(["--noheader", "--format=%i", "--jobs", id])
            .output();
        // An id Slurm no longer knows makes squeue fail: that job is over.
        let queued =
            matches!(&out, Ok(o) if o.status.success() && !o.stdout.trim_ascii().is_empty());
        if queued {
            return Err(format!(
                "job {id} of the previous submission is still queued or running (squeue --jobs {id}): wait for it to end, or scancel {id}, then run this again"
            ));
        }
    }
    Ok(())
}
