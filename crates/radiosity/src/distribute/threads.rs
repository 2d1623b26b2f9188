//! Several ranks as threads of one process, exchanging through shared memory: for
//! checking in `cargo test`, without MPI, that a distributed solve does not depend on the
//! rank count.

use super::Communicator;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Barrier, Mutex};

struct Shared {
    barrier: Barrier,
    slots: Mutex<Vec<Vec<f64>>>,
}

/// One rank of [`run_ranks`].
pub struct ThreadRank {
    rank: usize,
    size: usize,
    shared: Arc<Shared>,
    sent: AtomicU64,
}

impl Communicator for ThreadRank {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.size
    }
    fn all_gather_into(&self, local: &[f64], counts: &[usize], out: &mut [f64]) {
        debug_assert_eq!(counts[self.rank], local.len());
        self.shared.slots.lock().unwrap_or_else(|e| e.into_inner())[self.rank] = local.to_vec();
        self.shared.barrier.wait();
        {
            let slots = self.shared.slots.lock().unwrap_or_else(|e| e.into_inner());
            let mut at = 0;
            for s in slots.iter() {
                out[at..at + s.len()].copy_from_slice(s);
                at += s.len();
            }
        }
        // Nobody may overwrite a slot before every rank has read them all.
        self.shared.barrier.wait();
        self.sent.fetch_add(
            (local.len() * 8 * (self.size - 1)) as u64,
            Ordering::Relaxed,
        );
    }
    fn barrier(&self) {
        self.shared.barrier.wait();
    }
    fn bytes_sent(&self) -> u64 {
        self.sent.load(Ordering::Relaxed)
    }
}

/// Run `work` on `size` ranks, each on its own thread, and return their results in rank
/// order. A panic on one rank is a broken invariant of the caller's test; it leaves the
/// others waiting at their next exchange, so keep `work` free of them.
pub fn run_ranks<T: Send>(size: usize, work: impl Fn(&ThreadRank) -> T + Sync) -> Vec<T> {
    let size = size.max(1);
    let shared = Arc::new(Shared {
        barrier: Barrier::new(size),
        slots: Mutex::new(vec![Vec::new(); size]),
    });
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..size)
            .map(|rank| {
                let comm = ThreadRank {
                    rank,
                    size,
                    shared: shared.clone(),
                    sent: AtomicU64::new(0),
                };
                let work = &work;
                s.spawn(move || work(&comm))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            .collect()
    })
}
