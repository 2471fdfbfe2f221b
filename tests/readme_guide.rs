//! The README's user guide is true: the quickstart writes the picture the
//! README shows (byte for byte), the worked design study prints the lines
//! the README quotes, the white-road ceilings it quotes follow from
//! k2 q / 2, and every command of its "Commands" block exists.

mod common_run;

use common_run::*;
use std::path::Path;
use std::process::Command;

fn manifest(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn readme() -> String {
    std::fs::read_to_string(manifest("README.md")).unwrap()
}

/// k2 q / 2 for an ISO 8608 level and speed (DESIGN.md §2).
fn ceiling(gq_n0: f64, speed: f64) -> f64 {
    let q = 2.0 * std::f64::consts::PI.powi(2) * gq_n0 * 0.1f64.powi(2) * speed;
    128_000.0 * q / 2.0
}

#[test]
fn the_quickstart_draws_the_readme_picture() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("q");
    let o = run(&manifest("studies/quickstart.toml"), &out, &[]);
    assert_success(&o, "quickstart");
    assert!(readme().contains("![the quickstart's overview.svg](docs/img/quickstart-overview.svg)"));
    assert_same_bytes(
        &std::fs::read(out.join("overview.svg")).unwrap(),
        &std::fs::read(manifest("docs/img/quickstart-overview.svg")).unwrap(),
        "docs/img/quickstart-overview.svg (regenerate it from the quickstart's overview.svg)",
    );
    assert!(
        stderr_of(&o).contains("warning [liftoff]"),
        "the README says the quickstart warns about lift-off"
    );
    // The README's quickstart `plot` and `report` commands.
    let text = readme();
    let plot = text
        .lines()
        .find(|l| l.starts_with("regenopt plot results/quickstart/points.csv"))
        .unwrap();
    assert!(plot.contains("--x actuator.load_resistance --y a_w_rms"));
    let o = Command::new(bin())
        .arg("plot")
        .arg(out.join("points.csv"))
        .args([
            "--x",
            "actuator.load_resistance",
            "--y",
            "a_w_rms",
            "--by",
            "actuator.motor_constant",
        ])
        .args(["--where", "actuator.skyhook_gain == 0", "--out"])
        .arg(out.join("comfort.svg"))
        .output()
        .unwrap();
    assert_success(&o, "README plot");
    let o = Command::new(bin())
        .arg("report")
        .arg(&out)
        .output()
        .unwrap();
    assert_success(&o, "README report");
    // Its ceiling: q and k2 q / 2 as quoted, and power_mean equals it.
    assert!(text.contains("`q = 2π² · 256e-6 · 0.1² · 30 = 1.52e-3 m²/s`"));
    let c = ceiling(256e-6, 30.0);
    assert_eq!(format!("{c:.1}"), "97.0");
    assert!(text.contains("ceiling is 97.0 W"));
    let csv = std::fs::read_to_string(out.join("points.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let pm = header.iter().position(|h| *h == "power_mean").unwrap();
    for line in csv.lines().skip(1) {
        let p: f64 = line.split(',').nth(pm).unwrap().parse().unwrap();
        assert!((p - c).abs() <= 1e-6 * c, "{p} vs {c}");
    }
}

#[test]
fn the_worked_design_study_prints_what_the_readme_quotes() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("dc");
    let o = run(&manifest("studies/duty-cycle.toml"), &out, &[]);
    assert_success(&o, "duty-cycle");
    let err = stderr_of(&o);
    let text = readme();
    let from = text.find("## A worked design study").unwrap();
    let section = &text[from..text[from..].find("## Commands").unwrap() + from];
    let block = section.split("```").nth(3).expect("the quoted run output");
    for line in block.lines().map(str::trim).filter(|l| !l.is_empty()) {
        assert!(
            err.lines().any(|l| l.trim() == line),
            "README line {line:?} not printed:\n{err}"
        );
    }
    // The study block in the README is the study file's.
    let study = std::fs::read_to_string(manifest("studies/duty-cycle.toml")).unwrap();
    let toml_block = section
        .split("```toml")
        .nth(1)
        .unwrap()
        .split("```")
        .next()
        .unwrap();
    for line in toml_block.lines().filter(|l| !l.trim().is_empty()) {
        assert!(
            study.lines().any(|s| s == line),
            "README study line {line:?} is not in studies/duty-cycle.toml"
        );
    }
    // The duty cycle's ceiling, mean level and speed; the front's power range.
    let (wg, ws) = ([0.5, 0.4, 0.1], [0.3, 0.7]);
    let (g, v) = ([16e-6, 64e-6, 256e-6], [15.0, 30.0]);
    let mut total = 0.0;
    for i in 0..3 {
        for j in 0..2 {
            total += wg[i] * ws[j] * ceiling(g[i], v[j]);
        }
    }
    let mean_g: f64 = (0..3).map(|i| wg[i] * g[i]).sum();
    let mean_v: f64 = (0..2).map(|j| ws[j] * v[j]).sum();
    assert!(section.contains(&format!("= {total:.1} W")), "{total}");
    assert!(section.contains(&format!(
        "mean\n   road level {:.1}e-6 m³, mean speed {mean_v:.1} m/s",
        mean_g * 1e6
    )));
    let front = std::fs::read_to_string(out.join("pareto.csv")).unwrap();
    let header: Vec<&str> = front.lines().next().unwrap().split(',').collect();
    let pm = header.iter().position(|h| *h == "power_mean_mean").unwrap();
    let powers: Vec<f64> = front
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(pm).unwrap().parse().unwrap())
        .collect();
    let (lo, hi) = powers
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), p| (a.min(*p), b.max(*p)));
    assert!(
        section.contains(&format!("harvests\n   {lo:.1}–{hi:.1} W")),
        "{lo} {hi}"
    );
    assert!(hi < total, "below the ceiling");
}

#[test]
fn every_command_of_the_readme_exists() {
    let text = readme();
    let from = text.find("## Commands").unwrap();
    let block = text[from..].split("```").nth(1).unwrap();
    for line in block.lines().filter(|l| l.starts_with("regenopt ")) {
        let cmd = line.split_whitespace().nth(1).unwrap();
        let o = Command::new(bin()).args([cmd, "--help"]).output().unwrap();
        assert!(o.status.success(), "regenopt {cmd} --help");
        let help = String::from_utf8_lossy(&o.stdout);
        for flag in line
            .split(|c: char| c.is_whitespace() || c == '[' || c == ']')
            .filter(|w| w.starts_with("--"))
        {
            assert!(help.contains(flag), "regenopt {cmd} has no {flag}");
        }
    }
    // The links of the user guide resolve.
    for doc in [
        "docs/physics.md",
        "docs/internals.md",
        "docs/validation.md",
        "docs/performance.md",
    ] {
        assert!(text.contains(&format!("({doc}")), "README links {doc}");
        assert!(manifest(doc).exists(), "{doc}");
    }
}
