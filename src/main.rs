//! `regenopt` command line: parses arguments, calls the library, reports
//! errors as one line on stderr with a non-zero exit code.

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use regenopt::pareto::{pareto_command, Sense};
use regenopt::points_file::{points_file, PointsFormat};
use regenopt::run::{merge_with_front, parse_shard, run_study_with, RunSettings};
use regenopt::Study;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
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
    /// Evaluate every grid point of a study and write DIR/points.csv (or DIR/points.parquet).
    Run(RunArgs),
    /// Write the non-dominated rows of any results CSV (and a picture beside them).
    Pareto {
        /// Input CSV (e.g. DIR/points.csv).
        points: PathBuf,
        /// Objective column to minimise (repeat, or separate with commas).
        #[arg(long, value_name = "COL", value_delimiter = ',')]
        min: Vec<String>,
        /// Objective column to maximise (repeat, or separate with commas).
        #[arg(long, value_name = "COL", value_delimiter = ',')]
        max: Vec<String>,
        /// Keep only rows satisfying a constraint, e.g. "tire_load_ratio <= 0.333" (repeatable: all must hold).
        #[arg(long = "where", value_name = "EXPR")]
        where_: Vec<String>,
        /// One front per value of these columns (repeat, or separate with commas).
        #[arg(long, value_name = "COL", value_delimiter = ',')]
        by: Vec<String>,
        /// Output CSV; the picture is written beside it with extension .svg.
        #[arg(long)]
        out: PathBuf,
    },
    /// Draw any view of a results CSV as an SVG (e.g. power_mean vs R per k_a).
    Plot {
        /// Input CSV (e.g. DIR/points.csv or DIR/designs.csv).
        points: PathBuf,
        /// Column on the horizontal axis.
        #[arg(long)]
        x: String,
        /// Column on the vertical axis.
        #[arg(long)]
        y: String,
        /// Shade the markers by this column.
        #[arg(long, value_name = "COL")]
        color: Option<String>,
        /// One line per value of this column.
        #[arg(long, value_name = "COL")]
        by: Option<String>,
        /// Keep only rows satisfying a constraint (repeatable: all must hold).
        #[arg(long = "where", value_name = "EXPR")]
        where_: Vec<String>,
        /// Output SVG file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Write DIR/report.html: the study, summary, warnings, figures and tables of a result directory.
    Report {
        /// A directory written by run, merge or schedule.
        dir: PathBuf,
    },
    /// Per-frequency-band load-resistance schedule from the study's [schedule]: DIR/schedule.csv and .svg.
    Schedule {
        /// Study file (TOML) with a [schedule] section.
        study: PathBuf,
        /// Output directory (created if missing).
        #[arg(long)]
        out: PathBuf,
    },
    /// Measure throughput: design points/s (1 thread and all threads) and Lyapunov solves/s.
    Bench {
        /// Shorter measurements (about 10 s in all instead of about 90 s).
        #[arg(long)]
        quick: bool,
        /// Grid points of the large sweep measurements (the small ones have a fifth of them).
        #[arg(long, default_value_t = 1_000_000)]
        points: usize,
        /// Only the multi-wheel models' rows (half-4dof, full-7dof).
        #[arg(long)]
        wheels: bool,
        /// Also write each multi-wheel case's design point to DIR/<k>.txt
        /// and its rates to DIR/rates.txt, for scripts/multiwheel_vs_scipy.py.
        #[arg(long, value_name = "DIR")]
        export: Option<PathBuf>,
    },
    /// Write (with --submit, submit) a Slurm job array of the study's shards and a merge job after it.
    Slurm(SlurmArgs),
    /// Regenerate the paper's tables and figures and the comparison with it: DIR/README.md, DIR/comparison.csv, SVGs.
    Reproduce {
        /// Output directory (created if missing), e.g. results/paper.
        #[arg(long)]
        out: PathBuf,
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

/// `regenopt slurm` (README "Running on a cluster").
/// `regenopt run`'s arguments.
#[derive(clap::Args)]
struct RunArgs {
    /// Study file (TOML).
    study: PathBuf,
    /// Output directory (created if missing; must not already hold a run unless --resume).
    #[arg(long)]
    out: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Evaluate only shard K of N (1 <= K <= N): a contiguous 1/N slice of the grid.
    #[arg(long, value_name = "K/N", allow_hyphen_values = true)]
    shard: Option<String>,
    /// Finish an interrupted run in DIR.
    #[arg(long)]
    resume: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Refine K well-spread Pareto-front points beyond the grid (needs [objectives]; not with --shard).
    #[arg(long, value_name = "K", default_value_t = 0)]
    refine: usize,
    /// Data file format: csv (points.csv, the default) or parquet (points.parquet). --resume keeps the run's own.
    #[arg(long, value_name = "csv|parquet", value_parser = PointsFormat::parse)]
    format: Option<PointsFormat>,
}

#[derive(clap::Args)]
struct SlurmArgs {
    /// Study file (TOML).
    study: PathBuf,
    /// Number of shards N: array tasks 1..=N, each running shard K/N.
    #[arg(long)]
    shards: usize,
    /// Result directory: DIR/shard-K per task, DIR/points.csv after the merge, scripts in DIR/slurm.
    #[arg(long)]
    out: PathBuf,
    /// Slurm partition (default: the cluster's default).
    #[arg(long)]
    partition: Option<String>,
    /// Time limit per job, in Slurm's format (e.g. 30, 2:00:00, 1-00:00).
    #[arg(long)]
    time: Option<String>,
    /// CPUs (and threads) per array task.
    #[arg(long, default_value_t = 1)]
    cpus_per_task: usize,
    /// Submit with sbatch; re-running submits only the shards not yet complete.
    #[arg(long)]
    submit: bool,
    /// The shards' data file format: csv (default) or parquet (see run --format).
    #[arg(long, value_name = "csv|parquet", value_parser = PointsFormat::parse)]
    format: Option<PointsFormat>,
}

fn main() -> ExitCode {
    let matches = match Cli::command().try_get_matches() {
        Ok(m) => m,
        Err(e) => return usage_error(e),
    };
    let cli = match Cli::from_arg_matches(&matches) {
        Ok(c) => c,
        Err(e) => return usage_error(e),
    };
    let result = match cli.command {
        Command::Run(a) => run(&a),
        Command::Pareto {
            points,
            min,
            max,
            where_,
            by,
            out,
        } => {
            // Objectives in command-line order, whichever flag gave them.
            let sub = matches
                .subcommand_matches("pareto")
                .expect("pareto matches");
            let at = |id: &str| -> Vec<usize> {
                sub.indices_of(id).map(|i| i.collect()).unwrap_or_default()
            };
            let mut objectives: Vec<(usize, String, Sense)> = Vec::new();
            objectives.extend(
                at("min")
                    .into_iter()
                    .zip(min)
                    .map(|(i, c)| (i, c, Sense::Minimize)),
            );
            objectives.extend(
                at("max")
                    .into_iter()
                    .zip(max)
                    .map(|(i, c)| (i, c, Sense::Maximize)),
            );
            objectives.sort_by_key(|o| o.0);
            let objectives: Vec<(String, Sense)> =
                objectives.into_iter().map(|(_, c, s)| (c, s)).collect();
            refuse_overwriting_input(&points, &out).and_then(|()| {
                if by.is_empty() {
                    pareto_command(&points, &objectives, &where_, &out)
                        .map(|summary| eprintln!("{summary}"))
                } else {
                    regenopt::grouped::grouped_pareto_command(
                        &points,
                        &objectives,
                        &where_,
                        &by,
                        &out,
                    )
                    .map(|summary| eprintln!("{summary}"))
                }
            })
        }
        Command::Plot {
            points,
            x,
            y,
            color,
            by,
            where_,
            out,
        } => {
            let req = regenopt::figures::PlotRequest {
                x,
                y,
                color,
                by,
                wheres: where_,
            };
            regenopt::figures::plot_command(&points, &req, &out).map(|line| eprintln!("{line}"))
        }
        Command::Report { dir } => {
            regenopt::report::report_command(&dir).map(|(path, warnings)| {
                for w in &warnings {
                    eprintln!("{w}");
                }
                eprintln!("report -> {}", path.display());
            })
        }
        Command::Schedule { study, out } => schedule(&study, &out),
        Command::Bench {
            quick,
            points,
            wheels,
            export,
        } => bench(quick, points, wheels, export.as_deref()),
        Command::Slurm(a) => {
            use regenopt::cluster::{command::slurm_command, slurm};
            let resources = slurm::Resources {
                partition: a.partition,
                time: a.time,
                cpus_per_task: a.cpus_per_task,
            };
            let (study, shards, out, submit) = (a.study, a.shards, a.out, a.submit);
            slurm_command(&slurm::SlurmRequest {
                study,
                shards,
                out,
                resources,
                submit,
                format: a.format.unwrap_or_default(),
            })
            .map(|note| eprintln!("{note}"))
        }
        Command::Reproduce { out } => regenopt::reproduce::reproduce(&out)
            .map_err(|e| e.to_string())
            .and_then(|paths| {
                let mut stdout = std::io::stdout().lock();
                paths.iter().try_for_each(|p| {
                    writeln!(stdout, "{}", p.display()).or_else(ignore_broken_pipe)
                })
            }),
        Command::Merge { dirs, out } => merge_with_front(&dirs, &out)
            .map(|report| {
                eprintln!(
                    "merged {} shard(s): {} rows -> {}",
                    dirs.len(),
                    report.rows,
                    points_file(&out).display()
                );
                if let Some(front) = report.pareto {
                    eprintln!("{front}");
                }
            })
            .map_err(|e| e.to_string())
            .and_then(|()| print_lines(regenopt::postrun::after_merge(&dirs, &out))),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            let _ = writeln!(std::io::stderr(), "error: {}", one_line(&msg));
            ExitCode::from(2)
        }
    }
}

/// `msg` on one line: control characters (a newline inside a study
/// string, say) escaped as `\n`, `\t`, ...
fn one_line(msg: &str) -> String {
    msg.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// A command-line usage error as one `error:` line and exit code 2;
/// `--help` and `--version` print in full (exit 0).
fn usage_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
        let _ = e.print();
        return ExitCode::SUCCESS;
    }
    if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
        let _ = writeln!(
            std::io::stderr(),
            "error: a subcommand is required: run, pareto, plot, report, schedule, merge or bench (see regenopt --help)"
        );
        return ExitCode::from(2);
    }
    let text = e.render().to_string();
    let words: Vec<&str> = text
        .lines()
        .map(str::trim)
        .take_while(|l| !l.starts_with("Usage:"))
        .filter(|l| !l.is_empty() && !l.starts_with("tip:"))
        .collect();
    let message = words.join(" ");
    let message = message.strip_prefix("error: ").unwrap_or(&message);
    let message = if message.is_empty() {
        "a subcommand is required (run, pareto, schedule, merge, bench)"
    } else {
        message
    };
    let _ = writeln!(
        std::io::stderr(),
        "error: {} (see regenopt --help)",
        one_line(message)
    );
    ExitCode::from(2)
}

/// `pareto` must not write its result (or the picture beside it) over its
/// input.
fn refuse_overwriting_input(points: &Path, out: &Path) -> Result<(), String> {
    let input = std::fs::canonicalize(points).ok();
    for target in [out.to_path_buf(), out.with_extension("svg")] {
        let same = std::fs::canonicalize(&target).ok();
        if input.is_some() && same == input {
            return Err(format!(
                "--out {} would overwrite the input {}: choose another --out",
                out.display(),
                points.display()
            ));
        }
    }
    Ok(())
}

fn run(a: &RunArgs) -> Result<(), String> {
    let (out, threads, quiet) = (a.out.as_path(), a.threads, a.quiet);
    let study = Study::from_file(&a.study).map_err(|e| e.to_string())?;
    let shard = a
        .shard
        .as_deref()
        .map(parse_shard)
        .transpose()?
        .unwrap_or((1, 1));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| format!("cannot start {threads:?} threads: {e}"))?;
    // Parallelism is across design points; faer must not nest its own threads.
    faer::set_global_parallelism(faer::Par::Seq);

    let total = regenopt::engine::shard_range(study.point_count(), shard.0, shard.1).len();
    let bar = progress_bar(total as u64, quiet);
    let started = Instant::now();
    let settings = RunSettings {
        shard,
        resume: a.resume,
        format: a.format,
    };
    let report = pool
        .install(|| run_study_with(&study, out, settings, a.refine, |rows| bar.inc(rows as u64)))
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
    let ill = if s.ill_conditioned > 0 {
        format!(", {} ill-conditioned", s.ill_conditioned)
    } else {
        String::new()
    };
    eprintln!(
        "{}{shard_note}: {} points evaluated{resumed} ({} unstable, {} invalid{ill}) in {:.3} s ({:.0} points/s) -> {}",
        study.name,
        s.points,
        s.unstable,
        s.invalid,
        secs,
        s.points as f64 / secs.max(1e-9),
        points_file(out).display()
    );
    if let Some(front) = &report.pareto {
        eprintln!("{front}");
    }
    print_lines(regenopt::postrun::after_run(
        out,
        Some(&study),
        shard.1 == 1,
    ))
}

/// Prints the lines of a post-run step on stderr.
fn print_lines(lines: Result<Vec<String>, String>) -> Result<(), String> {
    for line in lines? {
        eprintln!("{line}");
    }
    Ok(())
}

fn schedule(study_path: &Path, out: &Path) -> Result<(), String> {
    let study = Study::from_file(study_path).map_err(|e| e.to_string())?;
    faer::set_global_parallelism(faer::Par::Seq);
    let report = regenopt::schedule::run_schedule(&study, out).map_err(|e| e.to_string())?;
    let mut stdout = std::io::stdout().lock();
    write!(stdout, "{}", report.table()).or_else(ignore_broken_pipe)?;
    eprintln!(
        "{}: schedule -> {} and {}",
        study.name,
        report.csv.display(),
        report.svg.display()
    );
    print_lines(regenopt::postrun::after_schedule(out, &report.schedule))
}

/// The multi-wheel rows of `regenopt bench`: the structured route against
/// the dense route on one thread, and sweeps on one thread and the pool;
/// with `export`, each case's design point and the rates for
/// scripts/multiwheel_vs_scipy.py.
fn bench_wheels(
    say: &mut impl FnMut(String) -> Result<(), String>,
    budget: std::time::Duration,
    repeat: usize,
    one: &rayon::ThreadPool,
    export: Option<&Path>,
) -> Result<(), String> {
    use regenopt::bench::{export_system, wheel_cases, wheel_point_rates, wheel_sweep_rates};
    let all = rayon::current_num_threads();
    let sweep_points = (budget.as_secs_f64() * 40_000.0) as usize;
    say(format!("| multi-wheel design point | structured route, 1 thread, points/s | dense route, 1 thread, points/s (baseline) | speed-up | sweep of {sweep_points} points, 1 thread | {all} threads | scaling |"))?;
    say("|---|---:|---:|---:|---:|---:|---:|".into())?;
    let mut rates = String::new();
    if let Some(dir) = export {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    for (k, case) in wheel_cases().iter().enumerate() {
        let (structured, dense) = wheel_point_rates(case, budget);
        let (single, pool) = wheel_sweep_rates(case, sweep_points, repeat, one);
        say(format!(
            "| {} | {structured:.0} | {dense:.0} | {:.1}x | {single:.0} | {pool:.0} | {:.2}x |",
            case.name,
            structured / dense,
            pool / single
        ))?;
        if let Some(dir) = export {
            let file = dir.join(format!("{k}.txt"));
            export_system(case, &file).map_err(|e| format!("{}: {e}", file.display()))?;
            rates.push_str(&format!("{k}\t{}\t{all}\t{pool}\t{single}\n", case.name));
        }
    }
    if let Some(dir) = export {
        let file = dir.join("rates.txt");
        std::fs::write(&file, rates).map_err(|e| format!("{}: {e}", file.display()))?;
    }
    say(String::new())
}

/// Prints the benchmark table (markdown, to paste into an issue).
fn bench(
    quick: bool,
    points: usize,
    wheels_only: bool,
    export: Option<&Path>,
) -> Result<(), String> {
    use regenopt::bench::{cases, lyapunov_rate, single_point_rates, sweep_scaling};
    use std::time::Duration;
    faer::set_global_parallelism(faer::Par::Seq);
    let budget = Duration::from_millis(if quick { 300 } else { 1500 });
    let points = if quick { points.min(200_000) } else { points };
    let all = rayon::current_num_threads();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| e.to_string())?;
    let repeat = if quick { 1 } else { 3 };
    let mut out = std::io::stdout().lock();
    let mut say = |line: String| writeln!(out, "{line}").or_else(ignore_broken_pipe);
    say(format!(
        "regenopt {} bench, {all} threads available
",
        env!("CARGO_PKG_VERSION")
    ))?;
    bench_wheels(&mut say, budget, repeat, &one, export)?;
    if wheels_only {
        return Ok(());
    }
    say("| one design point, 1 thread | kernel points/s | general dense route points/s (baseline) | speed-up |".into())?;
    say("|---|---:|---:|---:|".into())?;
    for case in cases() {
        let (fast, general) = single_point_rates(&case, budget);
        say(format!(
            "| {} | {fast:.0} | {general:.0} | {:.1}x |",
            case.name,
            fast / general
        ))?;
    }
    say(String::new())?;
    // Best of `repeat`, every measurement interleaved with the others, at
    // two sizes: a fixed cost of the parallel path shows as scaling that
    // grows with the size.
    let mut header = None;
    for case in cases() {
        let s = sweep_scaling(&case, points, repeat, &one);
        let (small, large) = s.points;
        if header.is_none() {
            say(format!(
                "| sweep of {large} points (best of {repeat}) | 1 thread points/s | {all} threads points/s | scaling | scaling at {small} points | {all} threads + CSV rows points/s | {all} threads + Parquet rows points/s |"
            ))?;
            say("|---|---:|---:|---:|---:|---:|---:|".into())?;
            header = Some(());
        }
        let (at_small, at_large) = s.scaling();
        say(format!(
            "| {} | {:.0} | {:.0} | {at_large:.2}x | {at_small:.2}x | {:.0} | {:.0} |",
            case.name, s.large.0, s.large.1, s.large_csv, s.large_parquet
        ))?;
    }
    say(String::new())?;
    say(format!(
        "| general Lyapunov solve, 1 thread (best of {repeat}) | default solver µs/solve | path | Bartels–Stewart µs/solve | speed-up |"
    ))?;
    say("|---|---:|---|---:|---:|".into())?;
    for n in [4, 5, 8, 13, 14, 30, 60] {
        use regenopt::covariance::lyapunov::{LyapunovMethod, LyapunovPath};
        let (mut auto, mut reference, mut path) = (0.0f64, 0.0f64, None);
        // Interleaved, so that both see the same machine.
        for _ in 0..repeat {
            let (r, p) = lyapunov_rate(n, LyapunovMethod::Auto, budget / 2);
            (auto, path) = (auto.max(r), p);
            reference =
                reference.max(lyapunov_rate(n, LyapunovMethod::BartelsStewart, budget / 2).0);
        }
        let path = match path {
            Some(LyapunovPath::SignIteration) => "sign iteration",
            _ => "Bartels–Stewart",
        };
        say(format!(
            "| n = {n} | {:.2} | {path} | {:.2} | {:.2}x |",
            1e6 / auto,
            1e6 / reference,
            auto / reference
        ))?;
    }
    say(String::new())?;
    say(format!(
        "| Pareto front of 10^6 random 3-objective points, 1 thread | front points | s (best of {repeat}) |"
    ))?;
    say("|---|---:|---:|".into())?;
    for (name, case) in [
        ("uniform cube", regenopt::pareto::BenchCase::Cube),
        ("near simplex", regenopt::pareto::BenchCase::Simplex),
    ] {
        let (front, secs) = regenopt::pareto::bench_front(case, 1_000_000, repeat);
        say(format!("| {name} | {front} | {secs:.3} |"))?;
    }
    say(
        "(moocore's is_nondominated: run scripts/pareto_vs_moocore.py for a same-run comparison)"
            .into(),
    )?;
    Ok(())
}

/// `| head` closes stdout early: that is a normal end, not an error.
fn ignore_broken_pipe(e: std::io::Error) -> Result<(), String> {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        std::process::exit(0)
    }
    Err(e.to_string())
}

fn progress_bar(total: u64, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
    }
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40} {human_pos}/{human_len} points  {per_sec}  ETA {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}
