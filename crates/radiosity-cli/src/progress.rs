//! Progress on stderr: bars when stderr is a terminal, one line per phase otherwise.
//! Also records time and peak heap memory per phase.

use crate::alloc;
use indicatif::{ProgressBar, ProgressStyle};
use radiosity::pipeline::{Observer, Phase};
use radiosity::solve::Progress;
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::Duration;

pub use radiosity_io::report::PhaseTiming as PhaseRecord;

pub struct Reporter {
    tty: bool,
    quiet: bool,
    bar: Mutex<Option<ProgressBar>>,
    pub phases: Mutex<Vec<PhaseRecord>>,
    last_step: Mutex<Option<Progress>>,
}

impl Reporter {
    pub fn new(quiet: bool) -> Reporter {
        Reporter {
            tty: std::io::stderr().is_terminal(),
            quiet,
            bar: Mutex::new(None),
            phases: Mutex::new(Vec::new()),
            last_step: Mutex::new(None),
        }
    }

    /// Record a phase that was timed outside the pipeline (loading, rendering, writing).
    pub fn record(&self, name: &str, elapsed: Duration) {
        let rec = PhaseRecord {
            name: name.to_string(),
            seconds: elapsed.as_secs_f64(),
            peak_heap_bytes: alloc::peak() as u64,
        };
        if !self.quiet {
            eprintln!(
                "{:>13}: {:>9.3} s, peak heap {}",
                rec.name,
                rec.seconds,
                human_bytes(rec.peak_heap_bytes)
            );
        }
        self.phases.lock().unwrap().push(rec);
    }

    pub fn phases(&self) -> Vec<PhaseRecord> {
        self.phases.lock().unwrap().clone()
    }
}

pub fn human_bytes(b: u64) -> String {
    let b = b as f64;
    if b >= (1u64 << 30) as f64 {
        format!("{:.2} GiB", b / (1u64 << 30) as f64)
    } else if b >= (1u64 << 20) as f64 {
        format!("{:.1} MiB", b / (1u64 << 20) as f64)
    } else {
        format!("{:.0} KiB", b / 1024.0)
    }
}

impl Observer for Reporter {
    fn begin(&self, phase: Phase, total: Option<u64>) {
        alloc::reset_peak();
        if self.tty && !self.quiet {
            let bar = match (phase, total) {
                (Phase::FormFactors | Phase::RowSums | Phase::ViewFactors, Some(t)) => {
                    let b = ProgressBar::new(t);
                    let unit = if phase == Phase::ViewFactors {
                        "pairs"
                    } else {
                        "rows"
                    };
                    b.set_style(
                        ProgressStyle::with_template(&format!(
                            "{{prefix:>13}} [{{bar:40}}] {{pos}}/{{len}} {unit}, {{elapsed}} (eta {{eta}})"
                        ))
                        .unwrap()
                        .progress_chars("=> "),
                    );
                    b
                }
                _ => {
                    let b = ProgressBar::new_spinner();
                    b.set_style(
                        ProgressStyle::with_template("{prefix:>13} {spinner} {msg} {elapsed}")
                            .unwrap(),
                    );
                    b.enable_steady_tick(Duration::from_millis(120));
                    b
                }
            };
            bar.set_prefix(phase.name());
            *self.bar.lock().unwrap() = Some(bar);
        }
    }
    fn advance(&self, _phase: Phase, done: u64) {
        if let Some(b) = self.bar.lock().unwrap().as_ref() {
            b.set_position(done);
        }
    }
    fn step(&self, p: &Progress) {
        *self.last_step.lock().unwrap() = Some(*p);
        if let Some(b) = self.bar.lock().unwrap().as_ref() {
            if p.iteration.is_multiple_of(16) || p.iteration < 16 {
                b.set_message(format!("step {}, residual {:.3e}", p.iteration, p.residual));
            }
        }
    }
    fn note(&self, _phase: Phase, text: &str) {
        if self.quiet {
            return;
        }
        match self.bar.lock().unwrap().as_ref() {
            Some(b) => b.println(text),
            None => eprintln!("  {text}"),
        }
    }
    fn end(&self, phase: Phase, elapsed: Duration) {
        if let Some(b) = self.bar.lock().unwrap().take() {
            b.finish_and_clear();
        }
        let extra = match (phase, *self.last_step.lock().unwrap()) {
            (Phase::Solve, Some(p)) => {
                format!(" ({} steps, residual {:.3e})", p.iteration, p.residual)
            }
            _ => String::new(),
        };
        let rec = PhaseRecord {
            name: phase.name().to_string(),
            seconds: elapsed.as_secs_f64(),
            peak_heap_bytes: alloc::peak() as u64,
        };
        if !self.quiet {
            eprintln!(
                "{:>13}: {:>9.3} s, peak heap {}{extra}",
                rec.name,
                rec.seconds,
                human_bytes(rec.peak_heap_bytes)
            );
        }
        self.phases.lock().unwrap().push(rec);
    }
}
