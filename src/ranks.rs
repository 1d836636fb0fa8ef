//! Several MPI ranks (`mpirun -n N dlm run SCENE`; cargo feature `mpi`, docs/mpi.md).
//!
//! Without the feature, or when `dlm` was not started by an MPI launcher, this is one rank and
//! every function here is a no-op. With N > 1 ranks every rank builds the same simulation; the
//! stencil work and the transform solves are split among them in slabs of planes
//! (`dlm_core::parallel`, `NavierStokes::distribute`); rank 0 writes the output (summary.json,
//! history.csv, frames and checkpoints, the fields gathered to it), the others write theirs
//! into a private temporary folder that is removed at the end. Scenes with particles are refused on
//! more than one rank for now.

use anyhow::Result;
use dlm_core::Dim;
use dlm_core::sim::Simulation;
use std::path::PathBuf;

#[cfg(feature = "mpi")]
mod imp {
    use dlm_core::parallel::mpi_comm::{self, MpiComm, MpiSession};
    use std::sync::{Mutex, OnceLock};

    /// The MPI session of this process, when started by a launcher (taken by [`end`]).
    static SESSION: Mutex<Option<MpiSession>> = Mutex::new(None);
    /// Its world communicator.
    pub static COMM: OnceLock<MpiComm> = OnceLock::new();

    pub fn start() {
        if mpi_comm::launched_by_mpi()
            && let Some(s) = mpi_comm::init()
        {
            let _ = COMM.set(s.comm);
            *SESSION.lock().unwrap_or_else(|e| e.into_inner()) = Some(s);
        }
    }

    pub fn end() {
        drop(SESSION.lock().unwrap_or_else(|e| e.into_inner()).take());
    }

    pub fn rank_size() -> (usize, usize) {
        use dlm_core::parallel::Comm;
        COMM.get().map_or((0, 1), |c| (c.rank(), c.size()))
    }

    pub fn abort(code: i32) -> ! {
        mpi_comm::abort(code)
    }
}

#[cfg(not(feature = "mpi"))]
mod imp {
    pub fn start() {}
    pub fn end() {}
    pub fn rank_size() -> (usize, usize) {
        (0, 1)
    }
    pub fn abort(code: i32) -> ! {
        std::process::exit(code)
    }
}

/// Initialise MPI when this process was started by an MPI launcher (feature `mpi`).
pub fn start() {
    imp::start();
}

/// Finalise MPI (before the process exits normally).
pub fn end() {
    imp::end();
}

/// This rank and the number of ranks ((0, 1) without MPI).
pub fn rank_size() -> (usize, usize) {
    imp::rank_size()
}

/// Whether this rank writes the output (rank 0, or the only one).
pub fn is_root() -> bool {
    rank_size().0 == 0
}

/// Refuse a command that does not use several ranks (all but `run` and `bench`): N copies would
/// write the same files.
pub fn one_rank_only() -> Result<()> {
    let (_, size) = rank_size();
    if size > 1 {
        anyhow::bail!("only `dlm run` and `dlm bench` run on several MPI ranks; run this command without mpirun (started on {size} ranks)");
    }
    Ok(())
}

/// On several ranks, report `e` naming this rank and stop every rank (`MPI_Abort`, exit code
/// 1): the others may be waiting for this one in a collective. On one rank, return.
pub fn fail(e: &anyhow::Error) {
    let (rank, size) = rank_size();
    if size > 1 {
        eprintln!("error on rank {rank} of {size}: {e:#}");
        eprintln!("stopping all {size} ranks");
        imp::abort(1);
    }
}

/// The output folder of this rank: `out` on rank 0, a fresh private temporary folder on the
/// others (they compute the same state; only rank 0 writes it). `resume` is refused on several
/// ranks for now.
pub fn output_folder(out: PathBuf, resume: bool) -> Result<PathBuf> {
    let (rank, size) = rank_size();
    if size > 1 && resume {
        anyhow::bail!("--resume on {size} ranks is not supported yet: resume the run on one rank");
    }
    if rank == 0 {
        return Ok(out);
    }
    let dir = std::env::temp_dir().join(format!("dlm-rank{rank}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).map_err(|e| anyhow::anyhow!("rank {rank}: cannot create {}: {e}", dir.display()))?;
    Ok(dir)
}

/// Remove a non-root rank's temporary output folder (see [`output_folder`]).
pub fn finish(out: &std::path::Path) {
    if !is_root() {
        let _ = std::fs::remove_dir_all(out);
    }
}

/// Split the simulation's transform solves among the ranks (no-op on one rank). Refuses, with
/// the counts: particles on several ranks (not supported yet), and more ranks than cells along
/// an axis the solves split.
pub fn distribute<D: Dim>(sim: &mut Simulation<D>) -> Result<()> {
    let (_, size) = rank_size();
    if size == 1 {
        return Ok(());
    }
    if let Some(p) = &sim.particles {
        anyhow::bail!(
            "the scene has {} particle(s): particles on several ranks are not supported yet (only fluid-only scenes run \
             on {size} ranks); run it on one rank",
            p.particles.len()
        );
    }
    let n = sim.fluid.grid.n;
    let names = ["x", "y", "z"];
    // The slab axis is the last one (y in 2D, z in 3D); the solves also split x or y.
    let last = D::N - 1;
    if n[last] < size {
        anyhow::bail!(
            "{size} ranks, but the grid has only {} cells along {}, the axis split into slabs: run on at most {} ranks",
            n[last],
            names[last],
            n[last]
        );
    }
    #[cfg(feature = "mpi")]
    {
        use dlm_core::fluid::StepError;
        use dlm_core::solver::SolveError;
        let Some(&comm) = imp::COMM.get() else { return Ok(()) };
        if let Err(e) = sim.fluid.distribute(std::sync::Arc::new(comm)) {
            if let StepError::SolverSetup { source: SolveError::TooManyRanks { axis, unknowns, ranks } } = &e {
                anyhow::bail!(
                    "{ranks} ranks, but a transform solve has only {unknowns} unknowns along {} (the grid has {} cells \
                     along it) to split among them: run on at most {unknowns} ranks",
                    names[*axis],
                    n[*axis]
                );
            }
            return Err(e.into());
        }
    }
    if is_root() {
        if sim.fluid.is_split() {
            eprintln!(
                "running on {size} ranks: the stencils and the transform solves split into slabs of {} planes with halo exchange, \
                 the output gathered to and written by rank 0 (docs/mpi.md)",
                names[last]
            );
        } else {
            eprintln!(
                "running on {size} ranks: the transform solves split into slabs, the stencils on the whole box on every rank \
                 (periodic {} or a solve split along another axis), the output written by rank 0 (docs/mpi.md)",
                names[last]
            );
        }
    }
    Ok(())
}
