//! [`Comm`] over MPI's world communicator (rsmpi), cargo feature `mpi`.
//!
//! MPI is initialised with `MPI_THREAD_FUNNELED`: only the thread that called [`init`] (the
//! time loop's) calls MPI; rayon's workers never do.

use super::Comm;
use mpi::Count;
use mpi::collective::SystemOperation;
use mpi::datatype::{Partition, PartitionMut};
use mpi::environment::Universe;
use mpi::topology::{Communicator, SimpleCommunicator};
use mpi::traits::{CommunicatorCollectives, Destination, Source};

/// MPI for the life of the process: finalised when dropped.
pub struct MpiSession {
    _universe: Universe,
    /// The world communicator as a [`Comm`].
    pub comm: MpiComm,
}

/// Whether this process was started by an MPI launcher (`mpirun`/`mpiexec` of Open MPI or
/// MPICH, or Slurm's `srun` with PMI/PMIx): only then is MPI initialised, so that `dlm` built
/// with the feature and started on its own stays a plain one-process program.
pub fn launched_by_mpi() -> bool {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "PMI_RANK", "MPI_LOCALNRANKS"]
        .iter()
        .any(|v| std::env::var_os(v).is_some())
}

/// Initialise MPI (funneled threading); `None` if it was already initialised or fails to.
pub fn init() -> Option<MpiSession> {
    let (universe, _threading) = mpi::initialize_with_threading(mpi::Threading::Funneled)?;
    let world = universe.world();
    let comm = MpiComm { rank: world.rank() as usize, size: world.size() as usize };
    Some(MpiSession { _universe: universe, comm })
}

/// Stop every rank of the world communicator with exit code `code` (`MPI_Abort`): what a rank
/// that hit an error calls so that the others, waiting in a collective, do not hang.
pub fn abort(code: i32) -> ! {
    SimpleCommunicator::world().abort(code)
}

/// The world communicator (a handle; cheap to copy and share between threads).
#[derive(Copy, Clone, Debug)]
pub struct MpiComm {
    rank: usize,
    size: usize,
}

fn counts_displs(counts: &[usize]) -> (Vec<Count>, Vec<Count>) {
    let c: Vec<Count> = counts.iter().map(|&n| Count::try_from(n).expect("an MPI message above 2^31 values")).collect();
    let d: Vec<Count> = c
        .iter()
        .scan(0 as Count, |at, &n| {
            let d = *at;
            *at += n;
            Some(d)
        })
        .collect();
    (c, d)
}

impl Comm for MpiComm {
    fn rank(&self) -> usize {
        self.rank
    }

    fn size(&self) -> usize {
        self.size
    }

    fn all_to_all(&self, send: &[f64], send_counts: &[usize], recv: &mut [f64], recv_counts: &[usize]) {
        let (sc, sd) = counts_displs(send_counts);
        let (rc, rd) = counts_displs(recv_counts);
        let s = Partition::new(send, sc, sd);
        let mut r = PartitionMut::new(recv, rc, rd);
        SimpleCommunicator::world().all_to_all_varcount_into(&s, &mut r);
    }

    fn all_gather(&self, mine: &[f64], recv: &mut [f64], counts: &[usize]) {
        let (c, d) = counts_displs(counts);
        let mut r = PartitionMut::new(recv, c, d);
        SimpleCommunicator::world().all_gather_varcount_into(mine, &mut r);
    }

    fn all_and(&self, v: bool) -> bool {
        let mut out = 0i32;
        SimpleCommunicator::world().all_reduce_into(&i32::from(v), &mut out, SystemOperation::min());
        out == 1
    }

    fn all_max(&self, v: &mut [f64]) {
        let mine = v.to_vec();
        SimpleCommunicator::world().all_reduce_into(&mine[..], v, SystemOperation::max());
    }

    fn exchange(&self, sends: &[(usize, &[f64])], recvs: &mut [(usize, &mut [f64])]) {
        let world = SimpleCommunicator::world();
        let rank = |q: usize| world.process_at_rank(q as mpi::topology::Rank);
        mpi::request::scope(|scope| {
            let mut requests = Vec::with_capacity(sends.len() + recvs.len());
            for (q, buf) in recvs.iter_mut() {
                requests.push(rank(*q).immediate_receive_into(scope, &mut **buf));
            }
            for (q, v) in sends {
                requests.push(rank(*q).immediate_send(scope, *v));
            }
            for r in requests {
                r.wait();
            }
        });
    }
}
