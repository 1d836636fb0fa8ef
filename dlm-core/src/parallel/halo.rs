//! Arrays split into slabs of planes among the ranks, with halo exchange.
//!
//! Every rank keeps the whole array (replicated storage), but *owns* a contiguous block of its
//! planes along the slowest axis (y in 2D, z in 3D) and computes only those. A plane is
//! contiguous in memory (`plane_len` values), so a block of planes is one slice. Before a
//! stencil reads across the block's ends, [`HaloPlan::exchange`] copies the planes it needs
//! from the ranks that own them (point to point, one message per neighbour and direction).
//! Values outside a rank's planes and halos are stale: [`PlaneSplit::gather`] makes the whole
//! array valid on every rank (output, checkpoints).

use super::{Comm, share};
use std::ops::Range;

/// Which rank owns which planes of one array.
#[derive(Clone, Debug, PartialEq)]
pub struct PlaneSplit {
    /// Values per plane.
    pub plane_len: usize,
    /// Planes of the array.
    pub planes: usize,
    /// Every rank's planes, in rank order; they tile `0..planes`.
    pub own: Vec<Range<usize>>,
}

impl PlaneSplit {
    /// The ownership that matches a slab solve of the unknown planes `sub` (the shares of
    /// [`share`] of `sub.len()`, offset by `sub.start`), the first rank also owning the planes
    /// below `sub` and the last those above. `None` when a rank would get no unknown plane.
    pub fn new(plane_len: usize, planes: usize, sub: Range<usize>, size: usize) -> Option<Self> {
        if sub.len() < size || sub.end > planes {
            return None;
        }
        let mut own: Vec<Range<usize>> = (0..size)
            .map(|r| {
                let s = share(sub.len(), size, r);
                sub.start + s.start..sub.start + s.end
            })
            .collect();
        own[0].start = 0;
        own[size - 1].end = planes;
        Some(Self { plane_len, planes, own })
    }

    /// The values of `r`'s planes, as a range of flat indices.
    pub fn values(&self, r: usize) -> Range<usize> {
        self.own[r].start * self.plane_len..self.own[r].end * self.plane_len
    }

    /// Make the whole array `a` valid on every rank: every rank's planes to every rank (one
    /// all-gather). `buf` is scratch.
    pub fn gather(&self, comm: &dyn Comm, a: &mut [f64], buf: &mut Vec<f64>) {
        let me = comm.rank();
        let counts: Vec<usize> = (0..comm.size()).map(|r| self.values(r).len()).collect();
        buf.clear();
        buf.extend_from_slice(&a[self.values(me)]);
        comm.all_gather(buf, a, &counts);
    }
}

fn intersect(a: &Range<usize>, b: &Range<usize>) -> Range<usize> {
    let (s, e) = (a.start.max(b.start), a.end.min(b.end));
    s..e.max(s)
}

/// The planes each rank needs of a set of arrays: its *footprint* (from the lowest first to
/// the highest last plane it owns of any of them) widened by `width` planes on each side.
#[derive(Clone, Debug)]
pub struct HaloPlan {
    splits: Vec<PlaneSplit>,
    /// `need[i][r]`: the planes of array `i` that rank `r` reads.
    need: Vec<Vec<Range<usize>>>,
}

impl HaloPlan {
    /// The plan of the arrays `splits` for stencils `width` planes wide.
    pub fn new(splits: &[PlaneSplit], width: usize) -> Self {
        let all: Vec<usize> = (0..splits.len()).collect();
        Self::subset(splits, &all, width)
    }

    /// The plan of the arrays `which` of `all`, with the footprint taken over `all` (so that
    /// plans of different subsets of the same arrays agree on what each rank computes).
    pub fn subset(all: &[PlaneSplit], which: &[usize], width: usize) -> Self {
        let splits: Vec<PlaneSplit> = which.iter().map(|&i| all[i].clone()).collect();
        let size = all.first().map_or(1, |s| s.own.len());
        let foot: Vec<Range<usize>> = (0..size)
            .map(|r| {
                let lo = all.iter().map(|s| s.own[r].start).min().unwrap_or(0);
                let hi = all.iter().map(|s| s.own[r].end).max().unwrap_or(0);
                lo..hi
            })
            .collect();
        let need = splits
            .iter()
            .map(|s| foot.iter().map(|f| f.start.saturating_sub(width)..(f.end + width).min(s.planes)).collect())
            .collect();
        Self { splits, need }
    }

    /// The planes of array `i` rank `r` reads (its own among them).
    pub fn needed(&self, i: usize, r: usize) -> Range<usize> {
        self.need[i][r].clone()
    }

    /// Per array, the planes that go from rank `from` to rank `to`.
    fn blocks(&self, from: usize, to: usize) -> impl Iterator<Item = (usize, Range<usize>)> + '_ {
        self.splits.iter().enumerate().map(move |(i, s)| (i, intersect(&s.own[from], &self.need[i][to])))
    }

    fn count(&self, from: usize, to: usize) -> usize {
        self.blocks(from, to).map(|(i, p)| p.len() * self.splits[i].plane_len).sum()
    }

    /// Values this rank sends and receives per exchange, and the messages (sent + received).
    pub fn traffic(&self, me: usize) -> (usize, usize, usize) {
        let size = self.splits.first().map_or(1, |s| s.own.len());
        let (mut out, mut inn, mut msgs) = (0, 0, 0);
        for q in (0..size).filter(|&q| q != me) {
            let (s, r) = (self.count(me, q), self.count(q, me));
            out += s;
            inn += r;
            msgs += usize::from(s > 0) + usize::from(r > 0);
        }
        (out, inn, msgs)
    }

    /// Copy into `arrays` (in the order of the plan's splits) the planes this rank needs from
    /// the ranks that own them. Collective: every rank calls it with its arrays.
    pub fn exchange(&self, comm: &dyn Comm, arrays: &mut [&mut [f64]]) {
        assert_eq!(arrays.len(), self.splits.len(), "one array per split");
        let (me, size) = (comm.rank(), comm.size());
        let peers: Vec<usize> = (0..size).filter(|&q| q != me).collect();
        let mut outgoing: Vec<(usize, Vec<f64>)> = Vec::new();
        for &q in &peers {
            if self.count(me, q) == 0 {
                continue;
            }
            let mut v = Vec::with_capacity(self.count(me, q));
            for (i, p) in self.blocks(me, q) {
                let l = self.splits[i].plane_len;
                v.extend_from_slice(&arrays[i][p.start * l..p.end * l]);
            }
            outgoing.push((q, v));
        }
        let mut incoming: Vec<(usize, Vec<f64>)> =
            peers.iter().filter(|&&q| self.count(q, me) > 0).map(|&q| (q, vec![0.0; self.count(q, me)])).collect();
        {
            let sends: Vec<(usize, &[f64])> = outgoing.iter().map(|(q, v)| (*q, &v[..])).collect();
            let mut recvs: Vec<(usize, &mut [f64])> = incoming.iter_mut().map(|(q, v)| (*q, &mut v[..])).collect();
            comm.exchange(&sends, &mut recvs);
        }
        for (q, v) in &incoming {
            let mut at = 0;
            for (i, p) in self.blocks(*q, me) {
                let l = self.splits[i].plane_len;
                let n = p.len() * l;
                arrays[i][p.start * l..p.end * l].copy_from_slice(&v[at..at + n]);
                at += n;
            }
        }
    }
}

/// Sums that must come out bitwise as one rank's left-to-right sums over whole arrays: rank 0
/// adds its values to `acc` (zeros), passes `acc` to rank 1, which goes on, and so on; the last
/// rank's `acc` is then every rank's. `add(acc)` adds this rank's values in array order. The
/// ranks work one after the other (N − 1 messages, then one all-gather of `acc.len()` values).
pub fn chained_sums(comm: &dyn Comm, acc: &mut [f64], mut add: impl FnMut(&mut [f64])) {
    let (me, size) = (comm.rank(), comm.size());
    acc.iter_mut().for_each(|v| *v = 0.0);
    for r in 0..size {
        if r == me {
            add(acc);
        }
        if r + 1 < size {
            // Round r: rank r hands its sums to rank r + 1 (the others take part with nothing).
            if me == r {
                comm.exchange(&[(r + 1, &acc[..])], &mut []);
            } else if me == r + 1 {
                comm.exchange(&[], &mut [(r, &mut acc[..])]);
            } else {
                comm.exchange(&[], &mut []);
            }
        }
    }
    let n = acc.len();
    let mut counts = vec![0; size];
    counts[size - 1] = n;
    let mine = if me == size - 1 { acc.to_vec() } else { Vec::new() };
    comm.all_gather(&mine, acc, &counts);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parallel::ThreadComm;

    fn on_ranks<R: Send>(size: usize, f: impl Fn(&ThreadComm) -> R + Sync) -> Vec<R> {
        std::thread::scope(|s| {
            let hs: Vec<_> = ThreadComm::group(size).into_iter().map(|c| s.spawn(|| f(&{ c }))).collect();
            hs.into_iter().map(|h| h.join().unwrap()).collect()
        })
    }

    /// Law: owned planes tile the array in rank order, each rank holds at least one of `sub`,
    /// and a split with more ranks than planes of `sub` is refused.
    #[test]
    fn splits_tile_the_planes() {
        for size in 1..=4 {
            for (planes, sub) in [(9, 0..9), (10, 1..9), (11, 1..11), (7, 0..6)] {
                let s = PlaneSplit::new(3, planes, sub.clone(), size).unwrap();
                assert_eq!(s.own[0].start, 0);
                assert_eq!(s.own[size - 1].end, planes);
                assert!(s.own.windows(2).all(|w| w[0].end == w[1].start));
                assert!(s.own.iter().all(|o| !intersect(o, &sub).is_empty()));
            }
        }
        assert!(PlaneSplit::new(1, 5, 1..4, 4).is_none());
    }

    /// Law: after an exchange every rank holds, on every plane it needs of each array (its own,
    /// and `width` beyond its footprint), the owner's values; the other planes are untouched.
    /// Two arrays with different ownerships, widths 1 and 3, 2–4 thread-ranks.
    #[test]
    fn exchange_fills_the_halos() {
        for size in 2..=4 {
            for width in [1, 3] {
                let splits = [PlaneSplit::new(4, 13, 0..13, size).unwrap(), PlaneSplit::new(2, 14, 1..13, size).unwrap()];
                let plan = HaloPlan::new(&splits, width);
                let value = |i: usize, q: usize| (1000 * i + q) as f64;
                let got = on_ranks(size, |c| {
                    let me = c.rank();
                    // Each rank writes its own planes with the value's index and the rest with -1.
                    let mut arrays: Vec<Vec<f64>> = splits
                        .iter()
                        .enumerate()
                        .map(|(i, s)| {
                            let own = s.values(me);
                            (0..s.planes * s.plane_len).map(|q| if own.contains(&q) { value(i, q) } else { -1.0 }).collect()
                        })
                        .collect();
                    let mut refs: Vec<&mut [f64]> = arrays.iter_mut().map(|a| &mut a[..]).collect();
                    plan.exchange(c, &mut refs);
                    arrays
                });
                for (r, arrays) in got.iter().enumerate() {
                    for (i, s) in splits.iter().enumerate() {
                        let need = plan.needed(i, r);
                        let foot_lo = splits.iter().map(|s| s.own[r].start).min().unwrap();
                        assert_eq!(need.start, foot_lo.saturating_sub(width));
                        for (q, v) in arrays[i].iter().enumerate() {
                            let plane = q / s.plane_len;
                            let want = if need.contains(&plane) || s.own[r].contains(&plane) { value(i, q) } else { -1.0 };
                            assert_eq!(*v, want, "{size} ranks, width {width}, rank {r}, array {i}, value {q}");
                        }
                    }
                }
            }
        }
    }

    /// Law: the gather leaves the whole array, every rank's planes included, on every rank; the
    /// chained sums equal one rank's left-to-right sum over the whole array bitwise.
    #[test]
    fn gather_and_chained_sums_match_one_rank() {
        let whole: Vec<f64> = (0..5 * 11).map(|q| ((q * 7919) % 101) as f64 * 0.1 + 1e-3 / (q + 1) as f64).collect();
        let serial = whole.iter().fold(0.0, |s, v| s + v * v);
        for size in 1..=4 {
            let split = PlaneSplit::new(5, 11, 1..10, size).unwrap();
            let got = on_ranks(size, |c| {
                let me = c.rank();
                let mut a: Vec<f64> = whole.iter().enumerate().map(|(q, v)| if split.values(me).contains(&q) { *v } else { f64::NAN }).collect();
                let mut acc = [0.0];
                chained_sums(c, &mut acc, |acc| {
                    for v in &a[split.values(me)] {
                        acc[0] += v * v;
                    }
                });
                split.gather(c, &mut a, &mut Vec::new());
                (a, acc[0])
            });
            for (r, (a, s)) in got.iter().enumerate() {
                assert!(a.iter().zip(&whole).all(|(x, y)| x.to_bits() == y.to_bits()), "{size} ranks, rank {r}: gather");
                assert_eq!(s.to_bits(), serial.to_bits(), "{size} ranks, rank {r}: {s} vs {serial}");
            }
        }
    }

    /// Law: `all_max` is the element-wise maximum on every rank.
    #[test]
    fn all_max_is_the_maximum() {
        let got = on_ranks(3, |c| {
            let mut v = [c.rank() as f64, -(c.rank() as f64), 5.0];
            c.all_max(&mut v);
            v
        });
        assert!(got.iter().all(|v| *v == [2.0, 0.0, 5.0]));
    }
}
