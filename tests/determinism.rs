//! Results do not depend on the thread count (README "run": byte-identical
//! for any `--threads`), also when the grid sweeps the road: every thread
//! keeps its own cache of the 16 most recent road environments, so a road
//! axis varying fastest makes each thread miss and evict in its own order,
//! and one varying slowest makes long runs of hits with an eviction after
//! the 16th road. Runs with 1, 2, 3 and 5 threads must write the same bytes,
//! and rows of a road-axis grid must equal the row that a run of that one
//! design alone writes (a fresh evaluator, no cache history).

mod common_run;

use common_run::*;
use std::path::Path;

/// The paper's quarter car on the paper's smooth highway (a fitted w = 2.1
/// road: 20 filter states) with Wk, so a road environment is real work.
fn study(name: &str, grid: &str) -> String {
    format!(
        r#"name = "{name}"

[vehicle]
model = "quarter"
sprung_mass = 280.0
unsprung_mass = 28.0
suspension_stiffness = 16000.0
tire_stiffness = 128000.0

[actuator]
motor_constant = 209.6
coil_resistance = 3.0
load_resistance = 35.0

[road]
kind = "power-law"
roughness = 4.8e-7
waviness = 2.1
speed = 30.0

[grid]
{grid}
"#
    )
}

/// Speed and level (`road.roughness`) vary fastest: 5 × 4 = 20 roads in a
/// cycle, more than the cache holds, so every point of a cycle misses.
const ROAD_FASTEST: &str = r#""actuator.load_resistance" = { start = 5.0, stop = 200.0, count = 10, scale = "log" }
"road.speed" = [8.0, 15.0, 22.5, 30.0, 45.0]
"road.roughness" = [1e-7, 4.8e-7, 2e-6, 8e-6]
"#;
const ROAD_FASTEST_ROADS: usize = 20;

/// Waviness varies slowest: 18 roads, each held for 200 points (hits), the
/// 17th and 18th evicting the oldest.
const ROAD_SLOWEST: &str = r#""road.waviness" = { start = 1.6, stop = 2.45, count = 18 }
"actuator.skyhook_gain" = { start = 0.0, stop = 2100.0, count = 8 }
"actuator.load_resistance" = { start = 5.0, stop = 200.0, count = 25, scale = "log" }
"#;
const ROAD_SLOWEST_ROADS: usize = 18;

/// The road cache of `regenopt::response::Evaluator` (roads per thread).
const ROAD_CACHE: usize = 16;

/// Runs `text` with each thread count; asserts identical bytes and
/// returns them.
fn same_bytes_for_any_thread_count(dir: &Path, name: &str, text: &str) -> Vec<u8> {
    let study = write_study(dir, &format!("{name}.toml"), text);
    let mut first: Option<Vec<u8>> = None;
    for threads in ["1", "2", "3", "5"] {
        let out = dir.join(format!("{name}-{threads}"));
        assert_success(&run(&study, &out, &["--threads", threads]), name);
        let bytes = read(&out.join("points.csv"));
        match &first {
            None => first = Some(bytes),
            Some(b) => assert_same_bytes(&bytes, b, &format!("{name}: --threads {threads} vs 1")),
        }
    }
    first.unwrap()
}

/// Header and data lines of a CSV.
fn lines(bytes: &[u8]) -> (String, Vec<String>) {
    let text = String::from_utf8(bytes.to_vec()).expect("UTF-8");
    let mut it = text.lines().map(str::to_string);
    let header = it.next().expect("header");
    (header, it.collect())
}

/// Row `index` of a run must be the single row of a run whose grid is that
/// row's grid values alone (each written back as the same f64).
fn assert_row_equals_single_point_run(dir: &Path, name: &str, bytes: &[u8], index: usize) {
    let (header, rows) = lines(bytes);
    let keys: Vec<&str> = header.split(',').take_while(|h| *h != "stable").collect();
    let values: Vec<f64> = rows[index]
        .split(',')
        .take(keys.len())
        .map(|v| v.parse().expect("grid value"))
        .collect();
    let grid: String = keys
        .iter()
        .zip(&values)
        .map(|(k, v)| format!("\"{k}\" = [{v:?}]\n"))
        .collect();
    let one = format!("{name}-point-{index}");
    let study = write_study(dir, &format!("{one}.toml"), &study(&one, &grid));
    let out = dir.join(&one);
    assert_success(&run(&study, &out, &["--threads", "1"]), &one);
    let (one_header, one_rows) = lines(&read(&out.join("points.csv")));
    assert_eq!(one_header, header);
    assert_eq!(one_rows.len(), 1);
    assert_eq!(
        one_rows[0], rows[index],
        "{name}: row {index} differs from a run of that design alone"
    );
    assert!(one_rows[0].contains(",true,"), "{name}: row {index} stable");
}

#[test]
fn road_axis_varying_fastest_is_thread_count_independent_and_cache_free() {
    const { assert!(ROAD_FASTEST_ROADS > ROAD_CACHE, "the cycle must evict") };
    let tmp = tempfile::tempdir().unwrap();
    let name = "road-fastest";
    let bytes = same_bytes_for_any_thread_count(tmp.path(), name, &study(name, ROAD_FASTEST));
    assert_eq!(data_rows(&bytes), 10 * ROAD_FASTEST_ROADS);
    // The first point, the last road of the first cycle, the first points
    // of the next cycles (their roads were evicted), the last point.
    for index in [0, 19, 20, 37, 121, 199] {
        assert_row_equals_single_point_run(tmp.path(), name, &bytes, index);
    }
}

#[test]
fn road_axis_varying_slowest_is_thread_count_independent_and_cache_free() {
    const { assert!(ROAD_SLOWEST_ROADS > ROAD_CACHE, "the 17th road must evict") };
    let tmp = tempfile::tempdir().unwrap();
    let name = "road-slowest";
    let bytes = same_bytes_for_any_thread_count(tmp.path(), name, &study(name, ROAD_SLOWEST));
    let per_road = 8 * 25;
    assert_eq!(data_rows(&bytes), ROAD_SLOWEST_ROADS * per_road);
    // Within the first road (hits), the first point of the 17th road (the
    // first eviction), a later point of it, the last point.
    for index in [
        0,
        137,
        16 * per_road,
        16 * per_road + 199,
        18 * per_road - 1,
    ] {
        assert_row_equals_single_point_run(tmp.path(), name, &bytes, index);
    }
}
