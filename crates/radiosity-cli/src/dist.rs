//! Which rank this process is, and the communicator the solve runs on.
//!
//! Built with the `mpi` feature and started by an MPI launcher (`mpirun`, `srun`), the
//! process initializes MPI and solves its share of the scene ([`radiosity::distribute`]);
//! rank 0 alone prints the summary and writes files, the other ranks print only their
//! progress lines and end after the solve. Otherwise (no feature, or no launcher) it is
//! the one process it always was.

use radiosity::distribute::{Communicator, Single};
use std::cell::RefCell;
use std::sync::OnceLock;

/// (rank, size) of this process, set once by [`start`].
static RANKS: OnceLock<(usize, usize)> = OnceLock::new();

thread_local! {
    /// The communicator, on the main thread (MPI handles stay on the thread that made them).
    static COMM: RefCell<Option<Box<dyn Communicator>>> = const { RefCell::new(None) };
}

/// This process's rank (0 without MPI).
pub fn rank() -> usize {
    RANKS.get().map_or(0, |r| r.0)
}

/// Number of ranks (1 without MPI).
pub fn size() -> usize {
    RANKS.get().map_or(1, |r| r.1)
}

/// Whether this process prints and writes: rank 0.
pub fn is_root() -> bool {
    rank() == 0
}

/// `rank r/N` for messages, when there is more than one rank.
pub fn label() -> Option<String> {
    (size() > 1).then(|| format!("rank {}/{}", rank(), size()))
}

/// Print `rank r/N: text` on stderr in one write: the launcher forwards every rank's
/// stderr, and pieces of a line written apart would interleave with other ranks' lines.
pub fn line(text: &str) {
    use std::io::Write;
    let line = match label() {
        Some(l) => format!("{l}: {text}\n"),
        None => format!("{text}\n"),
    };
    let _ = std::io::stderr().lock().write_all(line.as_bytes());
}

/// Run `f` with this process's communicator ([`Single`] without MPI).
pub fn with<R>(f: impl FnOnce(&dyn Communicator) -> R) -> R {
    COMM.with(|c| match c.borrow().as_deref() {
        Some(comm) => f(comm),
        None => f(&Single),
    })
}

/// Whether a launcher started this process as one rank of several: the variables
/// OpenMPI's `mpirun` (`OMPI_COMM_WORLD_SIZE`), PMIx (`PMIX_RANK`, Slurm's `srun
/// --mpi=pmix`) or PMI-2 (`PMI_SIZE`) set; `RADIOSITY_MPI=1` forces MPI on.
#[cfg(feature = "mpi")]
fn launched() -> bool {
    ["OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "PMI_RANK"]
        .iter()
        .any(|v| std::env::var_os(v).is_some())
        || std::env::var("RADIOSITY_MPI").is_ok_and(|v| v == "1")
}

/// Start MPI when built with it and launched by an MPI launcher; otherwise one process.
pub fn start() {
    #[cfg(feature = "mpi")]
    if launched() {
        if let Some(universe) = mpi::initialize() {
            let comm = over_mpi::Mpi::new(universe);
            let _ = RANKS.set((comm.rank(), comm.size()));
            COMM.with(|c| *c.borrow_mut() = Some(Box::new(comm)));
            return;
        }
    }
    let _ = RANKS.set((0, 1));
}

/// Finish MPI (when started) before a successful exit.
pub fn finish() {
    COMM.with(|c| drop(c.borrow_mut().take()));
}

/// End a failed run: with several ranks, every rank of the job (MPI_Abort, which makes
/// the launcher exit non-zero and name this rank); otherwise this process.
pub fn fail(code: i32) -> ! {
    #[cfg(feature = "mpi")]
    if size() > 1 {
        over_mpi::abort(code);
    }
    std::process::exit(code)
}

/// Whether the command keeps every rank after its solve ([`keep_ranks`]).
static KEEP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// This command distributes more than its solve (the ray tracer's rows): its ranks stay
/// after the solve, and it ends them itself ([`end_unless_root`]).
pub fn keep_ranks() {
    KEEP.store(true, std::sync::atomic::Ordering::Relaxed);
}

/// Where a command's solve (or its loading of a saved solution) is done: ranks other than
/// 0 end here, unless the command keeps them ([`keep_ranks`]).
pub fn after_solve() {
    if !KEEP.load(std::sync::atomic::Ordering::Relaxed) {
        end_unless_root();
    }
}

/// On ranks other than 0, after their share of the work: finish MPI and exit, leaving
/// the printing and writing to rank 0.
pub fn end_unless_root() {
    if !is_root() {
        finish();
        std::process::exit(0);
    }
}

#[cfg(feature = "mpi")]
mod over_mpi {
    use mpi::datatype::PartitionMut;
    use mpi::traits::*;
    use mpi::Count;
    use radiosity::distribute::Communicator as Ranks;
    use std::cell::Cell;

    /// MPI_COMM_WORLD; dropping it finalizes MPI.
    pub struct Mpi {
        world: mpi::topology::SimpleCommunicator,
        sent: Cell<u64>,
        // Dropped last: MPI_Finalize.
        _universe: mpi::environment::Universe,
    }

    impl Mpi {
        pub fn new(universe: mpi::environment::Universe) -> Mpi {
            Mpi {
                world: universe.world(),
                sent: Cell::new(0),
                _universe: universe,
            }
        }
    }

    impl Ranks for Mpi {
        fn rank(&self) -> usize {
            self.world.rank() as usize
        }
        fn size(&self) -> usize {
            self.world.size() as usize
        }
        fn all_gather_into(&self, local: &[f64], counts: &[usize], out: &mut [f64]) {
            let counts: Vec<Count> = counts.iter().map(|&c| c as Count).collect();
            let mut at: Count = 0;
            let displs: Vec<Count> = counts
                .iter()
                .map(|&c| {
                    let d = at;
                    at += c;
                    d
                })
                .collect();
            let mut part = PartitionMut::new(out, counts, displs);
            self.world.all_gather_varcount_into(local, &mut part);
            let to = (self.size() - 1) as u64;
            self.sent.set(self.sent.get() + local.len() as u64 * 8 * to);
        }
        fn barrier(&self) {
            self.world.barrier();
        }
        fn bytes_sent(&self) -> u64 {
            self.sent.get()
        }
    }

    pub fn abort(code: i32) -> ! {
        mpi::topology::SimpleCommunicator::world().abort(code)
    }
}
