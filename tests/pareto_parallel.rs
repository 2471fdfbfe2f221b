//! The parallel in-place CSV front (`front_of_bytes`, `front_of_file`)
//! against the streaming reader (`front_of_reader`), the reference: the
//! same rows in the same order, byte for byte, the same ids, counts,
//! background and errors, whatever the cut into pieces, the
//! thread count, and the CSV's quirks (quotes, CRLF, BOM, empty lines,
//! ragged rows, a missing last newline), which the parallel path hands to
//! the reader.

use regenopt::pareto::{
    front_of_bytes, front_of_file, front_of_reader, FrontOptions, FrontResult, Selection, Sense,
};

/// A small deterministic generator (xorshift64*).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

/// A number as `points.csv` or a user's CSV may hold it: shortest
/// round-trip text, integers, exponents, padding, empty, non-finite.
fn number(rng: &mut Rng, coarse: bool) -> String {
    let v = if coarse {
        // Few distinct values: duplicates and ties in objective space.
        (rng.below(7) as f64) * 0.5 - 1.0
    } else {
        (rng.below(1 << 30) as f64 / (1u64 << 30) as f64 - 0.3)
            * 10f64.powi(rng.below(7) as i32 - 3)
    };
    match rng.below(40) {
        0 => String::new(),
        1 => "nan".into(),
        2 => "inf".into(),
        3 => format!(" {v} "),
        4 => format!("{v:e}"),
        5 => "-0.0".into(),
        6 => "x1".into(),
        _ => format!("{v}"),
    }
}

const HEADER: &str = "axis.a,axis.b,stable,status,f,g,h,e";

/// `rows` rows of plain CSV under [`HEADER`].
fn plain_rows(rng: &mut Rng, rows: usize) -> Vec<String> {
    let coarse = rng.below(2) == 0;
    (0..rows)
        .map(|i| {
            let stable = rng.below(8) != 0;
            let outputs: Vec<String> = if stable {
                (0..4).map(|_| number(rng, coarse)).collect()
            } else {
                vec![String::new(); 4]
            };
            format!(
                "{i},{},{stable},{},{}",
                rng.below(5),
                if stable { "ok" } else { "unstable" },
                outputs.join(",")
            )
        })
        .collect()
}

/// The quirks the parallel path must hand to the streaming reader.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Quirk {
    None,
    NoLastNewline,
    Quoted,
    Crlf,
    EmptyLine,
    Bom,
    Ragged,
    HeaderOnly,
}

const QUIRKS: [Quirk; 8] = [
    Quirk::None,
    Quirk::NoLastNewline,
    Quirk::Quoted,
    Quirk::Crlf,
    Quirk::EmptyLine,
    Quirk::Bom,
    Quirk::Ragged,
    Quirk::HeaderOnly,
];

fn text_with(rng: &mut Rng, rows: usize, quirk: Quirk) -> String {
    let mut lines = vec![HEADER.to_string()];
    if quirk != Quirk::HeaderOnly {
        lines.extend(plain_rows(rng, rows));
    }
    let at = 1 + rng.below(lines.len() as u64) as usize;
    let at = at.min(lines.len() - 1).max(1.min(lines.len() - 1));
    match quirk {
        Quirk::Quoted => {
            lines[at] = lines[at].replacen(",ok,", ",\"ok, quoted\",", 1);
            lines[at] = lines[at].replacen(",unstable,", ",\"un\"\"stable\",", 1);
        }
        Quirk::EmptyLine => lines.insert(at, String::new()),
        Quirk::Ragged => lines[at].push_str(",extra"),
        _ => {}
    }
    let newline = if quirk == Quirk::Crlf { "\r\n" } else { "\n" };
    let mut text = lines.join(newline);
    if quirk != Quirk::NoLastNewline {
        text.push_str(newline);
    }
    if quirk == Quirk::Bom {
        text.insert(0, '\u{feff}');
    }
    text
}

fn selections() -> Vec<Selection> {
    let header: Vec<String> = HEADER.split(',').map(String::from).collect();
    let o = |c: &str, s: Sense| (c.to_string(), s);
    [
        (vec![o("f", Sense::Minimize)], vec![]),
        (
            vec![o("g", Sense::Maximize), o("f", Sense::Minimize)],
            vec!["e <= 0.8"],
        ),
        (
            vec![
                o("f", Sense::Minimize),
                o("g", Sense::Maximize),
                o("h", Sense::Minimize),
            ],
            vec!["e * 2 <= 1.6", "axis.b != 3"],
        ),
        (
            vec![
                o("f", Sense::Minimize),
                o("g", Sense::Minimize),
                o("h", Sense::Maximize),
                o("e", Sense::Minimize),
            ],
            vec![],
        ),
    ]
    .into_iter()
    .map(|(objectives, wheres)| {
        let wheres: Vec<String> = wheres.into_iter().map(String::from).collect();
        Selection::for_csv(&header, &objectives, &wheres).unwrap()
    })
    .collect()
}

/// Everything a front result says, as comparable values.
fn summary(r: &Result<FrontResult, String>) -> String {
    match r {
        Err(e) => format!("error: {e}"),
        Ok(r) => {
            let rows: Vec<String> = r
                .rows
                .iter()
                .map(|row| {
                    let fields: Vec<String> = row
                        .record
                        .iter()
                        .map(|f| String::from_utf8_lossy(f).into_owned())
                        .collect();
                    let objectives: Vec<u64> = row.objectives.iter().map(|v| v.to_bits()).collect();
                    format!("{} {:?} {objectives:?} {}", row.id, fields, row.refined)
                })
                .collect();
            let background = r
                .background
                .as_ref()
                .map(|b| b.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
            format!(
                "header {:?}\ncounts {:?}\nbackground {background:?}\nrows {rows:#?}\ncsv {}",
                r.header,
                r.counts,
                String::from_utf8_lossy(&r.to_csv())
            )
        }
    }
}

fn options(rng: &mut Rng) -> FrontOptions {
    let pick = |rng: &mut Rng, xs: &[usize]| xs[rng.below(xs.len() as u64) as usize];
    FrontOptions {
        chunk_rows: pick(rng, &[1, 3, 50, 65_536]),
        background_limit: pick(rng, &[0, 5, 40, 100_000]) as u64,
        piece_bytes: pick(rng, &[1, 13, 100, 1 << 20]),
    }
}

#[test]
fn parallel_fronts_equal_the_streaming_reader() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("points.csv");
    let pools: Vec<rayon::ThreadPool> = [1, 2, 3]
        .iter()
        .map(|&n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
        })
        .collect();
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let selections = selections();
    let mut plain_cases = 0;
    for case in 0..240 {
        let quirk = QUIRKS[case % QUIRKS.len()];
        let rows = [0usize, 1, 2, 9, 60, 300][rng.below(6) as usize];
        let text = text_with(&mut rng, rows, quirk);
        std::fs::write(&path, &text).unwrap();
        let selection = &selections[rng.below(selections.len() as u64) as usize];
        let opts = options(&mut rng);
        let want = summary(&front_of_reader(text.as_bytes(), "t.csv", selection, &opts));
        let pool = &pools[case % pools.len()];
        let got = pool.install(|| front_of_bytes(text.as_bytes(), "t.csv", selection, &opts));
        assert_eq!(
            summary(&got),
            want,
            "bytes, case {case}, {quirk:?}, {opts:?}"
        );
        let name = path.display().to_string();
        let want_file = want.replace("t.csv", &name);
        let got = pool.install(|| front_of_file(&path, selection, &opts));
        assert_eq!(
            summary(&got),
            want_file,
            "file, case {case}, {quirk:?}, {opts:?}"
        );
        plain_cases += usize::from(quirk == Quirk::None && rows > 0);
    }
    assert!(plain_cases >= 10, "{plain_cases} plain cases");
}

#[test]
fn errors_of_the_parallel_path_are_the_readers() {
    let selection = &selections()[2];
    let opts = FrontOptions {
        piece_bytes: 16,
        ..FrontOptions::default()
    };
    let mut rng = Rng(7);
    let plain = text_with(&mut rng, 40, Quirk::None);
    for text in [
        // A missing column is reported before any row is read.
        plain.replacen(",h,", ",hh,", 1),
        // A ragged row deep in the text.
        text_with(&mut rng, 40, Quirk::Ragged),
    ] {
        let want = front_of_reader(text.as_bytes(), "t.csv", selection, &opts);
        let got = front_of_bytes(text.as_bytes(), "t.csv", selection, &opts);
        assert_eq!(summary(&got), summary(&want));
    }
    // Invalid UTF-8 in the header.
    let bad_header = b"a,\xff,stable\n1,2,true\n".to_vec();
    let sel = Selection::for_csv(
        &["a".to_string()],
        &[("a".to_string(), Sense::Minimize)],
        &[],
    )
    .unwrap();
    let want = front_of_reader(bad_header.as_slice(), "t.csv", &sel, &opts);
    assert!(want.is_err());
    let got = front_of_bytes(&bad_header, "t.csv", &sel, &opts);
    assert_eq!(summary(&got), summary(&want));
}

#[test]
fn a_missing_file_is_named() {
    let selection = &selections()[0];
    let e = front_of_file(
        std::path::Path::new("/nonexistent/points.csv"),
        selection,
        &FrontOptions::default(),
    )
    .unwrap_err();
    assert!(e.starts_with("/nonexistent/points.csv: "), "{e}");
}
