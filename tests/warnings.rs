//! Warnings (issue 13 item 4) fire on studies built to trigger them, with
//! figures checked against references computed here, and stay silent on
//! studies (and bundled studies) where they do not apply.

mod common_run;

use common_run::*;
use std::path::Path;
use std::process::Command;

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    (
        header,
        lines
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect(),
    )
}

fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no {name}"))
}

/// The warning lines of a run's stderr.
fn warnings_of(err: &str) -> Vec<&str> {
    err.lines().filter(|l| l.starts_with("warning [")).collect()
}

fn run_ok(dir: &Path, text: &str) -> (std::path::PathBuf, String) {
    let path = write_study(dir, "s.toml", text);
    let out = dir.join("out");
    let o = run(&path, &out, &[]);
    assert_success(&o, "run");
    (out, stderr_of(&o))
}

#[test]
fn an_optimum_on_the_grid_edge_names_the_axis_and_the_way_to_extend_it() {
    // Comfort improves with skyhook gain: the best a_w_rms is at the top of
    // the c_sky axis. Travel shrinks with damping: the least travel_rms is
    // at the smallest R.
    let tmp = tempfile::tempdir().unwrap();
    let grid = "\"actuator.load_resistance\" = { start = 5.0, stop = 200.0, count = 8, scale = \"log\" }\n\"actuator.skyhook_gain\" = [0.0, 500.0, 1000.0]";
    let text = study_text("edge", 280.0, grid).replace(
        "weighted_acceleration = false",
        "weighted_acceleration = true",
    ) + "\n[objectives]\na_w_rms = \"minimize\"\ntravel_rms = \"minimize\"\n";
    let (out, err) = run_ok(tmp.path(), &text);
    let w = warnings_of(&err);
    assert!(
        w.iter().any(|l| l.contains("the lowest a_w_rms")
            && l.contains("actuator.skyhook_gain = 1000, the upper end")
            && l.contains("extend the axis above 1000")),
        "{err}"
    );
    assert!(
        w.iter().any(|l| l.contains("the lowest travel_rms")
            && l.contains("actuator.load_resistance = 5, the lower end")
            && l.contains("extend the axis below 5")),
        "{err}"
    );
    // The same warnings in the report.
    let o = Command::new(bin())
        .arg("report")
        .arg(&out)
        .output()
        .unwrap();
    assert_success(&o, "report");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        html.contains("extend the axis above 1000"),
        "report shows the warning"
    );
}

#[test]
fn an_interior_optimum_gives_no_boundary_warning() {
    // a_w_rms against R without skyhook has its minimum inside 10..500 ohm
    // (overview of the quickstart); c_sky = 0 is the physical lower end.
    let tmp = tempfile::tempdir().unwrap();
    let grid = "\"actuator.load_resistance\" = { start = 10.0, stop = 500.0, count = 15, scale = \"log\" }\n\"actuator.skyhook_gain\" = [0.0]";
    let text = study_text("interior", 280.0, grid).replace(
        "weighted_acceleration = false",
        "weighted_acceleration = true",
    ) + "\n[objectives]\na_w_rms = \"minimize\"\n";
    let (out, err) = run_ok(tmp.path(), &text);
    let (h, rows) = read_csv(&out.join("pareto.csv"));
    let r: f64 = rows[0][col(&h, "actuator.load_resistance")]
        .parse()
        .unwrap();
    assert!(r > 10.0 && r < 500.0, "the optimum is interior: {r}");
    assert!(!err.contains("grid-boundary"), "{err}");
}

/// Φ(x) by Simpson's rule on the normal density (independent of the
/// library's erfc).
fn phi(x: f64) -> f64 {
    let (a, n) = (-12.0f64, 200_000);
    let h = (x - a) / n as f64;
    let f = |t: f64| (-t * t / 2.0).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let mut s = f(a) + f(x);
    for i in 1..n {
        s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

#[test]
fn tire_liftoff_is_flagged_with_the_gaussian_probability() {
    let tmp = tempfile::tempdir().unwrap();
    let grid = "\"actuator.load_resistance\" = [5.0, 30.0, 200.0]";
    let text = study_text("rough", 280.0, grid).replace("class = \"C\"", "class = \"E\"");
    let (out, err) = run_ok(tmp.path(), &text);
    let (h, rows) = read_csv(&out.join("points.csv"));
    let ratios: Vec<f64> = rows
        .iter()
        .map(|r| r[col(&h, "tire_load_ratio")].parse().unwrap())
        .collect();
    let flagged = ratios.iter().filter(|r| phi(-1.0 / **r) > 1.35e-3).count();
    assert!(flagged > 0);
    let worst = ratios.iter().copied().fold(0.0, f64::max);
    let line = warnings_of(&err)
        .into_iter()
        .find(|l| l.contains("[liftoff]"))
        .unwrap_or_else(|| panic!("{err}"));
    assert!(
        line.contains(&format!("{flagged} of 3 stable rows")),
        "{line}"
    );
    let p: f64 = line
        .split("worst P = ")
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (p - phi(-1.0 / worst)).abs() <= 1e-3 * p,
        "{p} vs {}",
        phi(-1.0 / worst)
    );
    // A smooth road: silent.
    let tmp = tempfile::tempdir().unwrap();
    let text = study_text("smooth", 280.0, grid).replace("class = \"C\"", "class = \"A\"");
    let (_, err) = run_ok(tmp.path(), &text);
    assert!(!err.contains("[liftoff]"), "{err}");
}

#[test]
fn a_liftoff_probability_column_is_used_when_present() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("dir");
    std::fs::create_dir(&dir).unwrap();
    // tire_load_ratio says no lift-off; the (model's) probability column
    // says otherwise for one row.
    std::fs::write(
        dir.join("points.csv"),
        "x,stable,status,tire_load_ratio,liftoff_probability\n1.0,true,ok,0.1,0.0\n2.0,true,ok,0.1,0.02\n3.0,false,unstable,,\n",
    )
    .unwrap();
    let o = Command::new(bin())
        .arg("report")
        .arg(&dir)
        .output()
        .unwrap();
    assert_success(&o, "report");
    let err = stderr_of(&o);
    assert!(
        err.contains("1 of 2 stable rows")
            && err.contains("worst P = 0.02")
            && err.contains("x=2.0"),
        "{err}"
    );
}

#[test]
fn constraints_that_exclude_everything_are_counted_one_by_one() {
    let tmp = tempfile::tempdir().unwrap();
    let grid =
        "\"actuator.load_resistance\" = { start = 5.0, stop = 200.0, count = 10, scale = \"log\" }";
    let text = study_text("tight", 280.0, grid)
        + "\n[objectives]\npower_mean = \"maximize\"\n\n[constraints]\nholding = \"tire_load_ratio <= 0.15\"\ntravel = \"travel_rms <= 0.01\"\n";
    let (out, err) = run_ok(tmp.path(), &text);
    let (h, rows) = read_csv(&out.join("points.csv"));
    let v = |r: &Vec<String>, n: &str| -> f64 { r[col(&h, n)].parse().unwrap() };
    let holding = rows
        .iter()
        .filter(|r| v(r, "tire_load_ratio") > 0.15)
        .count();
    let travel = rows.iter().filter(|r| v(r, "travel_rms") > 0.01).count();
    assert!(
        rows.iter()
            .all(|r| v(r, "tire_load_ratio") > 0.15 || v(r, "travel_rms") > 0.01),
        "the test needs an empty feasible set"
    );
    let line = warnings_of(&err)
        .into_iter()
        .find(|l| l.contains("[constraints]"))
        .unwrap_or_else(|| panic!("{err}"));
    assert!(
        line.contains(&format!(
            "holding (tire_load_ratio <= 0.15) excludes {holding}"
        )),
        "{line}"
    );
    assert!(
        line.contains(&format!("travel (travel_rms <= 0.01) excludes {travel}")),
        "{line}"
    );
    assert!(line.contains("none of the 10 stable rows"), "{line}");
    // A feasible study: silent.
    let tmp = tempfile::tempdir().unwrap();
    let text = study_text("loose", 280.0, grid) + "\n[objectives]\npower_mean = \"maximize\"\n\n[constraints]\nholding = \"tire_load_ratio <= 0.9\"\n";
    let (_, err) = run_ok(tmp.path(), &text);
    assert!(!err.contains("[constraints]"), "{err}");
}

fn schedule_study(smoothing: &str, max_step: Option<&str>) -> String {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/schedule-smooth-highway.toml"),
    )
    .unwrap();
    let mut out = String::new();
    for line in text.lines() {
        if line.starts_with("smoothing =") {
            out.push_str(&format!("smoothing = {smoothing}\n"));
        } else if line.starts_with("max_step =") {
            if let Some(m) = max_step {
                out.push_str(&format!("max_step = {m}\n"));
            }
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

fn schedule(dir: &Path, text: &str) -> (std::path::PathBuf, String) {
    std::fs::create_dir_all(dir).unwrap();
    let path = write_study(dir, "s.toml", text);
    let out = dir.join("out");
    let o = Command::new(bin())
        .arg("schedule")
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_success(&o, "schedule");
    (out, stderr_of(&o))
}

#[test]
fn the_schedule_refinement_loss_per_band_is_reported_and_flagged() {
    let tmp = tempfile::tempdir().unwrap();
    // λ = 0 and no rate limit: the refined values are the per-band optima,
    // so their outputs are J*_b.
    let (free, err) = schedule(&tmp.path().join("free"), &schedule_study("0.0", None));
    assert!(!err.contains("[schedule-loss]"), "nothing lost: {err}");
    let (fh, frows) = read_csv(&free.join("schedule.csv"));
    // A tight rate limit: some bands lose.
    let (tight, err) = schedule(
        &tmp.path().join("tight"),
        &schedule_study("0.01", Some("0.1")),
    );
    let (th, trows) = read_csv(&tight.join("schedule.csv"));
    let (lh, lrows) = read_csv(&tight.join("schedule_loss.csv"));
    assert_eq!(lrows.len(), trows.len());
    let mut flagged = 0;
    for ((f, t), l) in frows.iter().zip(&trows).zip(&lrows) {
        let j_opt: f64 = f[col(&fh, "power_mean")].parse().unwrap();
        let j: f64 = t[col(&th, "power_mean")].parse().unwrap();
        let expected = (j_opt - j) / j_opt.abs();
        let got: f64 = l[col(&lh, "loss_fraction")].parse().unwrap();
        assert!(
            (got - expected).abs() <= 1e-9,
            "band {}: loss {got} vs {expected}",
            l[2]
        );
        if expected > 0.10 {
            flagged += 1;
            assert!(err.contains(&format!("{}–{} Hz", l[2], l[3])), "{err}");
        }
    }
    assert!(
        flagged > 0,
        "the test needs a band that loses more than 10 %"
    );
    assert!(err.contains(&format!("in {flagged} band(s)")), "{err}");
}

#[test]
fn bundled_studies_get_only_the_warnings_that_apply() {
    let studies = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
    let tmp = tempfile::tempdir().unwrap();
    // pareto-quickstart: its front meets tire_load_ratio <= 0.333, so no
    // lift-off; its constraints leave 926 rows; the optima that sit on the
    // grid's edge are named.
    let out = tmp.path().join("pq");
    let o = run(&studies.join("pareto-quickstart.toml"), &out, &[]);
    assert_success(&o, "pareto-quickstart");
    let err = stderr_of(&o);
    assert!(
        !err.contains("[liftoff]") && !err.contains("[constraints]"),
        "{err}"
    );
    assert!(
        err.contains(
            "[grid-boundary]: the highest power_mean lies at actuator.load_resistance = 200"
        ),
        "{err}"
    );
    // paper-smooth-highway: no objectives, a smooth road: nothing.
    let out = tmp.path().join("psh");
    let o = run(&studies.join("paper-smooth-highway.toml"), &out, &[]);
    assert_success(&o, "paper-smooth-highway");
    assert!(warnings_of(&stderr_of(&o)).is_empty(), "{}", stderr_of(&o));
    // duty-cycle: its front meets the holding limit on the worst road.
    let out = tmp.path().join("dc");
    let o = run(&studies.join("duty-cycle.toml"), &out, &[]);
    assert_success(&o, "duty-cycle");
    let err = stderr_of(&o);
    assert!(
        !err.contains("[liftoff]") && !err.contains("[constraints]"),
        "{err}"
    );
}
