//! `regenopt reproduce` regenerates the committed `results/paper/` byte
//! for byte (README.md, comparison.csv and the figures), and the
//! comparison has the contracted columns and quantities.

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

const COMMITTED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/results/paper");

fn names(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect()
}

#[test]
fn a_fresh_run_equals_the_committed_results_byte_for_byte() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = tmp.path().join("paper");
    let run = Command::new(env!("CARGO_BIN_EXE_regenopt"))
        .args(["reproduce", "--out"])
        .arg(&out)
        .output()
        .expect("run regenopt");
    assert!(
        run.status.success(),
        "reproduce failed: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let committed = Path::new(COMMITTED);
    let (fresh, kept) = (names(&out), names(committed));
    assert_eq!(fresh, kept, "the file sets differ");
    // One line per file written.
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert_eq!(stdout.lines().count(), fresh.len(), "{stdout}");
    for name in &fresh {
        let a = std::fs::read(out.join(name)).expect("fresh file");
        let b = std::fs::read(committed.join(name)).expect("committed file");
        assert!(
            a == b,
            "{name} differs from results/paper/{name}: run `regenopt reproduce --out results/paper` and review the diff"
        );
    }
}

#[test]
fn the_comparison_has_the_contracted_columns_and_quantities() {
    let text = std::fs::read_to_string(Path::new(COMMITTED).join("comparison.csv"))
        .expect("comparison.csv");
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let header: Vec<String> = reader
        .headers()
        .expect("header")
        .iter()
        .map(str::to_string)
        .collect();
    assert_eq!(header, ["quantity", "paper", "regenopt", "unit", "note"]);
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.expect("row")).collect();
    let quantities: Vec<&str> = rows.iter().map(|r| &r[0]).collect();
    for q in [
        "table1_bounce_W",
        "table1_pitch_W",
        "table1_roll_W",
        "sec6_rel_vel_rms_n1",
        "sec6_a_rms_n1",
        "sec6_a_rms_n5",
        "sec6_tire_defl_rms_n1",
        "sec6_tire_defl_rms_n5",
        "sec6_power_rms_n1",
        "sec6_power_rms_n5",
        "static_tire_deflection_m",
        "l10_travel_500N_in",
    ] {
        let row = rows
            .iter()
            .find(|r| &r[0] == q)
            .unwrap_or_else(|| panic!("{q} missing from {quantities:?}"));
        let paper: f64 = row[1].parse().expect("paper value");
        let ours: f64 = row[2].parse().expect("regenopt value");
        assert!(paper.is_finite() && ours.is_finite(), "{q}");
        assert!(
            !row[3].is_empty() && row[4].len() > 40,
            "{q}: unit and note"
        );
    }
    // DESIGN §3 point 4: Section VI within a few to ~15 % in level.
    for r in rows
        .iter()
        .filter(|r| r[0].starts_with("sec6_") && !r[1].is_empty())
    {
        let (p, o): (f64, f64) = (r[1].parse().unwrap(), r[2].parse().unwrap());
        assert!((o / p - 1.0).abs() < 0.17, "{}: {o} vs {p}", &r[0]);
    }
}
