//! Pareto fronts (issue 4): the exact non-dominated set against a
//! brute-force O(n²) filter written from the definition (seeded random sets
//! with ties, duplicates, NaN, signed zeros and constant columns; 1, 2, 3
//! and 5 objectives; mixed minimise/maximise), merge associativity, chunked
//! streaming = one shot, constraint and objective errors naming key and
//! line, the `pareto.toml` round trip, and refinement beyond the grid.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use regenopt::pareto::{
    apply_refinements, front_of_reader, front_positions, nondominated_mask, refine_axes,
    refine_front, spread_points, FrontBuilder, FrontOptions, FrontSet, Selection, Sense,
};
use regenopt::{Evaluation, Study};
use std::collections::HashSet;

// ---------------------------------------------------------------------------
// Reference: the definition, O(n²)
// ---------------------------------------------------------------------------

/// `a` dominates `b`: no worse in every objective, strictly better in one
/// (`better` says whether objective j is maximised).
fn dominates(a: &[f64], b: &[f64], maximise: &[bool]) -> bool {
    let mut strictly = false;
    for j in 0..a.len() {
        let (x, y) = if maximise[j] {
            (-a[j], -b[j])
        } else {
            (a[j], b[j])
        };
        if x > y {
            return false;
        }
        if x < y {
            strictly = true;
        }
    }
    strictly
}

/// Rows (by position) on the front: complete rows not dominated by any
/// complete row, and of exact duplicates only the first.
fn brute_force(rows: &[Vec<f64>], maximise: &[bool]) -> Vec<usize> {
    let ok = |r: &Vec<f64>| r.iter().all(|v| v.is_finite());
    (0..rows.len())
        .filter(|&i| ok(&rows[i]))
        .filter(|&i| {
            !(0..rows.len()).any(|j| {
                j != i
                    && ok(&rows[j])
                    && (dominates(&rows[j], &rows[i], maximise) || (j < i && rows[j] == rows[i]))
            })
        })
        .collect()
}

/// Random rows: values from a small set (many ties and duplicates), some
/// NaN, signed zeros, optionally a constant column.
fn random_rows(
    rng: &mut StdRng,
    n: usize,
    k: usize,
    levels: u32,
    constant: Option<usize>,
) -> Vec<Vec<f64>> {
    (0..n)
        .map(|_| {
            (0..k)
                .map(|j| {
                    if Some(j) == constant {
                        return 2.5;
                    }
                    let r: f64 = rng.random();
                    if r < 0.01 {
                        f64::NAN
                    } else if r < 0.03 {
                        if rng.random::<bool>() {
                            -0.0
                        } else {
                            0.0
                        }
                    } else {
                        (rng.random_range(0..levels) as f64 - levels as f64 / 3.0) * 0.25
                    }
                })
                .collect()
        })
        .collect()
}

/// Front through the library's core (minimisation form by negation).
fn library_front(rows: &[Vec<f64>], maximise: &[bool]) -> Vec<usize> {
    let k = maximise.len();
    let mut flat = Vec::with_capacity(rows.len() * k);
    for r in rows {
        for j in 0..k {
            flat.push(if maximise[j] { -r[j] } else { r[j] });
        }
    }
    let mut got = front_positions(&flat, k, |i| i as u64);
    got.sort_unstable();
    got
}

#[test]
fn exact_front_matches_brute_force_for_1_2_3_and_5_objectives() {
    let mut rng = StdRng::seed_from_u64(4);
    let mut checked = 0;
    for &k in &[1usize, 2, 3, 5] {
        for trial in 0..40 {
            let n = [1usize, 2, 7, 60, 400, 1500][trial % 6];
            let levels = [2u32, 5, 40, 100_000][trial % 4];
            let constant = (trial % 5 == 0).then_some(trial % k);
            let rows = random_rows(&mut rng, n, k, levels, constant);
            let maximise: Vec<bool> = (0..k).map(|j| (trial + j) % 3 == 0).collect();
            let want = brute_force(&rows, &maximise);
            let got = library_front(&rows, &maximise);
            assert_eq!(
                got, want,
                "k = {k}, n = {n}, levels = {levels}, trial {trial}"
            );
            checked += want.len();
        }
    }
    assert!(checked > 1000, "the sets should have non-trivial fronts");
}

#[test]
fn a_set_from_slices_is_the_front_by_definition() {
    // Ids increasing with position (duplicates keep the first), items the
    // positions; NaN rows never on it, -0.0 stored as 0.0, the points in
    // lexicographic order. Against the brute-force definition only (the
    // sets past the pre-filter's size are the other tests' business).
    let mut rng = StdRng::seed_from_u64(15);
    for &k in &[2usize, 3, 4] {
        for trial in 0..9 {
            let n = [5usize, 300, 2500][trial % 3];
            let levels = [3u32, 40, 100_000][(trial / 3) % 3];
            let rows = random_rows(&mut rng, n, k, levels, None);
            let want = brute_force(&rows, &vec![false; k]);
            let flat: Vec<f64> = rows.iter().flatten().copied().collect();
            let ids: Vec<u64> = (0..n as u64).map(|i| 3 * i + 7).collect();
            let set = FrontSet::from_slices(k, &flat, &ids, |i| i);
            let mut got: Vec<usize> = set.iter().map(|(_, _, &i)| i).collect();
            let points: Vec<&[f64]> = set.iter().map(|(v, _, _)| v).collect();
            for (p, &i) in points.iter().zip(&got) {
                assert!(p.iter().all(|v| v.to_bits() != (-0.0f64).to_bits()));
                assert_eq!(*p, &rows[i][..], "values travel with their point");
            }
            assert!(points.windows(2).all(|w| w[0] <= w[1]), "lexicographic");
            assert!(set.iter().all(|(_, id, &i)| id == 3 * i as u64 + 7));
            got.sort_unstable();
            assert_eq!(got, want, "k = {k}, n = {n}, trial {trial}");
        }
    }
}

#[test]
fn continuous_3d_fronts_are_verified_on_larger_sets() {
    // For sets too large for O(n²): F is the front iff no member of F is
    // dominated by (or a later duplicate of) another member, and every
    // point outside F is dominated by (or a later duplicate of) one in F.
    // The last case is large enough for the pre-filter, on a coarse grid
    // (ties in every objective, exact duplicates).
    let mut rng = StdRng::seed_from_u64(7);
    for case in 0..4 {
        let n = if case < 3 { 5_000 } else { 40_000 };
        let points: Vec<f64> = (0..n)
            .flat_map(|_| {
                let e: [f64; 3] = std::array::from_fn(|_| -rng.random::<f64>().ln());
                let s = e[0] + e[1] + e[2];
                let noise = [0.0, 1e-3, 0.3, 0.3][case];
                let v = e.map(|v| v / s + noise * (rng.random::<f64>() - 0.5));
                if case == 3 {
                    v.map(|x| (x * 40.0).round() / 40.0)
                } else {
                    v
                }
            })
            .collect();
        let mask = nondominated_mask(&points, 3);
        let row = |i: usize| &points[3 * i..3 * i + 3];
        let front: Vec<usize> = (0..n).filter(|&i| mask[i]).collect();
        let covers = |j: usize, i: usize| {
            dominates(row(j), row(i), &[false; 3]) || (j < i && row(j) == row(i))
        };
        for &i in &front {
            assert!(
                !front.iter().any(|&j| j != i && covers(j, i)),
                "front point {i} is dominated"
            );
        }
        for i in (0..n).filter(|&i| !mask[i]) {
            assert!(
                front.iter().any(|&j| covers(j, i)),
                "point {i} is not dominated"
            );
        }
        assert!(!front.is_empty());
    }
}

#[test]
fn large_sets_with_ties_are_verified_through_the_prefiltered_path() {
    // n above the pre-filter threshold, discrete values (ties, duplicates),
    // mixed senses: F is the front iff its members do not precede each
    // other and every other complete row is preceded by a member.
    let mut rng = StdRng::seed_from_u64(8);
    for &(k, levels) in &[(2usize, 50u32), (3, 20), (3, 100_000), (5, 6)] {
        let n = 40_000;
        let rows = random_rows(&mut rng, n, k, levels, None);
        let maximise: Vec<bool> = (0..k).map(|j| j % 2 == 1).collect();
        let got = library_front(&rows, &maximise);
        let in_front: HashSet<usize> = got.iter().copied().collect();
        let precedes = |j: usize, i: usize| {
            dominates(&rows[j], &rows[i], &maximise) || (j < i && rows[j] == rows[i])
        };
        for &i in &got {
            assert!(r_ok(&rows[i]));
            assert!(
                !got.iter().any(|&j| j != i && precedes(j, i)),
                "k = {k}: front row {i} is preceded"
            );
        }
        for i in (0..n).filter(|i| !in_front.contains(i) && r_ok(&rows[*i])) {
            assert!(
                got.iter().any(|&j| precedes(j, i)),
                "k = {k}: row {i} is not dominated"
            );
        }
    }
}

#[test]
fn merging_fronts_is_associative_and_equals_the_front_of_all() {
    let mut rng = StdRng::seed_from_u64(11);
    for &k in &[2usize, 3, 5] {
        let rows = random_rows(&mut rng, 3000, k, 12, None);
        let maximise = vec![false; k];
        let set_of = |range: std::ops::Range<usize>| {
            let mut s: FrontSet<usize> = FrontSet::new(k);
            for i in range {
                s.push(&rows[i], i as u64, i);
            }
            s.reduce();
            s
        };
        let (a, b, c) = (set_of(0..900), set_of(900..2200), set_of(2200..3000));
        let left = a.clone().merge(b.clone()).merge(c.clone());
        let right = a.clone().merge(b.clone().merge(c.clone()));
        let swapped = c.merge(a).merge(b);
        let all = set_of(0..3000);
        assert_eq!(left.ids(), all.ids(), "(A u B) u C, k = {k}");
        assert_eq!(right.ids(), all.ids(), "A u (B u C), k = {k}");
        assert_eq!(swapped.ids(), all.ids(), "(C u A) u B, k = {k}");
        let mut want = brute_force(&rows, &maximise);
        let mut got: Vec<usize> = all.into_items();
        got.sort_unstable();
        want.sort_unstable();
        assert_eq!(got, want, "k = {k}");
    }
}

#[test]
fn streaming_in_chunks_equals_one_shot() {
    let mut rng = StdRng::seed_from_u64(12);
    for &k in &[2usize, 3, 5] {
        let rows = random_rows(&mut rng, 5000, k, 30, None);
        let one_shot: Vec<u64> = {
            let mut s: FrontSet<()> = FrontSet::new(k);
            for (i, r) in rows.iter().enumerate() {
                s.push(r, i as u64, ());
            }
            s.reduce();
            s.ids().to_vec()
        };
        for chunk in [1usize, 3, 64, 1000, 100_000] {
            let mut b: FrontBuilder<()> = FrontBuilder::new(k, chunk);
            for (i, r) in rows.iter().enumerate() {
                b.push(r, i as u64, ());
            }
            assert_eq!(
                b.finish().ids(),
                one_shot.as_slice(),
                "k = {k}, chunk = {chunk}"
            );
        }
    }
}

// ---------------------------------------------------------------------------
// Fronts of CSV text: mixed senses, exclusions, order, constraints
// ---------------------------------------------------------------------------

fn cell(v: f64) -> String {
    if v.is_nan() {
        String::new()
    } else {
        format!("{v:?}")
    }
}

#[test]
fn csv_fronts_exclude_unstable_missing_and_infeasible_rows_and_sort_by_the_first_objective() {
    let mut rng = StdRng::seed_from_u64(21);
    let k = 3;
    let rows = random_rows(&mut rng, 2000, k, 9, Some(2));
    let stable: Vec<bool> = (0..rows.len())
        .map(|_| rng.random::<f64>() > 0.05)
        .collect();
    let extra: Vec<f64> = (0..rows.len()).map(|_| rng.random::<f64>()).collect();
    let mut text = String::from("x.design,stable,f,g,h,e\n");
    for (i, r) in rows.iter().enumerate() {
        let (f, g, h) = if stable[i] {
            (cell(r[0]), cell(r[1]), cell(r[2]))
        } else {
            Default::default()
        };
        text.push_str(&format!("{i},{},{f},{g},{h},{:?}\n", stable[i], extra[i]));
    }
    let header: Vec<String> = ["x.design", "stable", "f", "g", "h", "e"]
        .map(String::from)
        .to_vec();
    let objectives = vec![
        ("g".to_string(), Sense::Maximize),
        ("f".to_string(), Sense::Minimize),
        ("h".to_string(), Sense::Maximize),
    ];
    let wheres = vec!["e * 2 <= 1.6".to_string(), "f >= -1.5".to_string()];
    let selection = Selection::for_csv(&header, &objectives, &wheres).unwrap();
    assert_eq!(selection.design_columns, vec!["x.design", "e"]);
    for chunk in [1usize, 50, 1 << 20] {
        let options = FrontOptions {
            chunk_rows: chunk,
            background_limit: 1000,
            ..FrontOptions::default()
        };
        let result = front_of_reader(text.as_bytes(), "t.csv", &selection, &options).unwrap();
        // Reference on the feasible complete rows, in the objectives' order.
        let feasible: Vec<usize> = (0..rows.len())
            .filter(|&i| stable[i] && extra[i] * 2.0 <= 1.6 && r_ok(&rows[i]) && rows[i][0] >= -1.5)
            .collect();
        let objs: Vec<Vec<f64>> = feasible
            .iter()
            .map(|&i| vec![rows[i][1], rows[i][0], rows[i][2]])
            .collect();
        let want: Vec<u64> = brute_force(&objs, &[true, false, true])
            .into_iter()
            .map(|j| feasible[j] as u64)
            .collect();
        let mut got: Vec<u64> = result.rows.iter().map(|r| r.id).collect();
        got.sort_unstable();
        assert_eq!(got, want, "chunk {chunk}");
        // Counts.
        let c = result.counts;
        assert_eq!(c.rows, 2000);
        assert_eq!(c.unstable, stable.iter().filter(|s| !**s).count() as u64);
        let missing = (0..rows.len())
            .filter(|&i| stable[i] && !r_ok(&rows[i]))
            .count() as u64;
        assert_eq!(c.missing, missing);
        assert_eq!(c.feasible, feasible.len() as u64);
        assert_eq!(c.rows, c.unstable + c.missing + c.infeasible + c.feasible);
        // Sorted by the first objective, best (largest g) first; rows verbatim.
        for w in result.rows.windows(2) {
            assert!(w[0].objectives[0] >= w[1].objectives[0]);
        }
        for r in &result.rows {
            let line = text.lines().nth(r.id as usize + 1).unwrap();
            let fields: Vec<&[u8]> = r.record.iter().collect();
            assert_eq!(fields.join(&b","[..]), line.as_bytes());
        }
        assert!(
            result.background.is_none(),
            "2000 rows > background limit 1000"
        );
    }
}

fn r_ok(r: &[f64]) -> bool {
    r.iter().all(|v| v.is_finite())
}

#[test]
fn csv_output_keeps_the_header_and_rows_verbatim() {
    let text = "a,b,c\n1,2,x\n2,1,y\n2,2,z\n1,2,dup\n";
    let header: Vec<String> = ["a", "b", "c"].map(String::from).to_vec();
    let sel = Selection::for_csv(
        &header,
        &[("a".into(), Sense::Minimize), ("b".into(), Sense::Minimize)],
        &[],
    )
    .unwrap();
    let r = front_of_reader(text.as_bytes(), "t", &sel, &FrontOptions::default()).unwrap();
    assert_eq!(
        String::from_utf8(r.to_csv()).unwrap(),
        "a,b,c\n1,2,x\n2,1,y\n"
    );
}

// ---------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------

const STUDY: &str = r#"name = "t"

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
"actuator.load_resistance" = { start = 5.0, stop = 200.0, count = 12, scale = "log" }
"actuator.skyhook_gain" = { start = 0.0, stop = 3000.0, count = 4 }
"#;

fn selection_error(extra: &str) -> String {
    let text = format!("{STUDY}{extra}");
    let study = Study::from_toml(&text, "s.toml").unwrap();
    Selection::from_study(&study).unwrap_err().to_string()
}

#[test]
fn objective_and_constraint_errors_name_the_key_and_line() {
    let e = selection_error("\n[objectives]\na_w_rms = \"minimize\"\npower = \"maximize\"\n");
    assert!(
        e.starts_with("s.toml:25: key `objectives.power`: unknown column \"power\""),
        "{e}"
    );
    assert!(
        e.contains("power_mean") && e.contains("actuator.skyhook_gain"),
        "lists the columns: {e}"
    );

    let e = selection_error("\n[objectives]\na_w_rms = \"min\"\n");
    assert!(e.starts_with("s.toml:24: key `objectives.a_w_rms`: expected \"minimize\" or \"maximize\", found \"min\""), "{e}");

    let e = selection_error("\n[objectives]\na_w_rms = 1\n");
    assert!(
        e.contains("expected \"minimize\" or \"maximize\", found 1"),
        "{e}"
    );

    let e = selection_error("\n[objectives]\n");
    assert!(e.contains("key `objectives`: no objectives"), "{e}");

    let e = selection_error(
        "\n[objectives]\na_w_rms = \"minimize\"\n\n[constraints]\nholding = \"tire_load_ratio <= 0.333\"\ntravel = \"travel_rms * 3 =< 0.0254\"\n",
    );
    assert!(
        e.starts_with("s.toml:28: key `constraints.travel`: in \"travel_rms * 3 =< 0.0254\" at character 16: expected a comparison"),
        "{e}"
    );

    let e = selection_error(
        "\n[objectives]\na_w_rms = \"minimize\"\n\n[constraints]\nholding = \"tire_load_rato <= 0.333\"\n",
    );
    assert!(
        e.contains("s.toml:27: key `constraints.holding`")
            && e.contains("at character 1: unknown column \"tire_load_rato\""),
        "{e}"
    );

    let e = selection_error(
        "\n[objectives]\na_w_rms = \"minimize\"\n\n[constraints]\ncomfort = \"a_w_rms <= 1.05 * baseline.a_w_rms\"\n",
    );
    assert!(
        e.contains("key `constraints.comfort`")
            && e.contains("baseline.* needs a [baseline] section"),
        "{e}"
    );

    let e = selection_error(
        "\n[objectives]\na_w_rms = \"minimize\"\n\n[constraints]\nholding = 0.333\n",
    );
    assert!(
        e.contains("key `constraints.holding`: expected a constraint string"),
        "{e}"
    );

    let e = selection_error("\n[constraints]\nholding = \"tire_load_ratio <= 0.333\"\n");
    assert!(
        e.contains("key `constraints`") && e.contains("add an [objectives] section"),
        "{e}"
    );

    let text = format!("{STUDY}\n[outputs]\nweighted_acceleration = false\n\n[objectives]\na_w_rms = \"minimize\"\n");
    let text = text
        .replace("[grid]", "[outputs_placeholder]")
        .replace("[outputs_placeholder]", "[grid]");
    let study = Study::from_toml(&text, "s.toml").unwrap();
    let e = Selection::from_study(&study).unwrap_err().to_string();
    assert!(e.contains("a_w_rms is not computed"), "{e}");
}

#[test]
fn csv_selection_errors_are_one_clear_line() {
    let header: Vec<String> = ["a", "b"].map(String::from).to_vec();
    let e = Selection::for_csv(&header, &[], &[]).unwrap_err();
    assert!(e.contains("no objectives"), "{e}");
    let e = Selection::for_csv(&header, &[("c".into(), Sense::Minimize)], &[]).unwrap_err();
    assert_eq!(e, "--min c: unknown column \"c\" (columns: a, b)");
    let e = Selection::for_csv(&header, &[("a".into(), Sense::Minimize)], &["b <= ".into()])
        .unwrap_err();
    assert!(
        e.starts_with("--where: in \"b <=\" at character 5")
            || e.starts_with("--where: in \"b <= \""),
        "{e}"
    );
    let e = Selection::for_csv(
        &header,
        &[("a".into(), Sense::Minimize)],
        &["z >= 0".into()],
    )
    .unwrap_err();
    assert!(e.contains("unknown column \"z\""), "{e}");
    assert!(!e.contains('\n'));
}

// ---------------------------------------------------------------------------
// Study selections, pareto.toml, refinement
// ---------------------------------------------------------------------------

const OBJECTIVES: &str = r#"
[baseline]
"actuator.load_resistance" = 35.0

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

#[test]
fn study_selection_round_trips_through_pareto_toml() {
    let study = Study::from_toml(&format!("{STUDY}{OBJECTIVES}"), "s.toml").unwrap();
    let sel = Selection::from_study(&study).unwrap().unwrap();
    let names: Vec<&str> = sel.objectives.iter().map(|o| o.column.as_str()).collect();
    assert_eq!(names, ["a_w_rms", "power_mean", "tire_load_ratio"]);
    assert_eq!(sel.objectives[1].sense, Sense::Maximize);
    assert_eq!(sel.constraints.len(), 4);
    // The baseline is the base design with R = 35 ohm, evaluated once.
    let b = study.baseline().unwrap().unwrap();
    let Evaluation::Stable(o) = b.evaluate() else {
        panic!("baseline unstable")
    };
    assert_eq!(sel.baseline_value("a_w_rms"), Some(o.a_w_rms()));
    assert_eq!(sel.baseline_value("actuator.load_resistance"), Some(35.0));
    let back = Selection::from_toml(&sel.to_toml(), "pareto.toml").unwrap();
    assert_eq!(back, sel, "exact round trip, floats included");
}

#[test]
fn refined_designs_are_feasible_off_grid_and_strictly_dominate_their_start() {
    let study = Study::from_toml(&format!("{STUDY}{OBJECTIVES}"), "s.toml").unwrap();
    let sel = Selection::from_study(&study).unwrap().unwrap();
    let axes = refine_axes(&study);
    assert_eq!(axes.len(), 2);
    assert!(axes[0].log, "a log range is searched in log scale");
    assert!(!axes[1].log, "0..3000 is linear");
    // points.csv of the study, in memory.
    let header = regenopt::output::header_line(&study);
    let mut csv = header.clone();
    let mut ev = regenopt::response::Evaluator::with_options(study.options);
    for i in 0..study.point_count() {
        let values = study.grid_values(i);
        let mut line = Vec::new();
        for v in values {
            regenopt::output::push_f64(&mut line, v);
            line.push(b',');
        }
        match study.design(i).unwrap().evaluate_with(&mut ev) {
            Evaluation::Stable(o) => {
                line.extend_from_slice(b"true,ok");
                for v in o.values() {
                    line.push(b',');
                    regenopt::output::push_f64(&mut line, *v);
                }
            }
            other => {
                let stable = if other.is_stable() { "true" } else { "false" };
                line.extend_from_slice(format!("{stable},{}", other.status()).as_bytes());
                line.extend(std::iter::repeat_n(b',', 9));
            }
        }
        line.push(b'\n');
        csv.extend_from_slice(&line);
    }
    let mut result =
        front_of_reader(csv.as_slice(), "points.csv", &sel, &FrontOptions::default()).unwrap();
    assert!(
        result.rows.len() >= 4,
        "front of {} rows",
        result.rows.len()
    );
    let senses: Vec<Sense> = sel.objectives.iter().map(|o| o.sense).collect();
    let spread = spread_points(&result.rows, &senses, 6);
    assert_eq!(spread.len(), 6.min(result.rows.len()));
    assert_eq!(spread.iter().collect::<HashSet<_>>().len(), spread.len());
    let refinements = refine_front(&study, &sel, &result, 6);
    assert_eq!(refinements.len(), spread.len());
    let baseline_aw = sel.baseline_value("a_w_rms").unwrap();
    let mut improved = 0;
    for r in &refinements {
        let Some(row) = &r.row else { continue };
        improved += 1;
        assert!(row.refined);
        // Strictly dominates its start: no worse in every objective, better
        // in at least one (an equal point would be a duplicate).
        let mut strictly_better = 0;
        for (j, sense) in senses.iter().enumerate().take(3) {
            let (new, old) = (row.objectives[j], r.start_objectives[j]);
            match sense {
                Sense::Minimize => assert!(new <= old, "objective {j}: {new} > {old}"),
                Sense::Maximize => assert!(new >= old, "objective {j}: {new} < {old}"),
            }
            strictly_better += usize::from(new != old);
        }
        assert!(strictly_better >= 1, "refined row equals its start");
        // Feasible, and its outputs are those of its design re-evaluated.
        let v = |name: &str| result.value(row, name).unwrap();
        assert!(v("tire_load_ratio") <= 0.333);
        assert!(v("travel_rms") * 3.0 <= 0.0254);
        assert!(v("power_mean") >= 0.0);
        assert!(v("a_w_rms") <= 1.05 * baseline_aw);
        let mut d = study.base;
        for a in &axes {
            let x = v(&a.key);
            assert!(
                x >= a.lo && x <= a.hi,
                "{} = {x} outside [{}, {}]",
                a.key,
                a.lo,
                a.hi
            );
            d = d.with(&a.key, x).unwrap();
        }
        // Off the grid: not every coordinate is one of its axis's values.
        let on_grid = axes.iter().all(|a| {
            let k = study.axes.iter().position(|g| g.key == a.key).unwrap();
            (0..study.point_count()).any(|i| study.grid_values(i)[k] == v(&a.key))
        });
        assert!(!on_grid, "refined row is a grid point");
        let Evaluation::Stable(o) = d.evaluate() else {
            panic!("refined design unstable")
        };
        assert_eq!(o.a_w_rms(), v("a_w_rms"));
        assert_eq!(o.power_mean(), v("power_mean"));
    }
    assert!(
        improved >= 1,
        "refinement should improve at least one front point"
    );
    let before: Vec<u64> = result.rows.iter().map(|r| r.id).collect();
    let stats = apply_refinements(&mut result, &sel, &refinements);
    assert_eq!(stats.improved, improved);
    // Every start says why its search ended, with argmin's reason.
    let reasons = ["Solver converged", "Maximum number of iterations reached"];
    for r in &refinements {
        let prefix = if r.row.is_some() {
            "improved (Nelder-Mead: "
        } else {
            "no feasible improvement (Nelder-Mead: "
        };
        let reason = r
            .stop
            .strip_prefix(prefix)
            .unwrap_or_else(|| panic!("{}", r.stop));
        assert!(
            reasons.iter().any(|w| reason == format!("{w})")),
            "{}",
            r.stop
        );
    }
    let unimproved: usize = stats.unimproved.iter().map(|(_, n)| n).sum();
    assert_eq!(unimproved, stats.starts - stats.improved);
    assert!(result.refined_column);
    // Grid rows left on the front were on it before.
    for r in result.rows.iter().filter(|r| !r.refined) {
        assert!(before.contains(&r.id));
    }
    assert!(result.rows.iter().any(|r| r.refined));
    let text = String::from_utf8(result.to_csv()).unwrap();
    assert!(text.lines().next().unwrap().ends_with(",refined"));
}
