//! Running one scene on several processes (ranks).
//!
//! The decomposition code (the slab transform solver, [`crate::solver::SlabTransformSolver`])
//! talks to the other ranks only through the [`Comm`] trait, so that it is written and tested
//! without MPI: [`ThreadComm`] runs N "ranks" as threads of one process (the unit tests), and
//! `MpiComm` (cargo feature `mpi`, module `mpi_comm`) is the same three collectives over MPI's
//! world communicator.
//!
//! What is distributed today (docs/mpi.md): the stencil work of the fluid step, each rank on its
//! block of planes of the slowest axis with halo exchanges ([`halo`]), and the direct
//! transform solves on the same slabs (each rank transforms the lines of its slab along the
//! local axes, an all-to-all transpose makes the slab axis local, the fused
//! transform–divide–inverse pass runs on the rank's share of lines, and the transpose is
//! undone). Reductions keep the one-rank order, so the result is bitwise that of one rank.

pub mod halo;
#[cfg(feature = "mpi")]
pub mod mpi_comm;

#[cfg(feature = "mpi")]
pub use mpi_comm::MpiComm;

use std::ops::Range;
use std::sync::{Arc, Barrier, Mutex};

/// The collectives the decomposition needs. Every rank calls each of them in the same order
/// (they are collective: a rank that skips one hangs the others).
pub trait Comm: Send + Sync {
    /// This rank, `0..size()`.
    fn rank(&self) -> usize;
    /// Number of ranks.
    fn size(&self) -> usize;
    /// Personalised all-to-all: `send` holds `send_counts[q]` values for rank `q`, in rank
    /// order; `recv` receives `recv_counts[q]` values from rank `q`, in rank order.
    fn all_to_all(&self, send: &[f64], send_counts: &[usize], recv: &mut [f64], recv_counts: &[usize]);
    /// All-gather: `mine` (`counts[rank()]` values) from every rank into `recv`, in rank order.
    fn all_gather(&self, mine: &[f64], recv: &mut [f64], counts: &[usize]);
    /// Whether `v` holds on every rank.
    fn all_and(&self, v: bool) -> bool;
    /// Element-wise maximum over the ranks, in place (order-free, so bitwise the same on every
    /// rank and for every rank count). The values must not be NaN.
    fn all_max(&self, v: &mut [f64]);
    /// Point-to-point exchange: send each `(rank, values)` of `sends` and receive each
    /// `(rank, buffer)` of `recvs` (exactly the buffer's length from that rank), at most one
    /// message per pair and direction. Every rank calls it at the same point (an empty list
    /// is fine): with [`ThreadComm`] it is collective.
    fn exchange(&self, sends: &[(usize, &[f64])], recvs: &mut [(usize, &mut [f64])]);
}

/// The share of `n` items that rank `r` of `size` holds: contiguous blocks, the first
/// `n mod size` ranks one item more (the 2DECOMP&FFT convention).
pub fn share(n: usize, size: usize, r: usize) -> Range<usize> {
    let (q, rem) = (n / size, n % size);
    let start = r * q + r.min(rem);
    start..start + q + usize::from(r < rem)
}

/// N ranks as threads of one process, for tests: each collective is a barrier-separated
/// exchange through shared mailboxes. Make one with [`ThreadComm::group`] and move one member
/// into each thread.
pub struct ThreadComm {
    rank: usize,
    shared: Arc<Shared>,
}

struct Shared {
    size: usize,
    barrier: Barrier,
    /// What each rank posted for the current collective.
    posted: Mutex<Vec<Vec<f64>>>,
}

impl ThreadComm {
    /// The members of a group of `size` ranks, rank order.
    pub fn group(size: usize) -> Vec<ThreadComm> {
        let shared = Arc::new(Shared { size, barrier: Barrier::new(size), posted: Mutex::new(vec![Vec::new(); size]) });
        (0..size).map(|rank| ThreadComm { rank, shared: shared.clone() }).collect()
    }

    /// Post `v`, wait for every rank's, and read what `f` needs from all of them.
    fn post<R>(&self, v: Vec<f64>, f: impl FnOnce(&[Vec<f64>]) -> R) -> R {
        self.shared.posted.lock().unwrap_or_else(|e| e.into_inner())[self.rank] = v;
        self.shared.barrier.wait();
        let r = f(&self.shared.posted.lock().unwrap_or_else(|e| e.into_inner()));
        // Nobody posts the next collective's values before everyone has read these.
        self.shared.barrier.wait();
        r
    }
}

impl Comm for ThreadComm {
    fn rank(&self) -> usize {
        self.rank
    }

    fn size(&self) -> usize {
        self.shared.size
    }

    fn all_to_all(&self, send: &[f64], send_counts: &[usize], recv: &mut [f64], recv_counts: &[usize]) {
        let (me, size) = (self.rank, self.shared.size);
        // Post the send counts (as f64, exact below 2^53) ahead of the values, so that a
        // receiver finds its block in the sender's post.
        let mut post: Vec<f64> = send_counts.iter().map(|&n| n as f64).collect();
        post.extend_from_slice(send);
        self.post(post, |all| {
            let mut at = 0;
            for (q, &n) in recv_counts.iter().enumerate() {
                let theirs = &all[q];
                let offset = size + theirs[..me].iter().map(|&c| c as usize).sum::<usize>();
                assert_eq!(theirs[me] as usize, n, "ThreadComm::all_to_all: rank {q} sends {} values to rank {me}, which expects {n}", theirs[me]);
                recv[at..at + n].copy_from_slice(&theirs[offset..offset + n]);
                at += n;
            }
        })
    }

    fn all_gather(&self, mine: &[f64], recv: &mut [f64], counts: &[usize]) {
        self.post(mine.to_vec(), |all| {
            let mut at = 0;
            for (q, &n) in counts.iter().enumerate() {
                recv[at..at + n].copy_from_slice(&all[q][..n]);
                at += n;
            }
        })
    }

    fn all_and(&self, v: bool) -> bool {
        self.post(vec![if v { 1.0 } else { 0.0 }], |all| all.iter().all(|x| x[0] == 1.0))
    }

    fn all_max(&self, v: &mut [f64]) {
        self.post(v.to_vec(), |all| {
            for theirs in all {
                for (m, t) in v.iter_mut().zip(theirs) {
                    *m = m.max(*t);
                }
            }
        })
    }

    fn exchange(&self, sends: &[(usize, &[f64])], recvs: &mut [(usize, &mut [f64])]) {
        let me = self.rank;
        // The post: for each message its destination and length, then its values.
        let mut post = vec![sends.len() as f64];
        for (q, v) in sends {
            post.push(*q as f64);
            post.push(v.len() as f64);
        }
        for (_, v) in sends {
            post.extend_from_slice(v);
        }
        self.post(post, |all| {
            for (q, buf) in recvs.iter_mut() {
                let theirs = &all[*q];
                let n = theirs[0] as usize;
                let mut at = 1 + 2 * n;
                let mut found = false;
                for m in 0..n {
                    let (dest, len) = (theirs[1 + 2 * m] as usize, theirs[2 + 2 * m] as usize);
                    if dest == me {
                        assert!(!found, "ThreadComm::exchange: rank {q} sends two messages to rank {me}");
                        assert_eq!(len, buf.len(), "ThreadComm::exchange: rank {q} sends {len} values to rank {me}, which expects {}", buf.len());
                        buf.copy_from_slice(&theirs[at..at + len]);
                        found = true;
                    }
                    at += len;
                }
                assert!(found, "ThreadComm::exchange: rank {me} expects a message from rank {q}, which sends none");
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Law: the shares of `n` items tile `0..n` in rank order, sizes differing by at most one.
    #[test]
    fn shares_tile_the_range() {
        for n in 1..40 {
            for size in 1..=n.min(7) {
                let s: Vec<_> = (0..size).map(|r| share(n, size, r)).collect();
                assert_eq!(s[0].start, 0);
                assert_eq!(s[size - 1].end, n);
                assert!(s.windows(2).all(|w| w[0].end == w[1].start));
                let (lo, hi) = (s.iter().map(|r| r.len()).min().unwrap(), s.iter().map(|r| r.len()).max().unwrap());
                assert!(hi - lo <= 1 && lo >= 1, "n {n} size {size}: {s:?}");
            }
        }
    }
}
