//! Helpers shared by the command-line tests (`resume`, `shards`,
//! `pareto_cli`, `cli_run`): study files in temporary directories, the real
//! `regenopt` binary, the run manifest (`run.toml`) read as plain
//! `key = value` lines, killing a run at a chosen moment, and byte
//! comparisons that report the first difference instead of printing
//! megabytes.

#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The binary under test.
pub fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_regenopt")
}

/// A quarter car on a white (w = 2) ISO 8608 class C road without the Wk
/// weighting (the fast path), with the given base sprung mass and `[grid]`
/// body. A `#` comment header and blank lines are included so that a
/// reformatted copy can be made by [`reformatted`].
pub fn study_text(name: &str, sprung_mass: f64, grid: &str) -> String {
    format!(
        r#"# integration-test study
name = "{name}"

[vehicle]
model = "quarter"
sprung_mass = {sprung_mass:?}
unsprung_mass = 28.0
suspension_stiffness = 16000.0
tire_stiffness = 128000.0

[actuator]
motor_constant = 209.6
load_resistance = 35.0

[road]
kind = "iso8608"
class = "C"
waviness = 2.0
speed = 30.0

[outputs]
weighted_acceleration = false

[grid]
{grid}
"#
    )
}

/// The same study with different comments and layout (same fingerprint by
/// the README's contract: comments and formatting do not matter).
pub fn reformatted(text: &str) -> String {
    let mut out = String::from("# a reformatted copy: comments and spacing only\n\n");
    for line in text.lines() {
        if line.starts_with('#') {
            continue;
        }
        match line.split_once(" = ") {
            Some((k, v)) if !line.starts_with('[') => {
                out.push_str(&format!("{k}   =   {v}      # note\n"))
            }
            _ => {
                out.push_str(line);
                out.push('\n');
            }
        }
        if line.starts_with('[') {
            out.push_str("   # section comment\n");
        }
    }
    out
}

/// Writes `text` to `dir/file` and returns the path.
pub fn write_study(dir: &Path, file: &str, text: &str) -> PathBuf {
    let path = dir.join(file);
    std::fs::write(&path, text).expect("write study file");
    path
}

/// `regenopt run STUDY --out OUT --quiet EXTRA...`, waited for.
pub fn run(study: &Path, out: &Path, extra: &[&str]) -> Output {
    Command::new(bin())
        .arg("run")
        .arg(study)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .output()
        .expect("cannot start regenopt")
}

/// `regenopt merge DIRS... --out OUT`, waited for.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Output {
    Command::new(bin())
        .arg("merge")
        .args(dirs)
        .arg("--out")
        .arg(out)
        .output()
        .expect("cannot start regenopt")
}

pub fn stderr_of(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub fn assert_success(o: &Output, what: &str) {
    assert!(
        o.status.success(),
        "{what}: exit {:?}\nstderr: {}",
        o.status.code(),
        stderr_of(o)
    );
}

/// A refusal per the README: exit code 2 and exactly one line
/// `error: ...` on stderr. Returns that line.
pub fn assert_refused(o: &Output, what: &str) -> String {
    let err = stderr_of(o);
    assert!(
        !o.status.success(),
        "{what}: expected a refusal, but it succeeded\nstderr: {err}"
    );
    assert_eq!(
        o.status.code(),
        Some(2),
        "{what}: exit code (README: errors exit 2)\nstderr: {err}"
    );
    let line = err.strip_suffix('\n').unwrap_or(&err);
    assert!(
        !line.is_empty() && !line.contains('\n'),
        "{what}: expected exactly one line on stderr, got {:?}",
        err
    );
    assert!(
        line.starts_with("error: "),
        "{what}: stderr line should start with \"error: \", got {line:?}"
    );
    line.to_string()
}

/// `run.toml` of `dir` as `key -> value text` (strings unquoted), or `None`
/// if there is none.
pub fn manifest(dir: &Path) -> Option<BTreeMap<String, String>> {
    let text = std::fs::read_to_string(dir.join("run.toml")).ok()?;
    Some(parse_manifest(&text))
}

pub fn parse_manifest(text: &str) -> BTreeMap<String, String> {
    text.lines()
        .filter_map(|l| l.split_once('='))
        .map(|(k, v)| (k.trim().to_string(), v.trim().trim_matches('"').to_string()))
        .collect()
}

pub fn field_u64(m: &BTreeMap<String, String>, key: &str) -> u64 {
    m.get(key)
        .unwrap_or_else(|| panic!("run.toml has no {key}: {m:?}"))
        .parse()
        .unwrap_or_else(|_| panic!("run.toml {key} is not an integer: {m:?}"))
}

pub fn field_bool(m: &BTreeMap<String, String>, key: &str) -> bool {
    match m.get(key).map(String::as_str) {
        Some("true") => true,
        Some("false") => false,
        other => panic!("run.toml {key} is not a boolean: {other:?} in {m:?}"),
    }
}

/// Names of the entries of `dir`, sorted.
pub fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = match std::fs::read_dir(dir) {
        Ok(rd) => rd
            .map(|e| {
                e.expect("dir entry")
                    .file_name()
                    .to_string_lossy()
                    .into_owned()
            })
            .collect(),
        Err(_) => Vec::new(),
    };
    names.sort();
    names
}

/// Every file of `dir` with its contents, to show that a refused command
/// changed nothing.
pub fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    entries(dir)
        .into_iter()
        .map(|n| {
            let bytes = std::fs::read(dir.join(&n)).expect("read file");
            (n, bytes)
        })
        .collect()
}

pub fn assert_snapshot_unchanged(before: &BTreeMap<String, Vec<u8>>, dir: &Path, what: &str) {
    let after = snapshot(dir);
    let names = |s: &BTreeMap<String, Vec<u8>>| s.keys().cloned().collect::<Vec<_>>();
    assert_eq!(
        names(&after),
        names(before),
        "{what}: the files of {} changed",
        dir.display()
    );
    for (name, bytes) in before {
        assert_same_bytes(&after[name], bytes, &format!("{what}: {name}"));
    }
}

/// Byte equality with a readable report: lengths, the first differing byte
/// and the lines around it.
pub fn assert_same_bytes(actual: &[u8], expected: &[u8], what: &str) {
    if actual == expected {
        return;
    }
    let at = actual
        .iter()
        .zip(expected)
        .position(|(a, b)| a != b)
        .unwrap_or(actual.len().min(expected.len()));
    let line_no = expected[..at.min(expected.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1;
    let line_at = |bytes: &[u8]| -> String {
        let start = bytes[..at.min(bytes.len())]
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |p| p + 1);
        let end = bytes[start..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |p| start + p);
        String::from_utf8_lossy(&bytes[start..end]).into_owned()
    };
    panic!(
        "{what}: not byte-identical ({} bytes vs {} expected); first difference at byte {at} (line {line_no})\n  got:      {:?}\n  expected: {:?}",
        actual.len(),
        expected.len(),
        line_at(actual),
        line_at(expected)
    );
}

/// Reads `path`, failing with its name.
pub fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

/// Data rows of a CSV file's bytes (lines after the header).
pub fn data_rows(bytes: &[u8]) -> usize {
    bytes
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        .saturating_sub(1)
}

/// A `regenopt run` started in the background (stdout discarded, stderr to
/// a log file outside the run directory). Dropping it kills the process, so
/// a failing test leaves nothing running (or stopped) behind.
pub struct Running {
    pub child: Child,
    pub log: PathBuf,
    pub started: Instant,
    throttle: Option<Throttle>,
}

/// Slows a background run down by stopping and continuing it (SIGSTOP and
/// SIGCONT via kill(1)): the run commits about every 0.5 s of wall-clock
/// time, so a slowed run commits at many points of its grid and a kill can
/// land after the first commit, mid-way or late, whatever the engine's
/// speed. Stopping a process at an arbitrary instant is itself just another
/// interruption point.
struct Throttle {
    run: Duration,
    stop: Duration,
    stopped: bool,
    since: Instant,
}

fn signal(child: &Child, sig: &str) {
    // The child is not reaped yet, so its pid cannot have been reused.
    let _ = Command::new("kill")
        .arg(format!("-{sig}"))
        .arg(child.id().to_string())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status();
}

impl Running {
    /// Advances the stop/continue cycle; call it in every poll loop.
    pub fn step(&mut self) {
        let Some(t) = self.throttle.as_mut() else {
            return;
        };
        let phase = if t.stopped { t.stop } else { t.run };
        if t.since.elapsed() < phase {
            return;
        }
        if matches!(self.child.try_wait(), Ok(None)) {
            signal(&self.child, if t.stopped { "CONT" } else { "STOP" });
            t.stopped = !t.stopped;
        }
        t.since = Instant::now();
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        if matches!(self.child.try_wait(), Ok(None)) {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// The slow-down that makes a run whose uninterrupted duration was
/// `reference` last about 4 s (at least 2x): several commits, whatever the
/// engine's speed.
pub fn slowdown_for(reference: Duration) -> f64 {
    (4.0 / reference.as_secs_f64().max(1e-3)).clamp(2.0, 400.0)
}

/// Starts a run in the background, slowed down `slowdown` times (1 = full
/// speed) by [`Running::step`].
pub fn spawn_run(study: &Path, out: &Path, extra: &[&str], log: &Path, slowdown: f64) -> Running {
    let log_file = std::fs::File::create(log).expect("create log file");
    let child = Command::new(bin())
        .arg("run")
        .arg(study)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(extra)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::from(log_file))
        .spawn()
        .expect("cannot start regenopt");
    let throttle = (slowdown > 1.0).then(|| {
        let run = Duration::from_millis(10);
        Throttle {
            run,
            stop: run.mul_f64(slowdown - 1.0),
            stopped: false,
            since: Instant::now(),
        }
    });
    Running {
        child,
        log: log.to_path_buf(),
        started: Instant::now(),
        throttle,
    }
}

/// When to kill a background run.
#[derive(Debug, Clone, Copy)]
pub enum KillAt {
    /// As soon as `run.toml` exists (before the first commit of rows).
    ManifestExists,
    /// As soon as `run.toml` shows at least this many committed rows (> 0)
    /// and is not complete.
    RowsDone(u64),
    /// After a fixed delay from the start.
    After(Duration),
}

/// What the kill found.
#[derive(Debug)]
pub struct Killed {
    /// The process had already exited by itself before the kill.
    pub finished_first: bool,
    /// Time from spawn to kill.
    pub at: Duration,
    /// `run.toml` right after the process died (if any).
    pub manifest: Option<BTreeMap<String, String>>,
}

/// Waits for `at` (stepping the run's throttle), then SIGKILLs the run
/// (`Child::kill` is SIGKILL on Unix) and reaps it. Panics if the condition is not reached within `timeout`
/// while the process still runs.
pub fn kill_at(mut r: Running, dir: &Path, at: KillAt, timeout: Duration) -> Killed {
    loop {
        if let Some(status) = r.child.try_wait().expect("try_wait") {
            let log = std::fs::read_to_string(&r.log).unwrap_or_default();
            assert!(
                status.success(),
                "background run failed by itself: {status:?}\nstderr: {log}"
            );
            return Killed {
                finished_first: true,
                at: r.started.elapsed(),
                manifest: manifest(dir),
            };
        }
        let due = match at {
            KillAt::ManifestExists => manifest(dir).is_some(),
            KillAt::RowsDone(min) => manifest(dir).is_some_and(|m| {
                m.contains_key("rows_done")
                    && field_u64(&m, "rows_done") >= min.max(1)
                    && !field_bool(&m, "complete")
            }),
            KillAt::After(d) => r.started.elapsed() >= d,
        };
        if due {
            break;
        }
        assert!(
            r.started.elapsed() < timeout,
            "kill condition {at:?} not reached within {timeout:?}"
        );
        r.step();
        std::thread::sleep(Duration::from_millis(1));
    }
    let when = r.started.elapsed();
    // SIGKILL also ends a stopped process. If it exited between the check
    // and the kill, kill() may fail: fine.
    let _ = r.child.kill();
    let status = r.child.wait().expect("wait");
    let finished_first = status.success();
    Killed {
        finished_first,
        at: when,
        manifest: manifest(dir),
    }
}

/// The files of a finished, unsharded run directory (or merge) of a study
/// without `[objectives]` or `[conditions]` (README "What `run` writes").
pub const RUN_FILES: [&str; 4] = ["overview.svg", "points.csv", "run-study.toml", "run.toml"];

/// The files of a finished shard directory of such a study.
pub const SHARD_FILES: [&str; 3] = ["points.csv", "run-study.toml", "run.toml"];
