//! A fixed-work sweep with its rows formatted in memory, for counting the
//! instructions of the CSV and Parquet sinks under callgrind (docs/
//! performance.md, "A whole `run`"); not a criterion benchmark, and `cargo
//! bench` runs it once with a small N.
//!
//! Usage: `sink_loop FORMAT N` (FORMAT `none`, `csv` or `parquet`; N grid
//! points of `regenopt bench`'s white-road grid, default 20 000). The
//! sink's instructions per row are the difference between a FORMAT and
//! `none`, over the points, e.g.
//! `valgrind --tool=callgrind --callgrind-out-file=/dev/null sink_loop parquet 300000`.
use regenopt::bench::{cases, grid_study, sweep_rate};
use regenopt::points_file::PointsFormat;

fn main() {
    // As `regenopt run` and `bench` do: no threads inside a design point.
    faer::set_global_parallelism(faer::Par::Seq);
    // `cargo bench` passes `--bench`; positional arguments are ours.
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let rows = match args.first().map(String::as_str) {
        Some("none") => None,
        Some("csv") => Some(PointsFormat::Csv),
        _ => Some(PointsFormat::Parquet),
    };
    let n = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(20_000);
    let study = grid_study(&cases()[0], n);
    let rate = sweep_rate(&study, rows);
    println!("{} points, {rate:.0} points/s", study.point_count());
}
