//! Operating conditions (issue 13 item 1): `designs.csv` against
//! aggregates computed here from `points.csv` with the documented weights
//! (rows matched by their design values, not by the library's index
//! arithmetic), fronts over designs against a brute-force filter, shards
//! and merge byte-identical to a single run, `pareto --by` against
//! brute-force fronts of each group, and `[conditions]` errors.

mod common_run;

use common_run::*;
use std::path::Path;
use std::process::Command;

/// A CSV file as header and rows of cells.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    (header, rows)
}

fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

/// Condition axes interleaved with design axes: speed slowest, level
/// between the two design axes.
const GRID: &str = r#""road.speed" = [20.0, 35.0]
"actuator.motor_constant" = [150.0, 250.0]
"road.gq_n0" = [64e-6, 256e-6, 1024e-6]
"actuator.load_resistance" = { start = 5.0, stop = 200.0, count = 6, scale = "log" }"#;

const CONDITIONS: &str = r#"
[conditions]
axes = ["road.gq_n0", "road.speed"]
weights = { "road.speed" = [0.3, 0.7], "road.gq_n0" = [1.0, 2.0, 1.0] }
"#;

const OBJECTIVES: &str = r#"
[objectives]
tire_load_ratio_max = "minimize"
power_mean_mean = "maximize"
travel_rms_mean = "minimize"

[constraints]
holding = "tire_load_ratio_max <= 0.6"
"#;

fn study(extra: &str) -> String {
    let base = study_text("cond", 280.0, GRID).replace("class = \"C\"", "gq_n0 = 256e-6");
    format!("{base}{CONDITIONS}{extra}")
}

#[test]
fn designs_are_duty_weighted_means_and_maxima_in_design_grid_order() {
    let tmp = tempfile::tempdir().unwrap();
    let path = write_study(tmp.path(), "s.toml", &study(""));
    let out = tmp.path().join("out");
    assert_success(&run(&path, &out, &[]), "run");
    let (ph, prows) = read_csv(&out.join("points.csv"));
    let (dh, drows) = read_csv(&out.join("designs.csv"));
    // Header: design axes, stable, <out>_mean, <out>_max for every output.
    let outputs: Vec<&String> = ph[col(&ph, "status") + 1..].iter().collect();
    let mut expected = vec![
        "actuator.motor_constant".to_string(),
        "actuator.load_resistance".into(),
        "stable".into(),
    ];
    for o in &outputs {
        expected.push(format!("{o}_mean"));
        expected.push(format!("{o}_max"));
    }
    assert_eq!(dh, expected);
    // Design rows in grid order of the design axes (k_a slowest).
    let (ka, r) = (
        col(&ph, "actuator.motor_constant"),
        col(&ph, "actuator.load_resistance"),
    );
    let mut designs: Vec<(String, String)> = Vec::new();
    for k in ["150.0", "250.0"] {
        for row in &prows {
            if row[ka] == k && !designs.iter().any(|d| d.0 == row[ka] && d.1 == row[r]) {
                designs.push((row[ka].clone(), row[r].clone()));
            }
        }
    }
    assert_eq!(designs.len(), 12);
    assert_eq!(drows.len(), 12);
    let w_speed = |s: &str| match s {
        "20.0" => 0.3,
        "35.0" => 0.7,
        _ => panic!("{s}"),
    };
    let w_level = |g: &str| {
        let x: f64 = g.parse().unwrap();
        if x == 64e-6 || x == 1024e-6 {
            0.25
        } else if x == 256e-6 {
            0.5
        } else {
            panic!("{g}")
        }
    };
    let (sp, gq) = (col(&ph, "road.speed"), col(&ph, "road.gq_n0"));
    for (d, drow) in designs.iter().zip(&drows) {
        assert_eq!((&drow[0], &drow[1]), (&d.0, &d.1), "design order");
        let rows: Vec<&Vec<String>> = prows
            .iter()
            .filter(|p| p[ka] == d.0 && p[r] == d.1)
            .collect();
        assert_eq!(rows.len(), 6, "every condition of {d:?}");
        let all_stable = rows.iter().all(|p| p[col(&ph, "stable")] == "true");
        assert_eq!(drow[2], all_stable.to_string());
        for o in &outputs {
            let c = col(&ph, o);
            if rows.iter().any(|p| p[c].is_empty()) {
                // Not computed (a_w_rms without Wk): empty aggregates.
                assert!(drow[col(&dh, &format!("{o}_mean"))].is_empty(), "{o}");
                assert!(drow[col(&dh, &format!("{o}_max"))].is_empty(), "{o}");
                continue;
            }
            let (mut mean, mut max) = (0.0f64, f64::NEG_INFINITY);
            for p in &rows {
                let v: f64 = p[c].parse().unwrap();
                mean += w_speed(&p[sp]) * w_level(&p[gq]) * v;
                max = max.max(v);
            }
            let got_mean: f64 = drow[col(&dh, &format!("{o}_mean"))].parse().unwrap();
            let got_max: f64 = drow[col(&dh, &format!("{o}_max"))].parse().unwrap();
            assert!(
                (got_mean - mean).abs() <= 1e-14 * mean.abs(),
                "{o}_mean of {d:?}: {got_mean} vs {mean}"
            );
            assert_eq!(got_max, max, "{o}_max of {d:?}");
        }
    }
    // The mean power of a white road is k2 q / 2 whatever the design
    // (DESIGN.md §3): its duty-weighted mean is that of q, Σ w q / 2.
    let pm = col(&dh, "power_mean_mean");
    let q = |g: f64, v: f64| 2.0 * std::f64::consts::PI.powi(2) * g * 0.01 * v;
    let mut expected_power = 0.0;
    for (s, ws) in [(20.0, 0.3), (35.0, 0.7)] {
        for (g, wg) in [(64e-6, 0.25), (256e-6, 0.5), (1024e-6, 0.25)] {
            expected_power += ws * wg * 128000.0 * q(g, s) / 2.0;
        }
    }
    for drow in &drows {
        let p: f64 = drow[pm].parse().unwrap();
        assert!(
            (p - expected_power).abs() <= 1e-8 * expected_power,
            "{p} vs {expected_power}"
        );
    }
}

/// Brute-force front: rows not dominated by any other (minimisation form),
/// exact duplicates kept once (the first).
fn brute_front(points: &[Vec<f64>]) -> Vec<usize> {
    let dominates = |a: &Vec<f64>, b: &Vec<f64>| {
        a.iter().zip(b).all(|(x, y)| x <= y) && a.iter().zip(b).any(|(x, y)| x < y)
    };
    (0..points.len())
        .filter(|&i| {
            !(0..points.len())
                .any(|j| dominates(&points[j], &points[i]) || (j < i && points[j] == points[i]))
        })
        .collect()
}

#[test]
fn the_front_is_over_designs_and_shards_merge_to_the_same_files() {
    let tmp = tempfile::tempdir().unwrap();
    let path = write_study(tmp.path(), "s.toml", &study(OBJECTIVES));
    let out = tmp.path().join("single");
    let o = run(&path, &out, &[]);
    assert_success(&o, "run");
    let err = stderr_of(&o);
    assert!(err.contains("designs: 12 designs x 6 conditions"), "{err}");
    let (dh, drows) = read_csv(&out.join("designs.csv"));
    let (fh, frows) = read_csv(&out.join("pareto.csv"));
    assert_eq!(fh, dh, "pareto.csv has designs.csv's columns");
    let get =
        |row: &Vec<String>, name: &str| -> f64 { row[col(&dh, name)].parse().unwrap_or(f64::NAN) };
    let feasible: Vec<&Vec<String>> = drows
        .iter()
        .filter(|r| r[col(&dh, "stable")] == "true" && get(r, "tire_load_ratio_max") <= 0.6)
        .collect();
    assert!(
        feasible.len() < drows.len(),
        "the constraint excludes some designs"
    );
    let objs: Vec<Vec<f64>> = feasible
        .iter()
        .map(|r| {
            vec![
                get(r, "tire_load_ratio_max"),
                -get(r, "power_mean_mean"),
                get(r, "travel_rms_mean"),
            ]
        })
        .collect();
    let mut expected: Vec<&Vec<String>> = brute_front(&objs)
        .into_iter()
        .map(|i| feasible[i])
        .collect();
    expected
        .sort_by(|a, b| get(a, "tire_load_ratio_max").total_cmp(&get(b, "tire_load_ratio_max")));
    let mut got: Vec<&Vec<String>> = frows.iter().collect();
    got.sort_by(|a, b| get(a, "tire_load_ratio_max").total_cmp(&get(b, "tire_load_ratio_max")));
    assert_eq!(got, expected, "front over designs vs brute force");
    // Shards: the same designs.csv, pareto.csv, pareto.toml, conditions.toml
    // and overview.svg after merge.
    let mut dirs = Vec::new();
    for k in 1..=3 {
        let d = tmp.path().join(format!("shard-{k}"));
        assert_success(&run(&path, &d, &["--shard", &format!("{k}/3")]), "shard");
        assert!(
            !d.join("designs.csv").exists(),
            "a shard has part of each design's conditions"
        );
        assert!(!d.join("pareto.csv").exists());
        assert!(d.join("pareto.toml").exists() && d.join("conditions.toml").exists());
        dirs.push(d);
    }
    let merged = tmp.path().join("merged");
    assert_success(&merge(&dirs, &merged), "merge");
    for f in [
        "points.csv",
        "designs.csv",
        "pareto.csv",
        "pareto.toml",
        "conditions.toml",
        "overview.svg",
        "pareto.svg",
    ] {
        assert_same_bytes(
            &std::fs::read(merged.join(f)).unwrap(),
            &std::fs::read(out.join(f)).unwrap(),
            f,
        );
    }
    // --refine refines grid points: refused for a front over designs.
    let o = run(&path, &tmp.path().join("refine"), &["--refine", "2"]);
    assert!(assert_refused(&o, "refine").contains("designs.csv"));
}

#[test]
fn a_condition_that_is_not_physical_makes_the_design_unstable_with_empty_aggregates() {
    let tmp = tempfile::tempdir().unwrap();
    let grid = "\"actuator.load_resistance\" = [10.0, 50.0]\n\"road.speed\" = [30.0, 2000.0]";
    let text = format!(
        "{}\n[conditions]\naxes = [\"road.speed\"]\n",
        study_text("bad", 280.0, grid)
    );
    let path = write_study(tmp.path(), "s.toml", &text);
    let out = tmp.path().join("out");
    assert_success(&run(&path, &out, &[]), "run");
    let (_, rows) = read_csv(&out.join("designs.csv"));
    assert_eq!(rows.len(), 2);
    for r in rows {
        assert_eq!(r[1], "false");
        assert!(r[2..].iter().all(|c| c.is_empty()), "{r:?}");
    }
}

#[test]
fn bad_conditions_are_errors_naming_key_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    // (body, key, what the message says, the line the key is on: the first
    // line of the body starting with this)
    let cases: [(&str, &str, &str, &str); 6] = [
        (
            "axes = [\"road.sped\"]",
            "conditions.axes",
            "did you mean \"road.speed\"",
            "axes",
        ),
        (
            "axes = [\"road.speed\"]\nweights = { \"road.speed\" = [1.0] }",
            "conditions.weights.road.speed",
            "expected 2 weights",
            "weights",
        ),
        (
            "axes = [\"road.speed\"]\nweights = { \"road.speed\" = [1.0, -1.0] }",
            "conditions.weights.road.speed",
            ">= 0",
            "weights",
        ),
        (
            "axes = [\"road.speed\"]\nweights = { \"road.gq_n0\" = [1.0, 1.0, 1.0] }",
            "conditions.weights.road.gq_n0",
            "not one of conditions.axes",
            "weights",
        ),
        (
            "axes = [\"road.speed\"]\nweight = 1",
            "conditions.weight",
            "unknown key",
            "weight =",
        ),
        ("axes = []", "conditions.axes", "no axes", "axes"),
    ];
    for (body, key, message, at) in cases {
        let base = study_text("cond", 280.0, GRID).replace("class = \"C\"", "gq_n0 = 256e-6");
        let text = format!("{base}\n[conditions]\n{body}\n");
        let line = text.lines().position(|l| l.starts_with(at)).unwrap() + 1;
        let path = write_study(tmp.path(), "s.toml", &text);
        let out = tmp.path().join("out");
        let err = assert_refused(&run(&path, &out, &[]), key);
        assert!(
            err.contains(&format!("s.toml:{line}: key `{key}`")),
            "line {line}: {err}"
        );
        assert!(err.contains(message), "{err}");
        assert!(!out.exists(), "nothing written: {key}");
    }
    // A front over designs may not name a per-point column.
    let text = study("\n[objectives]\npower_mean_mean = \"maximize\"\na_rms = \"minimize\"\n");
    let path = write_study(tmp.path(), "s.toml", &text);
    let err = assert_refused(&run(&path, &tmp.path().join("o2"), &[]), "mixed");
    assert!(
        err.contains("key `objectives.a_rms`") && err.contains("a_rms_mean"),
        "{err}"
    );
}

#[test]
fn pareto_by_gives_one_front_per_group() {
    let tmp = tempfile::tempdir().unwrap();
    let path = write_study(tmp.path(), "s.toml", &study(""));
    let out = tmp.path().join("out");
    assert_success(&run(&path, &out, &[]), "run");
    let front = tmp.path().join("by.csv");
    let o = Command::new(bin())
        .args(["pareto".as_ref(), out.join("points.csv").as_os_str()])
        .args([
            "--min",
            "tire_load_ratio",
            "--max",
            "power_mean",
            "--min",
            "travel_rms",
        ])
        .args([
            "--by",
            "road.speed,road.gq_n0",
            "--where",
            "actuator.motor_constant == 150",
        ])
        .arg("--out")
        .arg(&front)
        .output()
        .unwrap();
    assert_success(&o, "pareto --by");
    assert!(tmp.path().join("by.svg").exists());
    let (ph, prows) = read_csv(&out.join("points.csv"));
    let (fh, frows) = read_csv(&front);
    assert_eq!(fh, ph);
    let g = |r: &Vec<String>, n: &str| -> f64 { r[col(&ph, n)].parse().unwrap() };
    let mut expected = Vec::new();
    for s in ["20.0", "35.0"] {
        for l in ["0.000064", "0.000256", "0.001024"] {
            let rows: Vec<&Vec<String>> = prows
                .iter()
                .filter(|r| {
                    r[col(&ph, "road.speed")] == s
                        && r[col(&ph, "road.gq_n0")] == l
                        && r[col(&ph, "actuator.motor_constant")] == "150.0"
                })
                .collect();
            assert_eq!(rows.len(), 6, "{s} {l}");
            let objs: Vec<Vec<f64>> = rows
                .iter()
                .map(|r| {
                    vec![
                        g(r, "tire_load_ratio"),
                        -g(r, "power_mean"),
                        g(r, "travel_rms"),
                    ]
                })
                .collect();
            let mut f: Vec<Vec<String>> = brute_front(&objs)
                .into_iter()
                .map(|i| rows[i].clone())
                .collect();
            f.sort_by(|a, b| g(a, "tire_load_ratio").total_cmp(&g(b, "tire_load_ratio")));
            expected.extend(f);
        }
    }
    assert_eq!(
        frows, expected,
        "group after group, each sorted by the first objective"
    );
    let err = stderr_of(&o);
    assert!(
        err.contains("[road.speed=20.0 road.gq_n0=0.000064] pareto front"),
        "{err}"
    );
    // An unknown --by column suggests the closest.
    let o = Command::new(bin())
        .args(["pareto".as_ref(), out.join("points.csv").as_os_str()])
        .args(["--min", "a_rms", "--by", "road.sped", "--out"])
        .arg(tmp.path().join("x.csv"))
        .output()
        .unwrap();
    assert!(assert_refused(&o, "--by typo").contains("did you mean \"road.speed\""));
}

#[test]
fn designs_csv_is_the_same_for_any_thread_count_and_after_a_killed_run_is_resumed() {
    use std::time::{Duration, Instant};
    let tmp = tempfile::tempdir().unwrap();
    let grid = r#""road.speed" = [20.0, 35.0]
"actuator.motor_constant" = { start = 100.0, stop = 300.0, count = 30 }
"road.gq_n0" = [64e-6, 256e-6, 1024e-6]
"actuator.load_resistance" = { start = 5.0, stop = 200.0, count = 100, scale = "log" }"#;
    let base = study_text("cond-big", 280.0, grid).replace("class = \"C\"", "gq_n0 = 256e-6");
    let path = write_study(
        tmp.path(),
        "s.toml",
        &format!("{base}{CONDITIONS}{OBJECTIVES}"),
    );
    let reference = tmp.path().join("ref");
    let t = Instant::now();
    assert_success(&run(&path, &reference, &["--threads", "1"]), "reference");
    let took = t.elapsed();
    let three = tmp.path().join("three");
    assert_success(&run(&path, &three, &["--threads", "3"]), "3 threads");
    for f in ["designs.csv", "pareto.csv", "overview.svg"] {
        assert_same_bytes(
            &std::fs::read(three.join(f)).unwrap(),
            &std::fs::read(reference.join(f)).unwrap(),
            f,
        );
    }
    // Killed as soon as run.toml exists, then resumed.
    let dir = tmp.path().join("killed");
    let r = spawn_run(
        &path,
        &dir,
        &["--threads", "1"],
        &tmp.path().join("k.log"),
        slowdown_for(took),
    );
    let killed = kill_at(r, &dir, KillAt::ManifestExists, Duration::from_secs(120));
    if killed.finished_first {
        eprintln!("the run finished before the kill: resume not exercised");
        return;
    }
    assert!(
        !dir.join("designs.csv").exists(),
        "no designs.csv before points.csv is complete"
    );
    assert_success(&run(&path, &dir, &["--resume"]), "--resume");
    for f in [
        "points.csv",
        "designs.csv",
        "pareto.csv",
        "conditions.toml",
        "overview.svg",
    ] {
        assert_same_bytes(
            &std::fs::read(dir.join(f)).unwrap(),
            &std::fs::read(reference.join(f)).unwrap(),
            f,
        );
    }
}
