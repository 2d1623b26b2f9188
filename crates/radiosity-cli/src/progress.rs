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
    /// Under MPI (more than one rank): this rank's progress lines.
    ranks: Option<RankLines>,
}

/// One line per phase start and end, and per tenth of its work at most every
/// [`RankLines::EVERY`], prefixed `rank r/N:`: with several ranks, what each was doing
/// when one failed. Rank 0 shows its bars or phase lines besides.
struct RankLines {
    /// (phase total, last tenth printed, when) of the current phase.
    state: Mutex<(Option<u64>, u64, std::time::Instant)>,
    /// `RADIOSITY_TEST_ABORT=RANK:PHASE` (tests only): this rank aborts in that phase.
    abort_in: Option<String>,
    /// The process's CPU seconds when the current phase began.
    cpu_at_begin: Mutex<Option<f64>>,
}

impl RankLines {
    const EVERY: Duration = Duration::from_secs(1);

    fn new() -> Option<RankLines> {
        crate::dist::label()?;
        let abort_in = std::env::var("RADIOSITY_TEST_ABORT").ok().and_then(|v| {
            let (r, phase) = v.split_once(':')?;
            (r.parse::<usize>().ok()? == crate::dist::rank()).then(|| phase.to_string())
        });
        Some(RankLines {
            state: Mutex::new((None, 0, std::time::Instant::now())),
            abort_in,
            cpu_at_begin: Mutex::new(None),
        })
    }

    fn line(&self, text: &str) {
        crate::dist::line(text);
    }

    /// The test hook: abort (as a crashed rank would end) once in `phase`'s work.
    fn maybe_abort(&self, phase: Phase) {
        if self.abort_in.as_deref() == Some(phase.name()) {
            self.line(&format!(
                "aborting in {} (RADIOSITY_TEST_ABORT)",
                phase.name()
            ));
            std::process::abort();
        }
    }

    fn begin(&self, phase: Phase, total: Option<u64>) {
        *self.state.lock().unwrap() = (total, 0, std::time::Instant::now());
        *self.cpu_at_begin.lock().unwrap() = alloc::process_cpu_seconds();
        self.line(&format!("{} started", phase.name()));
    }

    fn advance(&self, phase: Phase, done: u64) {
        self.maybe_abort(phase);
        let mut st = self.state.lock().unwrap();
        let Some(total) = st.0.filter(|&t| t > 0) else {
            return;
        };
        let tenth = done * 10 / total;
        if tenth > st.1 && st.2.elapsed() >= Self::EVERY && done < total {
            *st = (st.0, tenth, std::time::Instant::now());
            drop(st);
            self.line(&format!("{} {} %", phase.name(), tenth * 10));
        }
    }

    fn step(&self, p: &Progress) {
        self.maybe_abort(Phase::Solve);
        let mut st = self.state.lock().unwrap();
        if st.2.elapsed() >= Self::EVERY {
            st.2 = std::time::Instant::now();
            drop(st);
            self.line(&format!(
                "solve step {}, residual {:.3e}",
                p.iteration, p.residual
            ));
        }
    }
}

impl Reporter {
    /// Quiet on ranks other than 0 (under MPI), which print their progress lines only.
    pub fn new(quiet: bool) -> Reporter {
        Reporter {
            tty: std::io::stderr().is_terminal(),
            quiet: quiet || !crate::dist::is_root(),
            bar: Mutex::new(None),
            phases: Mutex::new(Vec::new()),
            last_step: Mutex::new(None),
            ranks: RankLines::new(),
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
        if let Some(r) = &self.ranks {
            r.begin(phase, total);
        }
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
    fn advance(&self, phase: Phase, done: u64) {
        if let Some(r) = &self.ranks {
            r.advance(phase, done);
        }
        if let Some(b) = self.bar.lock().unwrap().as_ref() {
            b.set_position(done);
        }
    }
    fn step(&self, p: &Progress) {
        if let Some(r) = &self.ranks {
            r.step(p);
        }
        *self.last_step.lock().unwrap() = Some(*p);
        if let Some(b) = self.bar.lock().unwrap().as_ref() {
            if p.iteration.is_multiple_of(16) || p.iteration < 16 {
                b.set_message(format!("step {}, residual {:.3e}", p.iteration, p.residual));
            }
        }
    }
    fn note(&self, _phase: Phase, text: &str) {
        // Under mpirun every rank's notes are its own (the hierarchical solver's link
        // factors computed on that rank, for one), so each prints them as rank lines.
        if let Some(r) = &self.ranks {
            r.line(text);
            return;
        }
        if self.quiet {
            return;
        }
        match self.bar.lock().unwrap().as_ref() {
            Some(b) => b.println(text),
            None => eprintln!("  {text}"),
        }
    }
    fn end(&self, phase: Phase, elapsed: Duration) {
        if let Some(r) = &self.ranks {
            let cpu = match (
                *r.cpu_at_begin.lock().unwrap(),
                alloc::process_cpu_seconds(),
            ) {
                (Some(a), Some(b)) => format!(" (CPU {:.2} s)", b - a),
                _ => String::new(),
            };
            r.line(&format!(
                "{} done in {:.3} s{cpu}, peak heap {}",
                phase.name(),
                elapsed.as_secs_f64(),
                human_bytes(alloc::peak() as u64)
            ));
        }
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
