//! `regenopt` command line: parses arguments, calls the library, reports
//! errors as one line on stderr with a non-zero exit code.

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use regenopt::run::{merge, parse_shard, run_study, RunSettings};
use regenopt::Study;
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Parser)]
#[command(name = "regenopt", version, about = "Design optimiser for regenerative vehicle suspensions")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate every grid point of a study and write DIR/points.csv.
    Run {
        /// Study file (TOML).
        study: PathBuf,
        /// Output directory (created if missing; must not already hold a run unless --resume).
        #[arg(long)]
        out: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Evaluate only shard K of N (1 <= K <= N): a contiguous 1/N slice of the grid.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// Finish an interrupted run in DIR.
        #[arg(long)]
        resume: bool,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Combine the complete shard directories of one study into one result.
    Merge {
        /// Shard run directories (any order).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run {
            study,
            out,
            threads,
            shard,
            resume,
            quiet,
        } => run(&study, &out, threads, shard.as_deref(), resume, quiet),
        Command::Merge { dirs, out } => merge(&dirs, &out)
            .map(|rows| eprintln!("merged {} shard(s): {rows} rows -> {}", dirs.len(), out.join("points.csv").display()))
            .map_err(|e| e.to_string()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            let _ = writeln!(std::io::stderr(), "error: {msg}");
            ExitCode::from(2)
        }
    }
}

fn run(
    study_path: &PathBuf,
    out: &PathBuf,
    threads: Option<usize>,
    shard: Option<&str>,
    resume: bool,
    quiet: bool,
) -> Result<(), String> {
    let study = Study::from_file(study_path).map_err(|e| e.to_string())?;
    let shard = shard.map(parse_shard).transpose()?.unwrap_or((1, 1));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| format!("cannot start {threads:?} threads: {e}"))?;
    // Parallelism is across design points; faer must not nest its own threads.
    faer::set_global_parallelism(faer::Par::Seq);

    let total = regenopt::engine::shard_range(study.point_count(), shard.0, shard.1).len();
    let bar = progress_bar(total as u64, quiet);
    let started = Instant::now();
    let settings = RunSettings { shard, resume };
    let report = pool
        .install(|| run_study(&study, out, settings, |rows| bar.inc(rows as u64)))
        .map_err(|e| e.to_string())?;
    bar.finish_and_clear();
    let secs = started.elapsed().as_secs_f64();
    let s = report.summary;
    let resumed = if report.resumed_rows > 0 {
        format!(", {} resumed", report.resumed_rows)
    } else {
        String::new()
    };
    let shard_note = if shard.1 > 1 {
        format!(" shard {}/{}", shard.0, shard.1)
    } else {
        String::new()
    };
    eprintln!(
        "{}{shard_note}: {} points evaluated{resumed} ({} unstable, {} invalid) in {:.3} s ({:.0} points/s) -> {}",
        study.name,
        s.points,
        s.unstable,
        s.invalid,
        secs,
        s.points as f64 / secs.max(1e-9),
        out.join("points.csv").display()
    );
    Ok(())
}

fn progress_bar(total: u64, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
    }
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {human_pos}/{human_len} points  {per_sec}  ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}
