//! `regenopt` command line: parses arguments, calls the library, reports errors.

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use regenopt::engine::sweep;
use regenopt::output::{points_header, AtomicCsv};
use regenopt::Study;
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "regenopt",
    version,
    about = "Design optimiser for regenerative vehicle suspensions"
)]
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
        /// Output directory (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run {
            study,
            out,
            threads,
            quiet,
        } => run(&study, &out, threads, quiet),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            let _ = writeln!(std::io::stderr(), "error: {msg}");
            ExitCode::from(2)
        }
    }
}

/// Points per committed chunk.
const CHUNK: usize = 8192;

fn run(
    study_path: &PathBuf,
    out: &PathBuf,
    threads: Option<usize>,
    quiet: bool,
) -> Result<(), String> {
    let study = Study::from_file(study_path).map_err(|e| e.to_string())?;
    let points_path = out.join("points.csv");
    if points_path.exists() {
        return Err(format!(
            "{} already exists: remove it or choose another --out",
            points_path.display()
        ));
    }
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| format!("cannot start {threads:?} threads: {e}"))?;
    faer::set_global_parallelism(faer::Par::Seq);

    let total = study.point_count();
    let bar = progress_bar(total as u64, quiet);
    let started = Instant::now();
    let mut csv = AtomicCsv::create(&points_path, &points_header(&study))
        .map_err(|e| format!("cannot write {}: {e}", points_path.display()))?;
    let swept = pool.install(|| {
        sweep(&study, 0..total, CHUNK, |chunk| {
            bar.inc(chunk.len() as u64);
            csv.write_points(chunk)
        })
    });
    let summary = match swept {
        Ok(s) => s,
        Err(e) => {
            csv.abandon();
            return Err(format!("writing {}: {e}", points_path.display()));
        }
    };
    csv.finish()
        .map_err(|e| format!("writing {}: {e}", points_path.display()))?;
    bar.finish_and_clear();
    let secs = started.elapsed().as_secs_f64();
    eprintln!(
        "{}: {} points ({} unstable, {} invalid) in {:.3} s ({:.0} points/s) -> {}",
        study.name,
        summary.points,
        summary.unstable,
        summary.invalid,
        secs,
        summary.points as f64 / secs.max(1e-9),
        points_path.display()
    );
    Ok(())
}

fn progress_bar(total: u64, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
    }
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} points  {per_sec}  ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}
