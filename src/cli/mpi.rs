//! The MPI side of `fvpm sweep` (cargo feature `mpi`, rsmpi over the system MPI): the only file
//! that talks to MPI.
//!
//! `mpirun -n R fvpm sweep SWEEP.toml --out DIR` starts R processes. Each one initialises MPI
//! ([`MpiWorld::init`]), takes its rank r and the size R, and runs the cases
//! [`assign_cases`](crate::run::sweep_runner::assign_cases) gives it (r, r + R, …) into the
//! shared `DIR`, `--jobs` at a time. Then every process waits for all the others
//! ([`MpiWorld::wait_for_all`]), the per-case failure flags and the interrupted flag are combined
//! over the ranks ([`MpiWorld::max_over_ranks`]), and rank 0 rebuilds `DIR/sweep.csv` from the
//! case folders' `summary.json` (which therefore must lie on a file system every rank sees).
//!
//! Only the main thread calls MPI (the case workers and the solver's rayon pools never do), so
//! the threading level asked for is `MPI_THREAD_FUNNELED`.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use std::time::Duration;

use mpi::collective::SystemOperation;
use mpi::environment::Universe;
use mpi::topology::SimpleCommunicator;
use mpi::traits::{Communicator, CommunicatorCollectives};
use mpi::Threading;

use crate::error::FvpmError;

/// How often a process that waits for the others checks whether they are done.
const POLL: Duration = Duration::from_millis(50);

/// An initialised MPI environment (finalised when dropped).
pub(crate) struct MpiWorld {
    /// Keeps MPI initialised; `MPI_Finalize` runs when it is dropped.
    _universe: Universe,
    /// `MPI_COMM_WORLD`.
    world: SimpleCommunicator,
}

impl MpiWorld {
    /// Initialises MPI (`MPI_Init_thread` with `MPI_THREAD_FUNNELED`). Started without `mpirun`,
    /// the process is a singleton world of size 1 and the sweep runs as in the default build.
    pub(crate) fn init() -> Result<Self, FvpmError> {
        let (universe, _provided) = mpi::initialize_with_threading(Threading::Funneled)
            .ok_or_else(|| FvpmError::Run("MPI was already initialised in this process".to_owned()))?;
        let world = universe.world();
        Ok(MpiWorld { _universe: universe, world })
    }

    /// This process's rank in `MPI_COMM_WORLD` (0-based).
    pub(crate) fn rank(&self) -> usize {
        usize::try_from(self.world.rank()).unwrap_or(0)
    }

    /// Number of processes in `MPI_COMM_WORLD` (≥ 1).
    pub(crate) fn size(&self) -> usize {
        usize::try_from(self.world.size()).unwrap_or(1).max(1)
    }

    /// Returns once every process has called it (a barrier).
    ///
    /// A blocking `MPI_Barrier` busy-polls in OpenMPI: a rank that finished its cases early would
    /// spin a core at 100 % while the others still compute on the same node. So the barrier is
    /// the non-blocking `MPI_Ibarrier`, tested every [`POLL`] with a sleep in between; the cost is
    /// at most one poll interval of latency at the end of the sweep.
    pub(crate) fn wait_for_all(&self) {
        let mut request = self.world.immediate_barrier();
        loop {
            match request.test() {
                Ok(_) => return,
                Err(pending) => {
                    request = pending;
                    std::thread::sleep(POLL);
                }
            }
        }
    }

    /// The element-wise maximum of `local` over all ranks (`MPI_Allreduce` with `MPI_MAX`); every
    /// rank must pass a slice of the same length. With 0/1 flags this is a logical "or".
    pub(crate) fn max_over_ranks(&self, local: &[u8]) -> Vec<u8> {
        let mut global = vec![0u8; local.len()];
        self.world.all_reduce_into(local, &mut global[..], SystemOperation::max());
        global
    }
}
