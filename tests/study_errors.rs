//! Bad study files (DESIGN.md §4, §6): `regenopt run` must exit non-zero
//! with ONE clear line on stderr naming the key, the line and what is
//! expected (`FILE:LINE: key `...`: ...`), and must write no output file
//! (neither `points.csv` nor `points.csv.partial`).
//!
//! Each case edits a valid base study; the expected line is found
//! independently by searching the edited text for a marker.

use std::path::{Path, PathBuf};
use std::process::Command;

const BASE: &str = r#"# A valid quarter-car study; each test breaks one thing.
name = "errors"
description = "base study for error tests"

[vehicle]
model = "quarter"
sprung_mass = 280.0            # kg
unsprung_mass = 28.0           # kg
suspension_stiffness = 16000.0 # N/m
tire_stiffness = 128000.0      # N/m
tire_damping = 0.0             # N s/m
passive_damping = 0.0          # N s/m

[actuator]
motor_constant = 209.6         # N/A
coil_resistance = 0.0          # ohm
load_resistance = 35.0         # ohm
skyhook_gain = 0.0             # N s/m

[road]
kind = "iso8608"
class = "C"
waviness = 2.0
speed = 30.0                   # m/s

[grid]
"actuator.motor_constant" = [150.0, 209.6, 250.0]
"actuator.load_resistance" = { start = 5.0, stop = 200.0, count = 4, scale = "log" }
"actuator.skyhook_gain" = { start = 0.0, stop = 3000.0, count = 3 }
"#;

/// Replaces the unique line of `text` starting with `prefix` by `new`
/// (several lines allowed; empty deletes the line).
fn replace_line(text: &str, prefix: &str, new: &str) -> String {
    let hits = text.lines().filter(|l| l.starts_with(prefix)).count();
    assert_eq!(hits, 1, "test bug: {hits} lines start with {prefix:?}");
    let mut out = String::new();
    for l in text.lines() {
        if l.starts_with(prefix) {
            if !new.is_empty() {
                out.push_str(new);
                out.push('\n');
            }
        } else {
            out.push_str(l);
            out.push('\n');
        }
    }
    out
}

/// Inserts `new` before the unique line starting with `prefix`.
fn insert_before(text: &str, prefix: &str, new: &str) -> String {
    let hits = text.lines().filter(|l| l.starts_with(prefix)).count();
    assert_eq!(hits, 1, "test bug: {hits} lines start with {prefix:?}");
    let mut out = String::new();
    for l in text.lines() {
        if l.starts_with(prefix) {
            out.push_str(new);
            out.push('\n');
        }
        out.push_str(l);
        out.push('\n');
    }
    out
}

/// 1-based number of the unique line starting with `prefix`.
fn line_of(text: &str, prefix: &str) -> usize {
    let hits: Vec<usize> = text
        .lines()
        .enumerate()
        .filter(|(_, l)| l.starts_with(prefix))
        .map(|(i, _)| i + 1)
        .collect();
    assert_eq!(
        hits.len(),
        1,
        "test bug: lines {hits:?} start with {prefix:?}"
    );
    hits[0]
}

struct Outcome {
    success: bool,
    code: Option<i32>,
    stderr: String,
    study: PathBuf,
    out: PathBuf,
    _dir: tempfile::TempDir,
}

fn run_study(text: &str) -> Outcome {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("study.toml");
    std::fs::write(&study, text).unwrap();
    let out = dir.path().join("out");
    let output = Command::new(env!("CARGO_BIN_EXE_regenopt"))
        .arg("run")
        .arg(&study)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .output()
        .expect("cannot start regenopt");
    Outcome {
        success: output.status.success(),
        code: output.status.code(),
        stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
        study,
        out,
        _dir: dir,
    }
}

fn assert_no_output(out: &Path, context: &str) {
    for name in ["points.csv", "points.csv.partial"] {
        assert!(
            !out.join(name).exists(),
            "{context}: {name} was created although the study is invalid"
        );
    }
    // Nothing written means no output directory either.
    assert!(
        !out.exists(),
        "{context}: the output directory {} was created although the study is invalid",
        out.display()
    );
}

/// Runs `text` and checks the error contract: non-zero exit, one stderr
/// line `...FILE:LINE: ...` naming `key`, mentioning `hint` (what is
/// expected), and no output written.
fn expect_error(case: &str, text: &str, line: usize, key: &str, hint: &str) {
    let o = run_study(text);
    let context = format!("case `{case}`");
    assert!(
        !o.success,
        "{context}: exit status {:?}, expected failure; stderr: {}",
        o.code, o.stderr
    );
    assert_eq!(
        o.code,
        Some(2),
        "{context}: errors exit 2; stderr: {}",
        o.stderr
    );
    assert!(
        o.stderr.starts_with("error: ") && o.stderr.ends_with('\n'),
        "{context}: stderr must be one `error: ` line, got {:?}",
        o.stderr
    );
    let lines: Vec<&str> = o.stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(
        lines.len(),
        1,
        "{context}: expected exactly one line on stderr, got:\n{}",
        o.stderr
    );
    let msg = lines[0];
    println!("{case}: {msg}");
    let location = format!("{}:{line}:", o.study.display());
    assert!(
        msg.contains(&location),
        "{context}: message does not give the location `{location}`:\n  {msg}"
    );
    assert!(
        msg.contains(key),
        "{context}: message does not name the key `{key}`:\n  {msg}"
    );
    assert!(
        msg.contains(hint),
        "{context}: message does not say what is expected (looked for {hint:?}):\n  {msg}"
    );
    assert_no_output(&o.out, &context);
}

#[test]
fn base_study_is_valid() {
    let o = run_study(BASE);
    assert!(o.success, "base study failed: {}", o.stderr);
    assert!(o.out.join("points.csv").exists());
}

#[test]
fn unknown_key_in_section() {
    let text = replace_line(BASE, "sprung_mass", "sprung_mas = 280.0");
    let line = line_of(&text, "sprung_mas =");
    expect_error(
        "vehicle.sprung_mas",
        &text,
        line,
        "vehicle.sprung_mas",
        "sprung_mass",
    );

    let text = replace_line(BASE, "speed", "sped = 30.0");
    let line = line_of(&text, "sped");
    expect_error("road.sped", &text, line, "road.sped", "speed");
}

#[test]
fn unknown_top_level_section() {
    let text = insert_before(BASE, "[road]", "[extra]\nfoo = 1\n");
    let line = line_of(&text, "[extra]");
    expect_error("[extra]", &text, line, "extra", "vehicle");
}

#[test]
fn wrong_type_string_for_number() {
    let text = replace_line(BASE, "sprung_mass", "sprung_mass = \"heavy\"");
    let line = line_of(&text, "sprung_mass");
    expect_error(
        "sprung_mass string",
        &text,
        line,
        "vehicle.sprung_mass",
        "expected",
    );

    let text = replace_line(BASE, "load_resistance", "load_resistance = \"35 ohm\"");
    let line = line_of(&text, "load_resistance");
    expect_error(
        "load_resistance string",
        &text,
        line,
        "actuator.load_resistance",
        "expected",
    );
}

#[test]
fn non_positive_mass() {
    let text = replace_line(BASE, "sprung_mass", "sprung_mass = -280.0");
    let line = line_of(&text, "sprung_mass");
    expect_error("sprung_mass < 0", &text, line, "vehicle.sprung_mass", "> 0");

    let text = replace_line(BASE, "unsprung_mass", "unsprung_mass = 0.0");
    let line = line_of(&text, "unsprung_mass");
    expect_error(
        "unsprung_mass = 0",
        &text,
        line,
        "vehicle.unsprung_mass",
        "> 0",
    );
}

#[test]
fn non_positive_stiffness() {
    let text = replace_line(BASE, "suspension_stiffness", "suspension_stiffness = 0.0");
    let line = line_of(&text, "suspension_stiffness");
    expect_error(
        "suspension_stiffness = 0",
        &text,
        line,
        "vehicle.suspension_stiffness",
        "> 0",
    );

    let text = replace_line(BASE, "tire_stiffness", "tire_stiffness = -128000.0");
    let line = line_of(&text, "tire_stiffness");
    expect_error(
        "tire_stiffness < 0",
        &text,
        line,
        "vehicle.tire_stiffness",
        "> 0",
    );
}

#[test]
fn negative_resistance() {
    let text = replace_line(BASE, "coil_resistance", "coil_resistance = -1.0");
    let line = line_of(&text, "coil_resistance");
    expect_error(
        "coil_resistance < 0",
        &text,
        line,
        "actuator.coil_resistance",
        ">= 0",
    );

    let text = replace_line(BASE, "load_resistance", "load_resistance = -35.0");
    let line = line_of(&text, "load_resistance");
    expect_error(
        "load_resistance < 0",
        &text,
        line,
        "actuator.load_resistance",
        ">= 0",
    );
}

#[test]
fn empty_grid_list() {
    let text = replace_line(
        BASE,
        "\"actuator.motor_constant\"",
        "\"actuator.motor_constant\" = []",
    );
    let line = line_of(&text, "\"actuator.motor_constant\"");
    expect_error(
        "empty list",
        &text,
        line,
        "actuator.motor_constant",
        "at least one",
    );
}

#[test]
fn grid_count_zero() {
    let text = replace_line(
        BASE,
        "\"actuator.skyhook_gain\"",
        "\"actuator.skyhook_gain\" = { start = 0.0, stop = 3000.0, count = 0 }",
    );
    let line = line_of(&text, "\"actuator.skyhook_gain\"");
    expect_error(
        "count = 0",
        &text,
        line,
        "actuator.skyhook_gain",
        "[1, 10000000]",
    );
}

#[test]
fn unknown_grid_key() {
    let text = replace_line(
        BASE,
        "\"actuator.skyhook_gain\"",
        "\"actuator.skyhok_gain\" = [0.0, 1000.0]",
    );
    let line = line_of(&text, "\"actuator.skyhok_gain\"");
    // The message should list what is accepted.
    expect_error(
        "grid actuator.skyhok_gain",
        &text,
        line,
        "actuator.skyhok_gain",
        "actuator.skyhook_gain",
    );

    let text = insert_before(
        BASE,
        "\"actuator.motor_constant\"",
        "\"vehicle.mass\" = [280.0, 300.0]",
    );
    let line = line_of(&text, "\"vehicle.mass\"");
    expect_error(
        "grid vehicle.mass",
        &text,
        line,
        "vehicle.mass",
        "vehicle.sprung_mass",
    );
}

#[test]
fn unknown_road_class() {
    let text = replace_line(BASE, "class", "class = \"Z\"");
    let line = line_of(&text, "class");
    expect_error("class Z", &text, line, "road.class", "A");
}

#[test]
fn log_range_start_not_positive() {
    for start in ["0.0", "-5.0"] {
        let text = replace_line(
            BASE,
            "\"actuator.load_resistance\"",
            &format!(
                "\"actuator.load_resistance\" = {{ start = {start}, stop = 200.0, count = 4, scale = \"log\" }}"
            ),
        );
        let line = line_of(&text, "\"actuator.load_resistance\"");
        expect_error(
            &format!("log range start = {start}"),
            &text,
            line,
            "actuator.load_resistance",
            "> 0",
        );
    }
}

#[test]
fn missing_required_key() {
    // A missing key has no line of its own: the section header is the place.
    let text = replace_line(BASE, "motor_constant", "");
    let line = line_of(&text, "[actuator]");
    expect_error(
        "missing actuator.motor_constant",
        &text,
        line,
        "actuator.motor_constant",
        "missing",
    );

    let text = replace_line(BASE, "tire_stiffness", "");
    let line = line_of(&text, "[vehicle]");
    expect_error(
        "missing vehicle.tire_stiffness",
        &text,
        line,
        "vehicle.tire_stiffness",
        "missing",
    );

    let text = replace_line(BASE, "speed", "");
    let line = line_of(&text, "[road]");
    expect_error("missing road.speed", &text, line, "speed", "missing");
}

// -- further malformed inputs -------------------------------------------

#[test]
fn grid_list_with_a_string() {
    let text = replace_line(
        BASE,
        "\"actuator.motor_constant\"",
        "\"actuator.motor_constant\" = [150.0, \"big\"]",
    );
    let line = line_of(&text, "\"actuator.motor_constant\"");
    expect_error(
        "string in grid list",
        &text,
        line,
        "actuator.motor_constant",
        "number",
    );
}

#[test]
fn unknown_key_in_range() {
    let text = replace_line(
        BASE,
        "\"actuator.skyhook_gain\"",
        "\"actuator.skyhook_gain\" = { start = 0.0, stop = 3000.0, steps = 3 }",
    );
    let line = line_of(&text, "\"actuator.skyhook_gain\"");
    expect_error("range key steps", &text, line, "steps", "count");
}

#[test]
fn non_integer_count() {
    let text = replace_line(
        BASE,
        "\"actuator.skyhook_gain\"",
        "\"actuator.skyhook_gain\" = { start = 0.0, stop = 3000.0, count = 2.5 }",
    );
    let line = line_of(&text, "\"actuator.skyhook_gain\"");
    expect_error(
        "count = 2.5",
        &text,
        line,
        "actuator.skyhook_gain",
        "integer",
    );
}

#[test]
fn non_positive_speed() {
    let text = replace_line(BASE, "speed", "speed = 0.0");
    let line = line_of(&text, "speed");
    expect_error("speed = 0", &text, line, "road.speed", "[1e-3, 1e3] m/s");
}

#[test]
fn unknown_road_kind() {
    let text = replace_line(BASE, "kind", "kind = \"gravel\"");
    let line = line_of(&text, "kind");
    expect_error("kind gravel", &text, line, "road.kind", "iso8608");
}

#[test]
fn multi_line_values_and_crlf_do_not_shift_lines() {
    // A multi-line array and a multi-line string before the error, and
    // Windows line endings.
    let text = replace_line(
        BASE,
        "description",
        "description = \"\"\"\nline one\nline two\n\"\"\"",
    );
    let text = replace_line(
        &text,
        "\"actuator.motor_constant\"",
        "\"actuator.motor_constant\" = [\n  150.0,\n  209.6,\n]",
    );
    let text = replace_line(
        &text,
        "\"actuator.skyhook_gain\"",
        "\"actuator.skyhok\" = [0.0]",
    );
    let line = line_of(&text, "\"actuator.skyhok\"");
    expect_error(
        "multi-line",
        &text,
        line,
        "actuator.skyhok",
        "actuator.skyhook_gain",
    );
    let crlf = text.replace('\n', "\r\n");
    expect_error(
        "crlf",
        &crlf,
        line,
        "actuator.skyhok",
        "actuator.skyhook_gain",
    );
}

#[test]
fn missing_study_file() {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("nope.toml");
    let out = dir.path().join("out");
    let output = Command::new(env!("CARGO_BIN_EXE_regenopt"))
        .arg("run")
        .arg(&study)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "stderr: {stderr}");
    assert!(lines[0].contains("nope.toml"), "stderr: {stderr}");
    assert_no_output(&out, "missing study file");
}

#[test]
fn duplicate_key() {
    // DESIGN.md §6: the error must name the key (and its line).
    let text = insert_before(BASE, "unsprung_mass", "sprung_mass = 290.0");
    let lines: Vec<usize> = text
        .lines()
        .enumerate()
        .filter(|(_, l)| l.starts_with("sprung_mass"))
        .map(|(i, _)| i + 1)
        .collect();
    assert_eq!(lines.len(), 2);
    expect_error(
        "duplicate sprung_mass",
        &text,
        lines[1],
        "sprung_mass",
        "duplicate",
    );
}

#[test]
fn missing_section() {
    // A missing section has no line; the message must still be one line
    // naming it, and nothing is written.
    let mut text = String::new();
    let mut skipping = false;
    for l in BASE.lines() {
        if l.starts_with('[') {
            skipping = l == "[actuator]";
        }
        if !skipping {
            text.push_str(l);
            text.push('\n');
        }
    }
    assert!(!text.contains("motor_constant ="));
    let o = run_study(&text);
    assert!(!o.success, "study without [actuator] accepted");
    let lines: Vec<&str> = o.stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "stderr:\n{}", o.stderr);
    assert!(lines[0].contains("actuator"), "{}", lines[0]);
    assert!(lines[0].contains("missing"), "{}", lines[0]);
    assert!(
        lines[0].contains(&o.study.display().to_string()),
        "{}",
        lines[0]
    );
    assert_no_output(&o.out, "missing section");
}

// ---------------------------------------------------------------------------
// Issue 10: inputs that passed validation and then crashed, hung or were
// silently mis-read. Each is a study error naming the key and the allowed
// range.
// ---------------------------------------------------------------------------

/// BASE on a w = 2.1 road (a fitted filter) with `extra` lines in [road].
fn fractional_road(extra: &str) -> String {
    let text = replace_line(BASE, "waviness", "waviness = 2.1");
    insert_before(&text, "[grid]", extra)
}

#[test]
fn road_band_out_of_range_or_of_the_wrong_length() {
    let text = fractional_road("band = [1e-300, 1e300]\n");
    let line = line_of(&text, "band =");
    expect_error("band 1e-300..1e300", &text, line, "road.band", "1e-8");

    let text = fractional_road("band = [1e-3, 1e2, 7.0]\n");
    let line = line_of(&text, "band =");
    expect_error("3-value band", &text, line, "road.band", "two numbers");
}

#[test]
fn sections_per_decade_and_speed_out_of_range() {
    let text = fractional_road("sections_per_decade = 1e15\n");
    let line = line_of(&text, "sections_per_decade");
    expect_error(
        "sections 1e15",
        &text,
        line,
        "road.sections_per_decade",
        "(0, 50]",
    );

    let text = replace_line(&fractional_road(""), "speed", "speed = 1e-310");
    let line = line_of(&text, "speed");
    expect_error("speed 1e-310", &text, line, "road.speed", "[1e-3, 1e3]");

    let text = replace_line(BASE, "speed", "speed = 1e9");
    let line = line_of(&text, "speed");
    expect_error("speed 1e9", &text, line, "road.speed", "[1e-3, 1e3]");
}

#[test]
fn huge_range_counts_are_refused() {
    for count in ["1000000000000", "9223372036854775807"] {
        let text = replace_line(
            BASE,
            "\"actuator.skyhook_gain\"",
            &format!(
                "\"actuator.skyhook_gain\" = {{ start = 0.0, stop = 3000.0, count = {count} }}"
            ),
        );
        let line = line_of(&text, "\"actuator.skyhook_gain\"");
        expect_error(
            &format!("count {count}"),
            &text,
            line,
            "grid.actuator.skyhook_gain.count",
            "[1, 10000000]",
        );
    }
}

#[test]
fn grid_sizes_that_overflow_or_exceed_the_maximum_name_axes_and_product() {
    // Four axes of 65 536 values: 2^64 points (wrapped to 0 before).
    let axis = |key: &str| format!("\"{key}\" = {{ start = 1.0, stop = 2.0, count = 65536 }}");
    let grid = [
        axis("actuator.motor_constant"),
        axis("actuator.load_resistance"),
        axis("actuator.skyhook_gain"),
        axis("vehicle.sprung_mass"),
    ]
    .join("\n");
    let head = &BASE[..BASE.find("[grid]").unwrap()];
    let text = format!("{head}[grid]\n{grid}\n");
    let line = line_of(&text, "[grid]");
    let o = run_study(&text);
    expect_error("2^64 points", &text, line, "grid", "18446744073709551616");
    assert!(
        o.stderr.contains("vehicle.sprung_mass (65536)"),
        "{}",
        o.stderr
    );

    // 2^64 + 4 points (wrapped to 4 before): 2^64 + 4 = 20 * 5581 * 8681 *
    // 49477 * 384773, five axes each within the per-axis limit.
    let sizes = [
        ("actuator.motor_constant", 20),
        ("actuator.load_resistance", 5581),
        ("actuator.coil_resistance", 8681),
        ("actuator.skyhook_gain", 49477),
        ("vehicle.sprung_mass", 384773),
    ];
    assert_eq!(
        sizes.iter().map(|(_, n)| *n as u128).product::<u128>(),
        (1u128 << 64) + 4
    );
    let grid = sizes
        .iter()
        .map(|(k, n)| format!("\"{k}\" = {{ start = 1.0, stop = 2.0, count = {n} }}"))
        .collect::<Vec<_>>()
        .join("\n");
    let text = format!("{head}[grid]\n{grid}\n");
    let line = line_of(&text, "[grid]");
    expect_error(
        "2^64 + 4 points",
        &text,
        line,
        "grid",
        "18446744073709551620",
    );
}

#[test]
fn constraints_nested_beyond_the_limit_are_refused() {
    let deep = format!(
        "{}travel_rms{} <= 0.1",
        "(".repeat(30_000),
        ")".repeat(30_000)
    );
    let text = format!(
        "{BASE}\n[objectives]\na_rms = \"minimize\"\npower_mean = \"maximize\"\n\n[constraints]\ntravel = \"{deep}\"\n"
    );
    let line = line_of(&text, "travel =");
    expect_error(
        "30 000 parentheses",
        &text,
        line,
        "constraints.travel",
        "nested too deeply",
    );
}

#[test]
fn run_rejects_unknown_keys_in_schedule() {
    let text = format!("{BASE}\n[schedule]\nspeeds = [20.0]\nbogus_key = 1\n");
    let line = line_of(&text, "bogus_key");
    expect_error(
        "[schedule] unknown key",
        &text,
        line,
        "schedule.bogus_key",
        "",
    );
}

#[test]
fn a_newline_inside_a_study_string_still_gives_one_line() {
    let text = replace_line(BASE, "kind", "kind = \"iso\\n8608\"");
    let line = line_of(&text, "kind =");
    expect_error(
        "newline in road.kind",
        &text,
        line,
        "road.kind",
        "iso\\n8608",
    );
}
