//! Stopping long parallel work by unwinding from its progress callback, as a front end's
//! Ctrl-C does (the Python package): the rows not yet started must be skipped, not each
//! started once by rayon's join before it notices.

use radiosity::formfactor::{FormFactor, FormFactorMatrix};
use radiosity::geometry::ElementId;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Rows that take a little while and count themselves.
struct Slow {
    rows: AtomicUsize,
}

impl FormFactor for Slow {
    fn row(&self, _i: ElementId, out: &mut [f32]) {
        self.rows.fetch_add(1, Ordering::SeqCst);
        let t = std::time::Instant::now();
        while t.elapsed() < std::time::Duration::from_micros(200) {
            std::hint::spin_loop();
        }
        out.fill(0.0);
    }
}

struct Stop;

/// Once `progress` unwinds, at most a few rows per thread more are computed: a guard
/// for the `panic_fuse` in `FormFactorMatrix::compute` (without it, on four threads,
/// every piece of rayon's split still started a row after the stop: 770 of the 1000 rows
/// were computed after it).
#[test]
fn form_factor_rows_stop_soon_after_progress_unwinds() {
    let n = 1000;
    let ff = Slow {
        rows: AtomicUsize::new(0),
    };
    let stopped = AtomicBool::new(false);
    let at_stop = AtomicUsize::new(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(4)
        .build()
        .unwrap();
    let r = pool.install(|| {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            FormFactorMatrix::compute(&ff, n, u128::MAX, &|done| {
                if done >= 50 && !stopped.swap(true, Ordering::SeqCst) {
                    at_stop.store(ff.rows.load(Ordering::SeqCst), Ordering::SeqCst);
                }
                if stopped.load(Ordering::SeqCst) {
                    std::panic::resume_unwind(Box::new(Stop));
                }
            })
        }))
    });
    let Err(payload) = r else {
        panic!("the computation finished instead of unwinding");
    };
    assert!(payload.is::<Stop>());
    let after = ff.rows.load(Ordering::SeqCst) - at_stop.load(Ordering::SeqCst);
    assert!(after <= 16, "{after} rows computed after the stop (of {n})");
}
