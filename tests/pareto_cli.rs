//! Pareto fronts through the command line (issue 4): a study with
//! `[objectives]`, `[constraints]` and `[baseline]` run end to end writes
//! `pareto.csv` (checked against a brute-force front of its `points.csv`)
//! and `pareto.svg`; `regenopt pareto` on `points.csv` writes the same
//! front; shards + merge write the same files as a single run; `--refine`
//! adds feasible rows that dominate grid front points; errors are one line
//! with exit code 2 and nothing written.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const STUDY: &str = r#"name = "pareto-test"

[vehicle]
sprung_mass = 280.0
unsprung_mass = 28.0
suspension_stiffness = 16000.0
tire_stiffness = 128000.0

[actuator]
motor_constant = 209.6
coil_resistance = 0.5
load_resistance = 35.0

[road]
kind = "iso8608"
class = "B"
speed = 30.0

[grid]
"actuator.motor_constant" = [150.0, 250.0]
"actuator.load_resistance" = { start = 5.0, stop = 200.0, count = 10, scale = "log" }
"actuator.skyhook_gain" = { start = 0.0, stop = 3000.0, count = 6 }

[baseline]
"actuator.skyhook_gain" = 0.0

[objectives]
a_w_rms = "minimize"
power_mean = "maximize"
tire_load_ratio = "minimize"

[constraints]
holding = "tire_load_ratio <= 0.333"
travel = "travel_rms * 3 <= 0.0254"
self_powered = "power_mean >= 0"
comfort = "a_w_rms <= 1.05 * baseline.a_w_rms"
"#;

mod common_run;
use common_run::{assert_refused as refused, bin, run, stderr_of, write_study as write_named};

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().expect("temporary directory")
}

fn write_study(dir: &Path, text: &str) -> PathBuf {
    write_named(dir, "study.toml", text)
}

/// Asserts success; returns stderr (the summary lines).
fn ok(o: &Output, what: &str) -> String {
    common_run::assert_success(o, what);
    stderr_of(o)
}

fn read_text(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

struct Table {
    header: Vec<String>,
    lines: Vec<String>,
}

impl Table {
    fn parse(text: &str) -> Table {
        let mut it = text.lines();
        let header = it.next().unwrap().split(',').map(str::to_string).collect();
        Table {
            header,
            lines: it.map(str::to_string).collect(),
        }
    }
    fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }
    fn num(&self, line: &str, name: &str) -> Option<f64> {
        line.split(',').nth(self.col(name)).unwrap().parse().ok()
    }
}

const OBJ: [(&str, bool); 3] = [
    ("a_w_rms", false),
    ("power_mean", true),
    ("tire_load_ratio", false),
];

/// Objectives in minimisation form.
fn minform(t: &Table, line: &str) -> Vec<f64> {
    OBJ.iter()
        .map(|(c, max)| {
            let v = t.num(line, c).unwrap();
            if *max {
                -v
            } else {
                v
            }
        })
        .collect()
}

fn weakly_better(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x <= y)
}

/// `a` dominates `b` (minimisation form): no worse in every objective and
/// strictly better in one.
fn dominates(a: &[f64], b: &[f64]) -> bool {
    weakly_better(a, b) && a.iter().zip(b).any(|(x, y)| x < y)
}

/// The grid columns of a row, as text (the values `points.csv` wrote).
fn grid_point(t: &Table, line: &str) -> Vec<String> {
    let fields: Vec<&str> = line.split(',').collect();
    GRID_KEYS
        .iter()
        .map(|k| fields[t.col(k)].to_string())
        .collect()
}

const GRID_KEYS: [&str; 3] = [
    "actuator.motor_constant",
    "actuator.load_resistance",
    "actuator.skyhook_gain",
];

fn baseline_a_w(dir: &Path) -> String {
    let text = read_text(&dir.join("pareto.toml"));
    let section = text.split("[baseline]").nth(1).expect("a [baseline] table");
    section
        .lines()
        .find_map(|l| l.strip_prefix("a_w_rms = "))
        .expect("baseline a_w_rms")
        .trim()
        .to_string()
}

fn feasible(t: &Table, line: &str, baseline: f64) -> bool {
    let v = |c| t.num(line, c);
    line.split(',').nth(t.col("stable")).unwrap() == "true"
        && v("tire_load_ratio").unwrap() <= 0.333
        && v("travel_rms").unwrap() * 3.0 <= 0.0254
        && v("power_mean").unwrap() >= 0.0
        && v("a_w_rms").unwrap() <= 1.05 * baseline
}

#[test]
fn run_writes_the_exact_front_and_its_picture() {
    let dir = tmp();
    let study = write_study(dir.path(), STUDY);
    let out = dir.path().join("run");
    let err = ok(&run(&study, &out, &[]), "run");
    assert!(err.contains("pareto front: "), "summary: {err}");
    for needle in [
        "lowest a_w_rms",
        "highest power_mean",
        "lowest tire_load_ratio",
        "knee",
        "actuator.load_resistance=",
    ] {
        assert!(err.contains(needle), "summary lacks {needle}: {err}");
    }
    let points = Table::parse(&read_text(&out.join("points.csv")));
    let front_text = read_text(&out.join("pareto.csv"));
    let front = Table::parse(&front_text);
    assert_eq!(front.header, points.header, "same columns as points.csv");
    // Brute force over points.csv.
    let b: f64 = baseline_a_w(&out).parse().unwrap();
    let ok_rows: Vec<usize> = (0..points.lines.len())
        .filter(|&i| feasible(&points, &points.lines[i], b))
        .collect();
    assert!(
        ok_rows.len() > 10 && ok_rows.len() < points.lines.len(),
        "constraints should bind"
    );
    let mut want: Vec<usize> = ok_rows
        .iter()
        .copied()
        .filter(|&i| {
            let fi = minform(&points, &points.lines[i]);
            !ok_rows.iter().any(|&j| {
                let fj = minform(&points, &points.lines[j]);
                j != i && weakly_better(&fj, &fi) && (fj != fi || j < i)
            })
        })
        .collect();
    want.sort_by(|&a, &b| {
        let (fa, fb) = (
            minform(&points, &points.lines[a]),
            minform(&points, &points.lines[b]),
        );
        fa.partial_cmp(&fb).unwrap().then(a.cmp(&b))
    });
    let want_lines: Vec<&String> = want.iter().map(|&i| &points.lines[i]).collect();
    let got_lines: Vec<&String> = front.lines.iter().collect();
    assert_eq!(
        got_lines, want_lines,
        "pareto.csv = brute-force front, sorted by a_w_rms"
    );
    // The summary's counts, from points.csv: unstable rows, and stable rows
    // that fail a constraint.
    let stable = points.col("stable");
    let unstable = points
        .lines
        .iter()
        .filter(|l| l.split(',').nth(stable) == Some("false"))
        .count();
    let infeasible = points.lines.len() - unstable - ok_rows.len();
    assert!(infeasible > 0);
    let summary_front = format!(
        "pareto front: {} of {} rows (excluded: {unstable} unstable, {infeasible} infeasible)",
        want.len(),
        points.lines.len()
    );
    assert!(err.contains(&summary_front), "{err}");
    // The picture: SVG text, both projections, axis labels with units, baseline.
    let svg = read_text(&out.join("pareto.svg"));
    assert!(svg.starts_with("<svg"), "an SVG document");
    for needle in [
        "a_w_rms — Wk-weighted RMS body acceleration (m/s²)",
        "power_mean — mean harvested power (W)",
        "tire_load_ratio — dynamic / static tire load (–)",
        "baseline design",
        "power_mean vs a_w_rms",
        "tire_load_ratio vs a_w_rms",
    ] {
        assert!(svg.contains(needle), "pareto.svg lacks {needle:?}");
    }
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".partial"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");

    // `regenopt pareto` on points.csv with the same selection: same bytes.
    let other = dir.path().join("cli");
    std::fs::create_dir(&other).unwrap();
    let baseline = baseline_a_w(&out);
    let o = Command::new(bin())
        .arg("pareto")
        .arg(out.join("points.csv"))
        .args([
            "--min",
            "a_w_rms",
            "--max",
            "power_mean",
            "--min",
            "tire_load_ratio",
        ])
        .args([
            "--where",
            "tire_load_ratio <= 0.333",
            "--where",
            "travel_rms * 3 <= 0.0254",
        ])
        .args(["--where", "power_mean >= 0"])
        .args(["--where", &format!("a_w_rms <= 1.05 * {baseline}")])
        .arg("--out")
        .arg(other.join("front.csv"))
        .output()
        .unwrap();
    let err = ok(&o, "pareto");
    assert!(err.contains(&summary_front), "{err}");
    assert_eq!(
        read_text(&other.join("front.csv")),
        front_text,
        "regenopt pareto = the run's pareto.csv"
    );
    let svg = read_text(&other.join("front.svg"));
    assert!(svg.contains("power_mean — mean harvested power (W)"));

    // Objective order matters (the first sorts the file): comma lists work.
    let o = Command::new(bin())
        .arg("pareto")
        .arg(out.join("points.csv"))
        .args(["--max", "power_mean", "--min", "a_w_rms,tire_load_ratio"])
        .arg("--out")
        .arg(other.join("by_power.csv"))
        .output()
        .unwrap();
    ok(&o, "pareto by power");
    let t = Table::parse(&read_text(&other.join("by_power.csv")));
    let powers: Vec<f64> = t
        .lines
        .iter()
        .map(|l| t.num(l, "power_mean").unwrap())
        .collect();
    assert!(
        powers.windows(2).all(|w| w[0] >= w[1]),
        "sorted by power_mean, best first"
    );
}

#[test]
fn shards_and_merge_write_the_same_front_as_a_single_run() {
    let dir = tmp();
    let study = write_study(dir.path(), STUDY);
    let single = dir.path().join("single");
    ok(&run(&study, &single, &[]), "single run");
    let mut shards = Vec::new();
    for k in 1..=3 {
        let d = dir.path().join(format!("shard{k}"));
        ok(&run(&study, &d, &["--shard", &format!("{k}/3")]), "shard");
        assert!(
            d.join("pareto.csv").exists(),
            "a shard writes its own front"
        );
        shards.push(d);
    }
    let merged = dir.path().join("merged");
    let o = Command::new(bin())
        .arg("merge")
        .args(shards.iter().rev())
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    let err = ok(&o, "merge");
    assert!(err.contains("pareto front: "), "{err}");
    for f in ["points.csv", "pareto.csv", "pareto.svg", "pareto.toml"] {
        assert_eq!(
            read_text(&merged.join(f)),
            read_text(&single.join(f)),
            "{f} differs after merge"
        );
    }

    // Shards whose selections differ are refused before anything is written.
    let other = write_named(
        dir.path(),
        "other.toml",
        &STUDY.replace("a_w_rms = \"minimize\"", "a_rms = \"minimize\""),
    );
    let odd = dir.path().join("odd3");
    ok(&run(&other, &odd, &["--shard", "3/3"]), "odd shard");
    let out = dir.path().join("merged2");
    let o = Command::new(bin())
        .arg("merge")
        .arg(&shards[0])
        .arg(&shards[1])
        .arg(&odd)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let e = refused(&o, "merge of different selections");
    assert!(e.contains("select different Pareto fronts"), "{e}");
    assert!(!out.join("points.csv").exists());
}

#[test]
fn refine_adds_feasible_off_grid_rows_that_dominate_grid_front_points() {
    let dir = tmp();
    let study = write_study(dir.path(), STUDY);
    let plain = dir.path().join("plain");
    ok(&run(&study, &plain, &[]), "run");
    let refined = dir.path().join("refined");
    let err = ok(&run(&study, &refined, &["--refine", "6"]), "run --refine");
    assert!(err.contains("refined 6 front points"), "{err}");
    let grid_front = Table::parse(&read_text(&plain.join("pareto.csv")));
    let t = Table::parse(&read_text(&refined.join("pareto.csv")));
    assert_eq!(t.header.last().unwrap(), "refined");
    assert_eq!(
        &t.header[..t.header.len() - 1],
        grid_front.header.as_slice()
    );
    let b: f64 = baseline_a_w(&plain).parse().unwrap();
    let points = Table::parse(&read_text(&plain.join("points.csv")));
    let grid: std::collections::HashSet<Vec<String>> = points
        .lines
        .iter()
        .map(|l| grid_point(&points, l))
        .collect();
    let kept_grid_rows: Vec<&str> = t
        .lines
        .iter()
        .filter_map(|l| l.strip_suffix(",false"))
        .collect();
    let mut n_refined = 0;
    for line in &t.lines {
        let (row, flag) = line.rsplit_once(',').unwrap();
        match flag {
            "false" => assert!(
                grid_front.lines.iter().any(|l| l == row),
                "grid rows come from the grid front"
            ),
            "true" => {
                n_refined += 1;
                assert!(
                    feasible(&grid_front, row, b),
                    "refined row infeasible: {row}"
                );
                // It strictly dominates a grid front point (its start),
                // which has left the front.
                let f = minform(&grid_front, row);
                let dominated: Vec<&String> = grid_front
                    .lines
                    .iter()
                    .filter(|l| dominates(&f, &minform(&grid_front, l)))
                    .collect();
                assert!(
                    !dominated.is_empty(),
                    "a refined row strictly dominates a grid front point: {row}"
                );
                for l in dominated {
                    assert!(!kept_grid_rows.contains(&l.as_str()), "{l} kept");
                }
                // Off the grid, inside its box.
                assert!(
                    !grid.contains(&grid_point(&grid_front, row)),
                    "a refined row is a grid point: {row}"
                );
                let x = grid_front.num(row, "actuator.load_resistance").unwrap();
                assert!((5.0..=200.0).contains(&x));
            }
            other => panic!("refined = {other}"),
        }
    }
    assert!(
        n_refined >= 1,
        "refinement should improve some front point:\n{err}"
    );
}

#[test]
fn errors_are_one_line_and_write_nothing() {
    let dir = tmp();
    let study = write_study(dir.path(), STUDY);
    let out = dir.path().join("run");
    ok(&run(&study, &out, &[]), "run");
    let points = out.join("points.csv");
    let target = dir.path().join("f.csv");
    let pareto = |args: &[&str]| {
        Command::new(bin())
            .arg("pareto")
            .args(args)
            .arg("--out")
            .arg(&target)
            .output()
            .unwrap()
    };
    let p = points.to_str().unwrap();

    let e = refused(
        &pareto(&[p, "--min", "a_w_rms", "--max", "power"]),
        "unknown column",
    );
    assert!(
        e.contains("--max power: unknown column \"power\" (columns: actuator.motor_constant,"),
        "{e}"
    );
    let e = refused(&pareto(&[p]), "no objectives");
    assert!(e.contains("no objectives"), "{e}");
    let e = refused(
        &pareto(&[p, "--min", "a_w_rms", "--where", "a_w_rms <= "]),
        "bad where",
    );
    assert!(
        e.contains(
            "--where: in \"a_w_rms <= \" at character 12: expected a number or a column name"
        ),
        "{e}"
    );
    let e = refused(
        &pareto(&[p, "--min", "a_w_rms", "--where", "travel <= 1"]),
        "where column",
    );
    assert!(e.contains("unknown column \"travel\""), "{e}");
    let e = refused(&pareto(&["nope.csv", "--min", "a_w_rms"]), "missing input");
    assert!(e.contains("nope.csv"), "{e}");
    assert!(
        !target.exists() && !dir.path().join("f.svg").exists(),
        "nothing written"
    );
    let o = Command::new(bin())
        .arg("pareto")
        .arg(p)
        .args(["--min", "a_w_rms", "--out"])
        .arg(dir.path().join("f.svg"))
        .output()
        .unwrap();
    refused(&o, "svg output");

    // Study errors name file, line and key; no directory is created.
    let bad = write_named(
        dir.path(),
        "bad1.toml",
        &STUDY.replace("power_mean = \"maximize\"", "power_mean = \"maximise it\""),
    );
    let never = dir.path().join("never");
    let e = refused(&run(&bad, &never, &[]), "bad sense");
    assert!(
        e.contains(
            "bad1.toml:29: key `objectives.power_mean`: expected \"minimize\" or \"maximize\""
        ),
        "{e}"
    );
    assert!(!never.exists());
    let bad = write_named(
        dir.path(),
        "bad2.toml",
        &STUDY.replace("travel_rms * 3 <= 0.0254", "travel_rms * 3 <= 0.0254)"),
    );
    let e = refused(&run(&bad, &never, &[]), "bad constraint");
    assert!(e.contains("bad2.toml:34: key `constraints.travel`: in \"travel_rms * 3 <= 0.0254)\" at character 25"), "{e}");
    assert!(!never.exists());
    let e = refused(
        &run(&study, &never, &["--refine", "3", "--shard", "1/2"]),
        "refine shard",
    );
    assert!(e.contains("--refine needs the whole front"), "{e}");
    let plain = write_named(
        dir.path(),
        "plain.toml",
        STUDY.split("[baseline]").next().unwrap(),
    );
    let e = refused(
        &run(&plain, &never, &["--refine", "3"]),
        "refine without objectives",
    );
    assert!(e.contains("no [objectives]"), "{e}");
    assert!(!never.exists());
}
