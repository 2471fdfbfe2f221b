//! The README's example schedule ("Example: the paper's car on the paper's
//! smooth highway") is what `studies/schedule-smooth-highway.toml` gives:
//! every row of the printed table, read from README.md itself, is a row of
//! `format_table` of that study, and the figures the prose quotes round to
//! the printed digits. (What the numbers mean physically is checked in
//! tests/schedule.rs; this keeps the user guide true.)

use regenopt::schedule::{compute_schedule, format_table, BandOptimum, BandOutcome, Schedule};
use regenopt::Study;
use std::path::Path;

fn manifest_path(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

const STUDY: &str = "studies/schedule-smooth-highway.toml";

/// The README's example: the code block after the example's heading.
fn readme_example_rows() -> Vec<String> {
    let readme = std::fs::read_to_string(manifest_path("README.md")).unwrap();
    let from = readme
        .find("**Example: the paper's car on the paper's smooth highway**")
        .expect("README has the schedule example");
    let block = readme[from..].split("```").nth(1).expect("its code block");
    block
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .map(str::to_string)
        .collect()
}

/// The README's prose after the example block.
fn readme_example_prose() -> String {
    let readme = std::fs::read_to_string(manifest_path("README.md")).unwrap();
    let from = readme
        .find("**Example: the paper's car on the paper's smooth highway**")
        .unwrap();
    let prose = readme[from..].split("```").nth(2).unwrap();
    prose.split("## ").next().unwrap().replace('\n', " ")
}

fn schedule_of(text: &str) -> Schedule {
    let study = Study::from_toml(text, STUDY).expect("valid study");
    compute_schedule(&study).expect("schedule")
}

fn optimum(s: &Schedule, band: usize) -> &BandOptimum {
    match &s.groups[0].rows[band].outcome {
        BandOutcome::Feasible(o) => o,
        BandOutcome::Infeasible(why) => panic!("band {band} infeasible: {why}"),
    }
}

/// The prose holds `phrase` (the README's sentence with the study's
/// figures formatted at the README's precision).
fn assert_prose(prose: &str, phrase: &str) {
    assert!(
        prose.contains(phrase),
        "the README should say {phrase:?} (the figures the study gives)"
    );
}

#[test]
fn readme_example_schedule_is_what_the_shipped_study_gives() {
    let text = std::fs::read_to_string(manifest_path(STUDY)).unwrap();
    let schedule = schedule_of(&text);
    let table = format_table(&schedule);
    let table_rows: Vec<&str> = table.lines().map(str::trim).collect();
    let readme_rows = readme_example_rows();
    assert_eq!(readme_rows.len(), 1 + 5, "header and five bands");
    for row in &readme_rows {
        assert!(
            table_rows.contains(&row.as_str()),
            "README row {row:?} is not in the table the study gives:\n{table}"
        );
    }

    let prose = readme_example_prose();
    let wheel_hop = 3;
    let r_body = optimum(&schedule, 0).load_resistance();
    assert_prose(&prose, &format!("(R* = {r_body:.1} Ω)"));
    let refined = schedule.groups[0].rows[wheel_hop].refined.as_ref().unwrap();
    let own = optimum(&schedule, wheel_hop);
    assert_eq!(own.load_resistance(), 500.0, "R* goes to R_max");
    assert_prose(
        &prose,
        &format!(
            "({:.0} Ω, {:.1} W in that band against {:.1} W at its own optimum)",
            refined.load_resistance,
            refined.outputs.power_mean(),
            own.objective
        ),
    );
    // The tire-load ratio at R_max in the wheel-hop band, and its range
    // over the refined values.
    let mut d = Study::from_toml(&text, STUDY).unwrap().base;
    d = d.with("actuator.load_resistance", 500.0).unwrap();
    let band = schedule.groups[0].rows[wheel_hop].band;
    let at_max = regenopt::bandlimited::band_response(&d, band, true);
    let ratio = at_max.outputs().expect("stable").tire_load_ratio();
    let refined_ratios: Vec<f64> = schedule.groups[0]
        .rows
        .iter()
        .map(|r| r.refined.as_ref().unwrap().outputs.tire_load_ratio())
        .collect();
    let lo = refined_ratios.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = refined_ratios.iter().copied().fold(0.0, f64::max);
    assert_prose(
        &prose,
        &format!("most {ratio:.2}, in the wheel-hop band at R_max; {lo:.2}–{hi:.2} at the refined values"),
    );

    // On class C the tire-load limit caps the wheel-hop band.
    let class_c =
        schedule_of(&text.replace("speeds = [30.0]", "speeds = [30.0]\nclasses = [\"C\"]"));
    assert_eq!(class_c.groups[0].road, "C");
    let capped = optimum(&class_c, wheel_hop).load_resistance();
    assert_prose(&prose, &format!("caps the wheel-hop band at {capped:.0} Ω"));
}

/// The full car's schedule table in "Half and full cars on random roads" is
/// what `studies/full-car-highway.toml` gives (band-limited outputs with two
/// independent tracks and the exact wheelbase delay).
#[test]
fn readme_full_car_schedule_is_what_the_shipped_study_gives() {
    const FULL: &str = "studies/full-car-highway.toml";
    let text = std::fs::read_to_string(manifest_path(FULL)).unwrap();
    let study = Study::from_toml(&text, FULL).expect("valid study");
    let schedule = compute_schedule(&study).expect("schedule");
    let table = format_table(&schedule);
    let table_rows: Vec<&str> = table.lines().map(str::trim).collect();
    let readme = std::fs::read_to_string(manifest_path("README.md")).unwrap();
    let from = readme
        .find("regenopt schedule studies/full-car-highway.toml")
        .expect("README shows the full car's schedule");
    let block = readme[from..].split("```").next().unwrap();
    let rows: Vec<&str> = block
        .lines()
        .skip(1)
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    assert_eq!(rows.len(), 2 + 5, "group, header and five bands");
    for row in rows {
        assert!(
            table_rows.contains(&row),
            "README row {row:?} is not in the table the study gives:\n{table}"
        );
    }
    // The prose's comparison with one R for all corners: the same study
    // with the single scheduled variable.
    let total = |s: &Schedule| -> f64 {
        s.groups[0]
            .rows
            .iter()
            .map(|r| {
                r.refined
                    .as_ref()
                    .unwrap()
                    .outputs
                    .get("power_mean")
                    .unwrap()
            })
            .sum()
    };
    let single = text
        .lines()
        .filter(|l| !l.starts_with("also = "))
        .map(|l| {
            if l.starts_with("variable = ") {
                "variable = \"actuator.load_resistance\""
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let single = schedule_of(&single);
    let prose = readme[from..]
        .split("## ")
        .next()
        .unwrap()
        .replace('\n', " ");
    assert_prose(
        &prose,
        &format!(
            "harvests {:.0} W against {:.0} W for one R on all four corners",
            total(&schedule),
            total(&single)
        ),
    );
}
