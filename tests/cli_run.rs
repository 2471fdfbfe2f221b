//! `regenopt run` end to end (DESIGN.md §4, §6): the quickstart study, the
//! CSV contract (header, one row per grid point in nested-loop order,
//! round-tripping numbers), thread-count independence, refusal to overwrite,
//! and per-point reporting of physically invalid grid values.

use regenopt::design::{Design, RoadLevel, RoadSpec};
use regenopt::road::FilterFit;
use regenopt::{actuator::Actuator, model::quarter::QuarterCar, Evaluation};
mod common_run;
use common_run::assert_success;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const OUTPUT_COLUMNS: [&str; 13] = [
    "stable",
    "status",
    "a_rms",
    "a_w_rms",
    "tire_defl_rms",
    "tire_load_ratio",
    "travel_rms",
    "rel_vel_rms",
    "force_rms",
    "power_mean",
    "power_rms",
    "life_hours",
    "liftoff_probability",
];

fn quickstart() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/quickstart.toml")
}

fn run(study: &Path, out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_regenopt"))
        .arg("run")
        .arg(study)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .expect("cannot start regenopt")
}

/// Splits a CSV without quoting (none of our fields need it) into rows.
fn parse_csv(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    assert!(text.ends_with('\n'), "CSV does not end with a newline");
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .expect("empty CSV")
        .split(',')
        .map(str::to_string)
        .collect();
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(
            r.len(),
            header.len(),
            "row {i} has {} fields, header {}",
            r.len(),
            header.len()
        );
    }
    (header, rows)
}

/// Significant digits of a decimal number's text (no sign, point, exponent,
/// leading or trailing zeros).
fn significant_digits(s: &str) -> String {
    let mantissa = s.split(['e', 'E']).next().unwrap();
    let digits: String = mantissa.chars().filter(|c| c.is_ascii_digit()).collect();
    digits
        .trim_start_matches('0')
        .trim_end_matches('0')
        .to_string()
}

/// A float field: must be finite and written with the fewest significant
/// digits that parse back to the same f64 (Rust's `{:e}` is the shortest
/// round-trip representation: compare digit strings).
fn float_field(s: &str, context: &str) -> f64 {
    let v: f64 = s
        .parse()
        .unwrap_or_else(|e| panic!("{context}: `{s}` is not a number: {e}"));
    assert!(v.is_finite(), "{context}: `{s}` is not finite");
    assert_eq!(
        significant_digits(s),
        significant_digits(&format!("{v:e}")),
        "{context}: `{s}` is not the shortest round-trip text of {v:e}"
    );
    v
}

/// `count` values from `start` to `stop`, geometric (log) or arithmetic —
/// computed independently of the library.
fn expected_range(start: f64, stop: f64, count: usize, log: bool) -> Vec<f64> {
    (0..count)
        .map(|i| {
            let t = i as f64 / (count - 1) as f64;
            if log {
                start * (stop / start).powf(t)
            } else {
                start + (stop - start) * t
            }
        })
        .collect()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-300)
}

/// Position of column `name` in `header`.
fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

/// The header starts with the grid keys and `stable`, and holds the output
/// columns in their documented order (other columns may sit between).
fn assert_points_header(header: &[String], grid_keys: &[&str]) {
    let mut want = grid_keys.to_vec();
    want.push("stable");
    assert_eq!(&header[..want.len()], want.as_slice(), "{header:?}");
    let at: Vec<usize> = OUTPUT_COLUMNS[2..]
        .iter()
        .map(|c| column(header, c))
        .collect();
    assert!(at.windows(2).all(|w| w[0] < w[1]), "{header:?}");
}

/// The CSV row's outputs are the library's f64 values exactly (the numbers
/// round-trip): `d` evaluated by the library, compared bit for bit.
fn assert_outputs_are_the_library_values(header: &[String], row: &[String], d: &Design, cx: &str) {
    let Evaluation::Stable(o) = d.evaluate() else {
        panic!("{cx}: library says not stable")
    };
    for (name, want) in OUTPUT_COLUMNS[2..].iter().zip(o.values()) {
        let got = float_field(&row[column(header, name)], &format!("{cx}, {name}"));
        assert!(
            got.to_bits() == want.to_bits(),
            "{cx}: {name} = {got:e} in CSV, library gives {want:e}"
        );
    }
}

/// The quickstart's base design, written here from the study file's values.
fn quickstart_base() -> Design {
    Design::new(
        QuarterCar {
            sprung_mass: 280.0,
            unsprung_mass: 28.0,
            suspension_stiffness: 16000.0,
            tire_stiffness: 128000.0,
            tire_damping: 0.0,
            passive_damping: 0.0,
        },
        Actuator {
            motor_constant: 209.6,
            coil_resistance: 0.0,
            load_resistance: 35.0,
            skyhook_gain: 0.0,
            damping_multiplier: 1.0,
            ..Actuator::default()
        },
        RoadSpec::Random {
            level: RoadLevel::GqN0(256e-6),
            waviness: 2.0,
            speed: 30.0,
            cutoff: 0.0,
            fit: FilterFit::default(),
        },
    )
    .unwrap()
}

#[test]
fn quickstart_run_contract() {
    let study_text = std::fs::read_to_string(quickstart()).unwrap();
    // The lists this test expects; fail loudly if the study file changes.
    let grid_lines = [
        "\"actuator.motor_constant\" = [150.0, 209.6, 250.0]",
        "\"actuator.load_resistance\" = { start = 5.0, stop = 200.0, count = 40, scale = \"log\" }",
        "\"actuator.skyhook_gain\" = { start = 0.0, stop = 3000.0, count = 7 }",
    ];
    for l in grid_lines {
        assert!(
            study_text.lines().any(|s| s.trim() == l),
            "studies/quickstart.toml no longer has the grid line {l}"
        );
    }
    let motor = [150.0, 209.6, 250.0];
    let load = expected_range(5.0, 200.0, 40, true);
    let sky = expected_range(0.0, 3000.0, 7, false);

    let dir = tempfile::tempdir().unwrap();
    let out1 = dir.path().join("t1");
    let out2 = dir.path().join("t2");
    let o1 = run(&quickstart(), &out1, &["--threads", "1", "--quiet"]);
    assert_success(&o1, "quickstart --threads 1");
    let o2 = run(&quickstart(), &out2, &["--threads", "2", "--quiet"]);
    assert_success(&o2, "quickstart --threads 2");

    let bytes1 = std::fs::read(out1.join("points.csv")).unwrap();
    let bytes2 = std::fs::read(out2.join("points.csv")).unwrap();
    assert!(
        bytes1 == bytes2,
        "--threads 1 and --threads 2 give different points.csv"
    );
    for out in [&out1, &out2] {
        assert!(
            !out.join("points.csv.partial").exists(),
            "points.csv.partial left behind after a successful run"
        );
    }

    let text = String::from_utf8(bytes1).expect("points.csv is not UTF-8");
    let (header, rows) = parse_csv(&text);
    assert_points_header(
        &header,
        &[
            "actuator.motor_constant",
            "actuator.load_resistance",
            "actuator.skyhook_gain",
        ],
    );
    assert_eq!(rows.len(), 3 * 40 * 7, "one row per grid point");
    let stable = column(&header, "stable");

    let base = quickstart_base();
    let mut index = 0;
    for (i, &ka) in motor.iter().enumerate() {
        for (j, &r) in load.iter().enumerate() {
            for (k, &c) in sky.iter().enumerate() {
                let row = &rows[index];
                let cx = format!("row {index} (motor {i}, load {j}, skyhook {k})");
                let g: Vec<f64> = (0..3)
                    .map(|col| float_field(&row[col], &format!("{cx}, {}", header[col])))
                    .collect();
                assert!(
                    close(g[0], ka, 1e-12) && close(g[1], r, 1e-12) && close(g[2], c, 1e-12),
                    "{cx}: grid values {g:?}, expected [{ka}, {r}, {c}] (nested-loop order, last key fastest)"
                );
                assert_eq!(row[stable], "true", "{cx}: quickstart point not stable");
                assert_eq!(row[column(&header, "status")], "ok", "{cx}: status");
                for name in &OUTPUT_COLUMNS[2..] {
                    float_field(&row[column(&header, name)], &format!("{cx}, {name}"));
                }
                // The row's outputs belong to the row's grid values: compare a
                // sample of rows with the library evaluated at those values.
                if (i + j + k) % 11 == 0 {
                    let mut d = base;
                    d = d.with("actuator.motor_constant", g[0]).unwrap();
                    d = d.with("actuator.load_resistance", g[1]).unwrap();
                    d = d.with("actuator.skyhook_gain", g[2]).unwrap();
                    assert_outputs_are_the_library_values(&header, row, &d, &cx);
                }
                index += 1;
            }
        }
    }
    // The log range includes its end points.
    assert_eq!(rows[0][1].parse::<f64>().unwrap(), 5.0);
    assert_eq!(rows[39 * 7][1].parse::<f64>().unwrap(), 200.0);
}

#[test]
fn second_run_into_same_dir_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("small.toml");
    std::fs::write(&study, SMALL).unwrap();
    let out = dir.path().join("out");
    let first = run(&study, &out, &["--quiet"]);
    assert_success(&first, "first run");
    let before = std::fs::read(out.join("points.csv")).unwrap();

    let second = run(&study, &out, &["--quiet"]);
    assert!(
        !second.status.success(),
        "second run into the same --out succeeded; it must be refused"
    );
    let stderr = String::from_utf8_lossy(&second.stderr);
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(
        lines.len(),
        1,
        "expected one line on stderr, got:\n{stderr}"
    );
    assert!(
        lines[0].contains("already holds a run") && lines[0].contains("--resume"),
        "message does not say that the directory holds a run and how to resume: {}",
        lines[0]
    );
    let after = std::fs::read(out.join("points.csv")).unwrap();
    assert!(before == after, "the first points.csv was modified");
    assert!(!out.join("points.csv.partial").exists());
}

const SMALL: &str = r#"name = "small"
[vehicle]
sprung_mass = 280.0
unsprung_mass = 28.0
suspension_stiffness = 16000.0
tire_stiffness = 128000.0
[actuator]
motor_constant = 209.6
load_resistance = 35.0
[road]
kind = "iso8608"
class = "C"
speed = 30.0
[grid]
"actuator.load_resistance" = [10.0, 35.0]
"#;

/// A study whose grid holds physically invalid values.
fn invalid_grid_study() -> String {
    SMALL.replace(
        "\"actuator.load_resistance\" = [10.0, 35.0]",
        "\"vehicle.sprung_mass\" = [280.0, -5.0, 0.0]\n\"actuator.load_resistance\" = [35.0, -1.0]",
    )
}

#[test]
fn invalid_grid_points_are_reported_per_point() {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("invalid.toml");
    std::fs::write(&study, invalid_grid_study()).unwrap();
    let mut files = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("out{threads}"));
        let o = run(&study, &out, &["--threads", threads, "--quiet"]);
        assert_success(&o, "study with invalid grid values");
        files.push(std::fs::read(out.join("points.csv")).unwrap());
    }
    assert!(files[0] == files[1], "thread count changed the result");

    let text = String::from_utf8(files.remove(0)).unwrap();
    let (header, rows) = parse_csv(&text);
    let mut want_header = vec!["vehicle.sprung_mass", "actuator.load_resistance"];
    want_header.extend(OUTPUT_COLUMNS);
    assert_eq!(header, want_header);
    let masses = [280.0, -5.0, 0.0];
    let loads = [35.0, -1.0];
    assert_eq!(rows.len(), masses.len() * loads.len());
    let mut index = 0;
    for &m in &masses {
        for &r in &loads {
            let row = &rows[index];
            let cx = format!("row {index} (sprung_mass {m}, load_resistance {r})");
            assert_eq!(float_field(&row[0], &cx), m, "{cx}: grid order");
            assert_eq!(float_field(&row[1], &cx), r, "{cx}: grid order");
            let valid = m > 0.0 && r >= 0.0;
            if valid {
                assert_eq!(row[2], "true", "{cx}");
                assert_eq!(row[3], "ok", "{cx}");
                for (col, f) in row.iter().enumerate().skip(4) {
                    float_field(f, &format!("{cx}, {}", header[col]));
                }
            } else {
                assert_eq!(
                    row[2], "false",
                    "{cx}: invalid point not marked stable=false"
                );
                assert_eq!(row[3], "invalid", "{cx}: status");
                for (col, f) in row.iter().enumerate().skip(4) {
                    assert!(
                        f.is_empty(),
                        "{cx}: {} = `{f}`; an invalid point must have empty outputs",
                        header[col]
                    );
                }
            }
            index += 1;
        }
    }
}

#[test]
fn invalid_values_in_every_swept_parameter_do_not_crash_the_run() {
    // Non-physical values for each kind of parameter, one axis each, in one
    // study: the run completes and every row is reported.
    let study_text = SMALL.replace(
        "\"actuator.load_resistance\" = [10.0, 35.0]",
        concat!(
            "\"vehicle.unsprung_mass\" = [28.0, 0.0]\n",
            "\"vehicle.tire_stiffness\" = [128000.0, -1.0]\n",
            "\"actuator.coil_resistance\" = [0.0, -2.0]\n",
            "\"actuator.skyhook_gain\" = [0.0, -100.0]\n",
            "\"road.speed\" = [30.0, 0.0]",
        ),
    );
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("invalid2.toml");
    std::fs::write(&study, study_text).unwrap();
    let out = dir.path().join("out");
    let o = run(&study, &out, &["--quiet"]);
    assert_success(&o, "study with invalid grid values");
    let text = std::fs::read_to_string(out.join("points.csv")).unwrap();
    let (header, rows) = parse_csv(&text);
    assert_eq!(rows.len(), 32);
    let stable_col = header.iter().position(|h| h == "stable").unwrap();
    assert_eq!(stable_col, 5);
    for (index, row) in rows.iter().enumerate() {
        // Axis values alternate valid/invalid with the last axis fastest:
        // only index 0 has every parameter valid.
        let want_valid = index == 0;
        let cx = format!("row {index}: {row:?}");
        if want_valid {
            assert_eq!(row[stable_col], "true", "{cx}");
        } else {
            assert_eq!(row[stable_col], "false", "{cx}");
            assert_eq!(row[stable_col + 1], "invalid", "{cx}");
            assert!(row[stable_col + 2..].iter().all(|f| f.is_empty()), "{cx}");
        }
    }
}

#[test]
fn multi_chunk_grid_is_in_grid_order() {
    // More points than two output chunks (`regenopt::run::CHUNK_POINTS`),
    // evaluated in parallel: rows from several chunks must still come out in
    // grid order, each with its own outputs. (Thread-count independence is
    // checked in tests/determinism.rs; one 2-thread run keeps this short.)
    let chunk = regenopt::run::CHUNK_POINTS;
    let (n1, n2, n3) = (42, 20, 40);
    let study_text = SMALL.replace(
        "\"actuator.load_resistance\" = [10.0, 35.0]",
        &format!(
            concat!(
                "\"vehicle.sprung_mass\" = {{ start = 200.0, stop = 400.0, count = {} }}\n",
                "\"actuator.load_resistance\" = {{ start = 2.0, stop = 400.0, count = {}, scale = \"log\" }}\n",
                "\"actuator.skyhook_gain\" = {{ start = 0.0, stop = 1900.0, count = {} }}",
            ),
            n1, n2, n3
        ),
    );
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("big.toml");
    std::fs::write(&study, study_text).unwrap();
    let out = dir.path().join("out");
    let o = run(&study, &out, &["--threads", "2", "--quiet"]);
    assert_success(&o, "multi-chunk study");
    let text = std::fs::read_to_string(out.join("points.csv")).unwrap();
    let (header, rows) = parse_csv(&text);
    assert_eq!(rows.len(), n1 * n2 * n3);
    assert!(rows.len() > 2 * chunk);
    let stable = column(&header, "stable");
    let a = expected_range(200.0, 400.0, n1, false);
    let b = expected_range(2.0, 400.0, n2, true);
    let c = expected_range(0.0, 1900.0, n3, false);
    let mut base = quickstart_base();
    base = base.with("actuator.load_resistance", 35.0).unwrap();
    let mut index = 0;
    for &x in &a {
        for &y in &b {
            for &z in &c {
                let row = &rows[index];
                let cx = format!("row {index}");
                let g: Vec<f64> = (0..3).map(|k| float_field(&row[k], &cx)).collect();
                assert!(
                    close(g[0], x, 1e-12) && close(g[1], y, 1e-12) && close(g[2], z, 1e-12),
                    "{cx}: grid values {g:?}, expected [{x}, {y}, {z}]"
                );
                assert_eq!(row[stable], "true", "{cx}");
                assert_eq!(row[column(&header, "status")], "ok", "{cx}");
                // Rows around the chunk boundaries and a sparse sample
                // elsewhere carry the outputs of their own grid point.
                let near_boundary = [chunk, 2 * chunk]
                    .iter()
                    .any(|b| index + 10 >= *b && index < b + 10);
                if near_boundary || index % 797 == 0 {
                    let mut d = base;
                    d = d.with("vehicle.sprung_mass", g[0]).unwrap();
                    d = d.with("actuator.load_resistance", g[1]).unwrap();
                    d = d.with("actuator.skyhook_gain", g[2]).unwrap();
                    assert_outputs_are_the_library_values(&header, row, &d, &cx);
                }
                index += 1;
            }
        }
    }
}

#[test]
fn unweighted_study_leaves_a_w_rms_empty() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/studies/quickstart.toml"
    ))
    .unwrap()
    .replace(
        "[grid]",
        "[outputs]\nweighted_acceleration = false\n\n[grid]",
    );
    let study = dir.path().join("study.toml");
    std::fs::write(&study, text).unwrap();
    let out = dir.path().join("out");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_regenopt"))
        .args([
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .status()
        .unwrap();
    assert!(status.success());
    let csv = std::fs::read_to_string(out.join("points.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "a_w_rms").unwrap();
    for line in csv.lines().skip(1) {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(
            fields[col], "",
            "a_w_rms must be empty when not computed: {line}"
        );
        assert!(!fields[col + 1].is_empty(), "other outputs present: {line}");
    }
}

/// What a grid point of [`counted_study`] is.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Stable,
    Unstable,
    Invalid,
}

/// 18 points: sprung mass 280 / −5 (invalid) / 300, load resistance 10 /
/// 35 / −1 (invalid), damping multiplier 1 / 0 (no damping at all: the
/// undamped car is unstable). The kinds in grid order follow from these
/// rules, not from a run.
fn counted_study() -> (String, Vec<Kind>) {
    let text = SMALL.replace(
        "\"actuator.load_resistance\" = [10.0, 35.0]",
        concat!(
            "\"vehicle.sprung_mass\" = [280.0, -5.0, 300.0]\n",
            "\"actuator.load_resistance\" = [10.0, 35.0, -1.0]\n",
            "\"actuator.damping_multiplier\" = [1.0, 0.0]",
        ),
    );
    let mut kinds = Vec::new();
    for m in [280.0, -5.0, 300.0] {
        for r in [10.0, 35.0, -1.0] {
            for n in [1.0, 0.0] {
                kinds.push(if m <= 0.0 || r < 0.0 {
                    Kind::Invalid
                } else if n == 0.0 {
                    Kind::Unstable
                } else {
                    Kind::Stable
                });
            }
        }
    }
    (text, kinds)
}

/// (points, unstable, invalid) of `kinds`.
fn tally(kinds: &[Kind]) -> (usize, usize, usize) {
    let count = |k: Kind| kinds.iter().filter(|&&x| x == k).count();
    (kinds.len(), count(Kind::Unstable), count(Kind::Invalid))
}

/// The numbers of the end-of-run summary line
/// `NAME: P points evaluated[, R resumed] (U unstable, I invalid) in ...`.
fn summary_counts(stderr: &str) -> (usize, Option<usize>, usize, usize) {
    let line = stderr
        .lines()
        .find(|l| l.starts_with("small: "))
        .unwrap_or_else(|| panic!("no summary line in {stderr:?}"));
    let number_before = |marker: &str| -> Option<usize> {
        let head = &line[..line.find(marker)?];
        let digits = head.rsplit([' ', '(']).next()?;
        Some(digits.parse().expect("a count"))
    };
    (
        number_before(" points evaluated").expect("points"),
        number_before(" resumed"),
        number_before(" unstable").expect("unstable"),
        number_before(" invalid").expect("invalid"),
    )
}

#[test]
fn end_of_run_summary_counts_points_unstable_and_invalid() {
    let (text, kinds) = counted_study();
    let (points, unstable, invalid) = tally(&kinds);
    assert_eq!((points, unstable, invalid), (18, 4, 10), "the rules above");
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("counted.toml");
    std::fs::write(&study, &text).unwrap();
    let out = dir.path().join("out");
    let o = run(&study, &out, &["--quiet"]);
    assert_success(&o, "counted study");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(summary_counts(&stderr), (points, None, unstable, invalid));
    // The file agrees: exactly the unstable and invalid points are
    // stable = false rows.
    let csv = std::fs::read_to_string(out.join("points.csv")).unwrap();
    let (header, rows) = parse_csv(&csv);
    let stable = column(&header, "stable");
    for (row, kind) in rows.iter().zip(&kinds) {
        assert_eq!(row[stable] == "true", *kind == Kind::Stable, "{row:?}");
    }

    // Resumed after 7 committed rows (the state a kill after a commit
    // leaves): the summary counts only the 11 points this run evaluated.
    let committed = 7;
    let resumed = dir.path().join("resumed");
    std::fs::create_dir(&resumed).unwrap();
    let keep: usize = csv.lines().take(1 + committed).map(|l| l.len() + 1).sum();
    std::fs::write(resumed.join("points.csv.partial"), &csv.as_bytes()[..keep]).unwrap();
    let manifest: String = std::fs::read_to_string(out.join("run.toml"))
        .unwrap()
        .lines()
        .map(|l| match l.split_once(" = ").map(|(k, _)| k) {
            Some("rows_done") => format!("rows_done = {committed}\n"),
            Some("bytes_done") => format!("bytes_done = {keep}\n"),
            Some("data_hash") => {
                format!("data_hash = \"{:016x}\"\n", xxh3(&csv.as_bytes()[..keep]))
            }
            Some("complete") => "complete = false\n".to_string(),
            _ => format!("{l}\n"),
        })
        .collect();
    std::fs::write(resumed.join("run.toml"), manifest).unwrap();
    let o = run(&study, &resumed, &["--quiet", "--resume"]);
    assert_success(&o, "resumed counted study");
    let stderr = String::from_utf8_lossy(&o.stderr);
    let (p, u, i) = tally(&kinds[committed..]);
    assert_eq!(summary_counts(&stderr), (p, Some(committed), u, i));
    assert_eq!(
        std::fs::read_to_string(resumed.join("points.csv")).unwrap(),
        csv,
        "the resumed run's points.csv"
    );
}

/// 64-bit XXH3 (the content hash run.toml records), by twox-hash: an
/// implementation independent of the one regenopt uses (xxhash-rust).
fn xxh3(bytes: &[u8]) -> u64 {
    twox_hash::XxHash3_64::oneshot(bytes)
}
