//! `regenopt report DIR` (issue 13 item 3) without a browser: the page is
//! one self-contained, well-formed HTML document (no scripts, no external
//! resources, balanced elements, every SVG of DIR inlined once), with the
//! sections the issue lists. `scripts/report-check.sh` (CI) opens the same
//! pages in headless Chromium. Also `regenopt plot`.

mod common_run;

use common_run::*;
use std::path::Path;
use std::process::Command;

fn report(dir: &Path) -> String {
    let o = Command::new(bin()).arg("report").arg(dir).output().unwrap();
    assert_success(&o, "report");
    std::fs::read_to_string(dir.join("report.html")).unwrap()
}

/// Tags of the page in order (name, closing?), comments and text skipped.
fn tags(html: &str) -> Vec<(String, bool, String)> {
    let mut out = Vec::new();
    let mut rest = html;
    while let Some(i) = rest.find('<') {
        rest = &rest[i + 1..];
        let end = rest.find('>').expect("every tag is closed");
        let inner = &rest[..end];
        rest = &rest[end + 1..];
        if inner.starts_with('!') {
            continue;
        }
        let closing = inner.starts_with('/');
        let name: String = inner
            .trim_start_matches('/')
            .chars()
            .take_while(|c| c.is_alphanumeric())
            .collect::<String>()
            .to_lowercase();
        let self_closing = inner.ends_with('/');
        if !self_closing {
            out.push((name, closing, inner.to_string()));
        }
    }
    out
}

/// Asserts the page is well formed: void elements aside, every element
/// closes in order.
fn assert_balanced(html: &str) {
    const VOID: [&str; 4] = ["meta", "br", "img", "hr"];
    let mut stack: Vec<String> = Vec::new();
    for (name, closing, inner) in tags(html) {
        if VOID.contains(&name.as_str()) {
            continue;
        }
        if closing {
            let top = stack
                .pop()
                .unwrap_or_else(|| panic!("</{name}> closes nothing"));
            assert_eq!(top, name, "</{name}> closes <{top}>");
        } else {
            stack.push(name);
        }
        let _ = inner;
    }
    assert!(stack.is_empty(), "unclosed: {stack:?}");
}

fn assert_self_contained(html: &str) {
    assert!(html.starts_with("<!DOCTYPE html>\n<html lang=\"en\">"));
    assert!(html.contains("<meta charset=\"utf-8\">") && html.contains("<title>"));
    assert!(html.contains("<style>"), "inline CSS");
    let lower = html.to_lowercase();
    assert!(!lower.contains("<script"), "no scripts");
    assert!(!lower.contains("<link") && !lower.contains("<img") && !lower.contains("<iframe"));
    for attr in ["src=", "href="] {
        assert!(!lower.contains(attr), "no external resources ({attr})");
    }
    // The only URL is SVG's namespace name, which is never fetched.
    assert_eq!(
        lower.matches("http").count(),
        lower
            .matches("xmlns=\"http://www.w3.org/2000/svg\"")
            .count(),
        "no network"
    );
    assert!(
        !html.contains("<?xml"),
        "inlined SVG has no XML declaration"
    );
    assert_balanced(html);
}

#[test]
fn the_report_of_a_front_run_has_every_section_and_figure() {
    let tmp = tempfile::tempdir().unwrap();
    let studies = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
    let out = tmp.path().join("pq");
    assert_success(
        &run(&studies.join("pareto-quickstart.toml"), &out, &[]),
        "run",
    );
    let html = report(&out);
    assert_self_contained(&html);
    for id in ["summary", "warnings", "figures", "front", "study"] {
        assert!(
            html.contains(&format!("<section id=\"{id}\">")),
            "section {id}"
        );
    }
    // Every figure of DIR, inlined once.
    let svgs = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "svg")
        })
        .count();
    assert_eq!(svgs, 2, "pareto.svg and overview.svg");
    assert_eq!(html.matches("<svg").count(), svgs);
    assert_eq!(html.matches("<figcaption>").count(), svgs);
    // The front table: pareto.csv's rows (all 397), the knee highlighted.
    let front_rows = std::fs::read_to_string(out.join("pareto.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    assert_eq!(front_rows, 397);
    let front = html.split("<section id=\"front\">").nth(1).unwrap();
    let table = front.split("</table>").next().unwrap();
    assert_eq!(table.matches("<tr").count() - 1, MAX_ROWS.min(front_rows));
    assert_eq!(table.matches("<tr class=\"knee\">").count(), 1);
    assert!(front.contains("first 200 of 397 rows"));
    // The constraint counts and the study text.
    assert!(front.contains("<td>holding</td>"));
    assert!(html.contains("name = &quot;pareto-quickstart&quot;"));
    assert!(html.contains("2600 rows: 2600 ok"));
}

const MAX_ROWS: usize = 200;

#[test]
fn the_report_of_a_schedule_and_of_a_conditions_run() {
    let tmp = tempfile::tempdir().unwrap();
    let studies = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
    let out = tmp.path().join("sched");
    let o = Command::new(bin())
        .arg("schedule")
        .arg(studies.join("schedule-smooth-highway.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_success(&o, "schedule");
    let html = report(&out);
    assert_self_contained(&html);
    let s = html
        .split("<section id=\"schedule\">")
        .nth(1)
        .expect("schedule section");
    assert_eq!(
        s.split("</table>").next().unwrap().matches("<tr").count() - 1,
        5,
        "five bands"
    );
    assert!(s.contains("Refinement loss per band"));
    assert_eq!(html.matches("<svg").count(), 1, "schedule.svg");
    // A study with [conditions]: its designs and front over designs.
    let out = tmp.path().join("dc");
    assert_success(&run(&studies.join("duty-cycle.toml"), &out, &[]), "run");
    let html = report(&out);
    assert_self_contained(&html);
    assert!(html.contains("operating conditions"));
    assert!(html.contains("front over</dt><dd>designs.csv"));
}

#[test]
fn report_refuses_a_missing_directory_and_plot_draws_any_view() {
    let tmp = tempfile::tempdir().unwrap();
    let o = Command::new(bin())
        .arg("report")
        .arg(tmp.path().join("nope"))
        .output()
        .unwrap();
    assert!(assert_refused(&o, "report").contains("not a directory"));
    let studies = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
    let out = tmp.path().join("q");
    assert_success(&run(&studies.join("quickstart.toml"), &out, &[]), "run");
    assert!(out.join("overview.svg").exists(), "run writes a picture");
    let svg = tmp.path().join("p.svg");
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
        .arg(&svg)
        .output()
        .unwrap();
    assert_success(&o, "plot");
    let text = std::fs::read_to_string(&svg).unwrap();
    // One line per k_a (3), 40 points each (R), only c_sky = 0.
    assert_eq!(
        text.matches("<path d=\"M").count() - count_marker_paths(&text),
        3
    );
    assert!(
        stderr_of(&o).contains("plot: 120 of 840 rows"),
        "{}",
        stderr_of(&o)
    );
    for label in ["150", "209.6", "250"] {
        assert!(text.contains(&format!(">{label}</text>")), "legend {label}");
    }
    // Unknown columns suggest the closest.
    let o = Command::new(bin())
        .arg("plot")
        .arg(out.join("points.csv"))
        .args(["--x", "actuator.load_resistence", "--y", "a_w_rms", "--out"])
        .arg(tmp.path().join("e.svg"))
        .output()
        .unwrap();
    assert!(assert_refused(&o, "plot typo").contains("did you mean \"actuator.load_resistance\""));
    assert!(!tmp.path().join("e.svg").exists());
}

/// Marker shapes drawn as paths (triangles, diamonds, crosses, pluses)
/// have no stroke-dasharray or stroke-opacity; lines do.
fn count_marker_paths(svg: &str) -> usize {
    svg.split("<path d=\"M")
        .skip(1)
        .filter(|p| !p.split('>').next().unwrap().contains("stroke-opacity"))
        .count()
}

#[test]
fn a_harmonic_study_gets_response_vs_frequency_panels() {
    let tmp = tempfile::tempdir().unwrap();
    let grid = "\"road.frequency\" = { start = 0.5, stop = 20.0, count = 30, scale = \"log\" }\n\"actuator.load_resistance\" = [10.0, 50.0]";
    let text = study_text("harmonic", 280.0, grid).replace(
        "kind = \"iso8608\"\nclass = \"C\"\nwaviness = 2.0\nspeed = 30.0",
        "kind = \"harmonic\"\namplitude = 0.01\nfrequency = 2.0",
    );
    assert!(text.contains("kind = \"harmonic\""));
    let path = write_study(tmp.path(), "h.toml", &text);
    let out = tmp.path().join("h");
    assert_success(&run(&path, &out, &[]), "harmonic run");
    let svg = std::fs::read_to_string(out.join("overview.svg")).unwrap();
    for o in ["a_rms", "travel_rms", "power_mean"] {
        assert!(
            svg.contains(&format!("{o} vs road.frequency</text>")),
            "{o}"
        );
    }
    // Log frequency axis: decade ticks 1 and 10 Hz, one line per R.
    assert!(svg.contains(">road.frequency (Hz)</text>"));
    assert!(svg.contains(">1</text>") && svg.contains(">10</text>"));
}
