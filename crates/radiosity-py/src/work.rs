//! Long work off the interpreter.
//!
//! The work runs on a worker thread while the calling thread waits with the GIL released
//! (so other Python threads run), waking every [`POLL`] to run Python's signal handlers:
//! Ctrl-C raises `KeyboardInterrupt` there. Progress reports travel from the worker to the
//! calling thread, which runs the Python callback (so it runs where the caller is, and an
//! exception it raises is an ordinary one) while the worker waits for it.
//!
//! Stopping: the worker is the library's, which knows nothing of Python. It reports
//! through an [`Observer`] — a phase begins, rows are done, a step finished — and at each
//! report [`Watch::checkpoint`] unwinds out of the library when the work was asked to
//! stop (Ctrl-C, or an exception in the callback). The unwinding uses
//! [`std::panic::resume_unwind`] with a private payload, which runs no panic hook and
//! prints nothing; it is caught at the worker's top and turned back into the Python
//! exception that asked for it. Everything the library held is dropped on the way: it
//! keeps no state between calls that an unwinding could leave half-made.
//!
//! The library reports after every form factor row and solver step, so the work usually
//! stops within milliseconds. Where it cannot stop (inside a render, which has no
//! reports) the exception is raised anyway after [`GRACE`], and the worker finishes in
//! the background, its result dropped.

use crate::errors;
use pyo3::prelude::*;
use radiosity::pipeline::{Observer, Phase};
use radiosity::solve::Progress;
use std::any::Any;
use std::panic::AssertUnwindSafe;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How often the waiting thread looks for signals (Ctrl-C).
const POLL: Duration = Duration::from_millis(50);
/// How long the waiting thread waits for stopped work to end before it raises the
/// exception anyway.
const GRACE: Duration = Duration::from_millis(500);

/// The unwinding payload of work that was asked to stop.
struct Stop;

/// What the worker tells the waiting thread.
pub enum Msg {
    /// A solver step finished; the worker continues once the sender is answered (or
    /// dropped).
    Progress(Progress, mpsc::Sender<()>),
    /// The work is over (its result is wherever the work put it).
    Done,
}

/// Shared by the waiting thread and the worker: whether to stop, why, and whether to
/// report steps.
pub struct Watch {
    stop: AtomicBool,
    error: Mutex<Option<PyErr>>,
    report_steps: bool,
    to_main: mpsc::Sender<Msg>,
}

impl Watch {
    /// A watch and the receiving end the waiting thread reads ([`wait`]); `report_steps`:
    /// send each solver step to it (there is a progress callback).
    pub fn new(report_steps: bool) -> (Watch, mpsc::Receiver<Msg>) {
        let (to_main, rx) = mpsc::channel();
        (
            Watch {
                stop: AtomicBool::new(false),
                error: Mutex::new(None),
                report_steps,
                to_main,
            },
            rx,
        )
    }

    /// Ask the work to stop, because of `err` (the first reason is kept).
    fn fail(&self, err: PyErr) {
        let mut e = self.error.lock().unwrap_or_else(|p| p.into_inner());
        if e.is_none() {
            *e = Some(err);
        }
        self.stop.store(true, Ordering::SeqCst);
    }

    /// The reason the work was stopped, if it was.
    fn take_error(&self) -> Option<PyErr> {
        self.error.lock().unwrap_or_else(|p| p.into_inner()).take()
    }

    /// Unwind out of the library when the work was asked to stop. Call it only from
    /// inside [`run`]'s work (or a worker that catches [`Stop`] as [`catch`] does).
    pub fn checkpoint(&self) {
        if self.stop.load(Ordering::Relaxed) {
            std::panic::resume_unwind(Box::new(Stop));
        }
    }

    /// Tell the waiting thread that the work is over.
    pub fn done(&self) {
        let _ = self.to_main.send(Msg::Done);
    }
}

impl Observer for Watch {
    fn begin(&self, _phase: Phase, _total: Option<u64>) {
        self.checkpoint();
    }
    fn advance(&self, _phase: Phase, _done: u64) {
        self.checkpoint();
    }
    fn step(&self, p: &Progress) {
        self.checkpoint();
        if self.report_steps {
            let (ack, answered) = mpsc::channel();
            if self.to_main.send(Msg::Progress(*p, ack)).is_ok() {
                let _ = answered.recv();
            }
            self.checkpoint();
        }
    }
    fn note(&self, _phase: Phase, _text: &str) {
        self.checkpoint();
    }
    fn end(&self, _phase: Phase, _elapsed: Duration) {
        self.checkpoint();
    }
}

/// Wait, with the GIL released, until the worker says [`Msg::Done`] (or is gone), or
/// until [`GRACE`] after the work was asked to stop: run `progress(step, residual)` for
/// each report and the signal handlers every [`POLL`]; an exception from either asks the
/// work to stop. Returns whether the worker is done.
pub fn wait(
    py: Python<'_>,
    watch: &Watch,
    rx: mpsc::Receiver<Msg>,
    progress: Option<&Py<PyAny>>,
) -> bool {
    let mut rx = rx;
    let mut stopped_at: Option<Instant> = None;
    loop {
        let (back, got) = py.detach(move || {
            let got = rx.recv_timeout(POLL);
            (rx, got)
        });
        rx = back;
        match got {
            Ok(Msg::Progress(p, ack)) => {
                if let (Some(cb), false) = (progress, watch.stop.load(Ordering::SeqCst)) {
                    if let Err(e) = cb.call1(py, (p.iteration, p.residual)) {
                        watch.fail(e);
                    }
                }
                drop(ack);
            }
            Ok(Msg::Done) | Err(RecvTimeoutError::Disconnected) => return true,
            Err(RecvTimeoutError::Timeout) => {}
        }
        if let Err(e) = py.check_signals() {
            watch.fail(e);
        }
        if watch.stop.load(Ordering::SeqCst) {
            let t = *stopped_at.get_or_insert_with(Instant::now);
            if t.elapsed() >= GRACE {
                return false;
            }
        }
    }
}

/// A panic's payload, or `None` for work that was asked to stop ([`Stop`]).
pub type Unwound = Option<Box<dyn Any + Send>>;

/// The result of work run under [`catch`].
pub type Caught<T> = Result<PyResult<T>, Unwound>;

/// Run `f`, turning a [`Stop`] unwinding into `Err(None)` and letting any other panic
/// through as `Err(Some(payload))`.
pub fn catch<T>(f: impl FnOnce() -> T) -> Result<T, Unwound> {
    std::panic::catch_unwind(AssertUnwindSafe(f)).map_err(|payload| {
        if payload.is::<Stop>() {
            None
        } else {
            Some(payload)
        }
    })
}

/// The result of work whose worker ended: the reason it was stopped if it was (even
/// when it finished anyway: the Ctrl-C came first), else its own result. A panic that
/// is not ours is resumed (pyo3 raises it as `PanicException`).
pub fn outcome<T>(watch: &Watch, result: Option<Caught<T>>) -> PyResult<T> {
    if let Some(e) = watch.take_error() {
        return Err(e);
    }
    match result {
        Some(Ok(r)) => r,
        Some(Err(Some(payload))) => std::panic::resume_unwind(payload),
        Some(Err(None)) | None => Err(errors::message("the work was stopped")),
    }
}

/// Where parallel work runs: rayon's global pool (all cores), or a pool of its own.
pub enum Pool {
    /// The global pool.
    Global,
    /// A pool of this many threads.
    Own(rayon::ThreadPool),
}

impl Pool {
    /// The pool for `threads` (1 to [`radiosity::defaults::MAX_THREADS`]; `None`: all
    /// cores, as the command line).
    pub fn new(threads: Option<i64>) -> PyResult<Pool> {
        let max = radiosity::defaults::MAX_THREADS;
        match threads {
            None => Ok(Pool::Global),
            Some(n) if n >= 1 && n as u64 <= max as u64 => rayon::ThreadPoolBuilder::new()
                .num_threads(n as usize)
                .build()
                .map(Pool::Own)
                .map_err(|e| errors::message(format!("cannot start {n} threads: {e}"))),
            Some(n) => Err(errors::argument(
                "threads",
                format!("{n} threads: give 1 to {max} (or None for all cores)"),
            )),
        }
    }

    /// Run `f` in the pool.
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match self {
            Pool::Global => f(),
            Pool::Own(p) => p.install(f),
        }
    }
}

/// Run `work` on a worker thread in `pool`, the calling thread waiting as [`wait`] does;
/// `progress(step, residual)` is called for each solver step the work reports through
/// its [`Watch`].
pub fn run<T: Send + 'static>(
    py: Python<'_>,
    pool: Pool,
    progress: Option<Py<PyAny>>,
    work: impl FnOnce(&Watch) -> PyResult<T> + Send + 'static,
) -> PyResult<T> {
    let (watch, rx) = Watch::new(progress.is_some());
    let watch = Arc::new(watch);
    let slot: Arc<Mutex<Option<Caught<T>>>> = Arc::new(Mutex::new(None));
    let (w, out) = (watch.clone(), slot.clone());
    std::thread::Builder::new()
        .name("radiosity-work".into())
        .spawn(move || {
            let r = catch(|| pool.install(|| work(&w)));
            *out.lock().unwrap_or_else(|p| p.into_inner()) = Some(r);
            w.done();
        })
        .map_err(|e| errors::message(format!("cannot start a worker thread: {e}")))?;
    wait(py, &watch, rx, progress.as_ref());
    let result = slot.lock().unwrap_or_else(|p| p.into_inner()).take();
    outcome(&watch, result)
}
