//! What the binary's integration tests share: a fresh directory per test, running the
//! binary and checking how it ended, and reading the CSV and JSON it writes.

#![allow(dead_code)] // each test crate uses its own part

pub mod light_groups;
pub mod matrix;

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus};
use std::sync::atomic::{AtomicUsize, Ordering};

pub const BIN: &str = env!("CARGO_BIN_EXE_radiosity");

/// A fresh directory under `std::env::temp_dir()`, removed on drop unless the test failed.
pub struct TempDir {
    pub path: PathBuf,
}

impl TempDir {
    pub fn new(test: &str) -> TempDir {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        let path = std::env::temp_dir().join(format!(
            "radiosity-{}-test-{test}-{}-{}-{nanos}",
            env!("CARGO_CRATE_NAME"),
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        if path.exists() {
            fs::remove_dir_all(&path).expect("remove a stale test directory");
        }
        fs::create_dir_all(&path).expect("create the test directory");
        TempDir { path }
    }

    pub fn join(&self, name: &str) -> PathBuf {
        self.path.join(name)
    }

    pub fn write(&self, name: &str, contents: impl AsRef<[u8]>) {
        fs::write(self.join(name), contents).expect("write a test input");
    }

    pub fn read(&self, name: &str) -> Vec<u8> {
        fs::read(self.join(name)).unwrap_or_else(|e| panic!("read {name}: {e}"))
    }

    /// Names of everything in the directory (not recursive).
    pub fn entries(&self) -> BTreeSet<String> {
        fs::read_dir(&self.path)
            .expect("list the test directory")
            .map(|e| {
                e.expect("directory entry")
                    .file_name()
                    .to_string_lossy()
                    .into_owned()
            })
            .collect()
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("test failed: its files are kept in {}", self.path.display());
        } else {
            let _ = fs::remove_dir_all(&self.path);
        }
    }
}

pub struct Run {
    pub status: ExitStatus,
    pub stdout: String,
    pub stderr: String,
    pub args: Vec<String>,
}

impl Run {
    pub fn describe(&self) -> String {
        format!(
            "radiosity {}\nexit: {:?}\n--- stdout ---\n{}\n--- stderr ---\n{}",
            self.args.join(" "),
            self.status.code(),
            self.stdout,
            self.stderr
        )
    }

    pub fn assert_ok(&self) -> &Run {
        assert!(
            self.status.success(),
            "expected success:\n{}",
            self.describe()
        );
        assert!(!self.stderr.contains("panicked"), "{}", self.describe());
        assert!(
            self.error_lines().is_empty(),
            "a successful run printed an error line:\n{}",
            self.describe()
        );
        self
    }

    pub fn assert_stderr_has(&self, needle: &str) -> &Run {
        assert!(
            self.stderr.contains(needle),
            "stderr should contain {needle:?}:\n{}",
            self.describe()
        );
        self
    }

    pub fn assert_stderr_lacks(&self, needle: &str) -> &Run {
        assert!(
            !self.stderr.contains(needle),
            "stderr should not contain {needle:?}:\n{}",
            self.describe()
        );
        self
    }

    /// The lines of stderr that are errors (`error: ...`).
    pub fn error_lines(&self) -> Vec<&str> {
        self.stderr
            .lines()
            .filter(|l| l.starts_with("error:"))
            .collect()
    }

    /// The lines of stderr that are warnings (`warning: ...`).
    pub fn warning_lines(&self) -> Vec<&str> {
        self.stderr
            .lines()
            .filter(|l| l.starts_with("warning:"))
            .collect()
    }
}

/// Run the binary with `dir` as its working directory.
pub fn radiosity(dir: &TempDir, args: &[&str]) -> Run {
    let out = Command::new(BIN)
        .args(args)
        .current_dir(&dir.path)
        .env_remove("RAYON_NUM_THREADS")
        .output()
        .expect("start the radiosity binary");
    Run {
        status: out.status,
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        args: args.iter().map(|s| s.to_string()).collect(),
    }
}

/// Run `args` expecting success.
pub fn ok(dir: &TempDir, args: &[&str]) -> Run {
    let run = radiosity(dir, args);
    run.assert_ok();
    run
}

/// Run `args`, expecting a clean failure: a non-zero exit status from `main` (1, or 2
/// for flag errors; not a panic's 101 or a signal), every `needle` in stderr, one
/// `error:` line, no "panicked", and nothing new in the directory (no output, no
/// `.NAME.tmpPID` file).
pub fn assert_fails_cleanly(dir: &TempDir, args: &[&str], needles: &[&str]) -> Run {
    let before = dir.entries();
    let run = radiosity(dir, args);
    let code = run.status.code();
    assert!(
        matches!(code, Some(1) | Some(2)),
        "expected exit status 1 or 2:\n{}",
        run.describe()
    );
    assert!(!run.stderr.contains("panicked"), "{}", run.describe());
    assert!(!run.stderr.contains("RUST_BACKTRACE"), "{}", run.describe());
    assert_eq!(
        run.error_lines().len(),
        1,
        "expected exactly one error line:\n{}",
        run.describe()
    );
    for needle in needles {
        run.assert_stderr_has(needle);
    }
    let after = dir.entries();
    let new: Vec<_> = after.difference(&before).collect();
    assert!(
        new.is_empty(),
        "a failed run left files behind: {new:?}\n{}",
        run.describe()
    );
    run
}

/// A CSV field as a number (panics naming it otherwise).
pub fn num(s: &str) -> f64 {
    s.parse()
        .unwrap_or_else(|_| panic!("'{s}' is not a number"))
}

/// The index of column `name` in a CSV header (panics listing the header otherwise).
pub fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

/// Split one CSV line (fields may be double-quoted, with `""` inside).
pub fn csv_fields(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut field = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut field)),
            (c, _) => field.push(c),
        }
    }
    out.push(field);
    out
}

/// The CSV as (header, rows).
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()));
    let mut lines = text.lines();
    let header = csv_fields(lines.next().expect("a CSV header line"));
    let rows: Vec<Vec<String>> = lines.map(csv_fields).collect();
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(
            r.len(),
            header.len(),
            "CSV row {i} has the wrong number of fields"
        );
    }
    (header, rows)
}

pub fn read_json(path: &Path) -> serde_json::Value {
    let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("parse {}: {e}\n{text}", path.display()))
}

/// Whether `RADIOSITY_REQUIRE_PYTHON=1` demands python3 with NumPy and SciPy (CI sets it).
pub fn python_required() -> bool {
    std::env::var("RADIOSITY_REQUIRE_PYTHON").is_ok_and(|v| v == "1")
}

/// Run `python3 -c script args...` and assert that it succeeds. When python3, NumPy or
/// SciPy is missing, say so on stderr and return false, unless [`python_required`]: then
/// fail.
pub fn python(script: &str, args: &[&str]) -> bool {
    let probe = Command::new("python3")
        .args(["-c", "import numpy, scipy.sparse, scipy.io"])
        .output();
    let missing = match probe {
        Err(e) => Some(format!("python3 cannot be run ({e})")),
        Ok(o) if !o.status.success() => Some(format!(
            "python3 has no NumPy or SciPy ({})",
            String::from_utf8_lossy(&o.stderr)
                .lines()
                .last()
                .unwrap_or("")
        )),
        Ok(_) => None,
    };
    if let Some(why) = missing {
        assert!(!python_required(), "RADIOSITY_REQUIRE_PYTHON=1, but {why}");
        eprintln!("skipped: {why}");
        return false;
    }
    let out = Command::new("python3")
        .arg("-c")
        .arg(script)
        .args(args)
        .output()
        .expect("run python3");
    assert!(
        out.status.success(),
        "python3 check failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    true
}
