//! Whether the contact lists fit the particles they were built for: the check that lets the pair
//! stage and the gather index the particle arrays and the lists without a bounds check on every
//! load (`step::pairs`, `step::gather`).
//!
//! Those two loops make about fifteen indexed loads a candidate pair; with a bounds check each (a
//! compare and a branch), the checks were an eighth of the instructions a particle-step on the
//! reference bed. The lists are public fields and come back from checkpoints, so nothing in the
//! types says their indices are in range: [`Neighbours::fit`] says it, from the lists alone, once a
//! step (the pair stage checks the rows it reads, the gather the index it reads: one pass over
//! each, in vector compares: about 1 % of a particle-step), and a checkpoint whose lists do not fit is refused on restore.

use super::{Neighbours, PairList, WallContactList};
use crate::particles::Particles;

/// Lanes of the passes below: eight `u32`, one AVX2 register, each lane folded on its own so the
/// compiler keeps them in vector registers.
const LANES: usize = 8;

/// True when `start` rises from 0 to `end` in `n + 1` entries (a CSR row index over `n` rows).
fn rises(start: &[u32], n: usize, end: usize) -> bool {
    if start.len() != n + 1 || start[0] != 0 || start[n] as usize != end {
        return false;
    }
    // a fall anywhere sets a lane's flag: no early exit
    let (a, b) = (&start[..n], &start[1..]);
    let mut falls = [0u32; LANES];
    for (ca, cb) in a.chunks_exact(LANES).zip(b.chunks_exact(LANES)) {
        for l in 0..LANES {
            falls[l] |= u32::from(ca[l] > cb[l]);
        }
    }
    let tail = n - n % LANES;
    let tail_falls = a[tail..].iter().zip(&b[tail..]).any(|(x, y)| x > y);
    falls == [0; LANES] && !tail_falls
}

/// True when every index in `idx` is below `n`.
fn below(idx: &[u32], n: usize) -> bool {
    let Ok(n) = u32::try_from(n) else {
        return true;
    };
    // a lane's flag set by any index at or past n (compares and ors: SSE2 has no unsigned max)
    let mut over = [0u32; LANES];
    let chunks = idx.chunks_exact(LANES);
    let tail = chunks.remainder();
    for c in chunks {
        for l in 0..LANES {
            over[l] |= u32::from(c[l] >= n);
        }
    }
    over == [0; LANES] && tail.iter().all(|&x| x < n)
}

impl Particles {
    /// True when every per-particle array holds [`Particles::len`] entries.
    pub fn arrays_fit(&self) -> bool {
        let n = self.len();
        [
            self.position.len(),
            self.velocity.len(),
            self.angular_velocity.len(),
            self.radius.len(),
            self.inv_mass.len(),
            self.inv_inertia.len(),
            self.material.len(),
            self.force.len(),
            self.torque.len(),
        ]
        .iter()
        .all(|&l| l == n)
    }
}

impl PairList {
    /// True when the list is a list over `n` particles: [`PairList::rows_fit`] and
    /// [`PairList::columns_fit`].
    pub fn fits(&self, n: usize) -> bool {
        self.rows_fit(n) && self.columns_fit(n)
    }

    /// True when the rows fit `n` particles (what the pair stage reads): their starts rise from 0
    /// to the pair count, every per-pair array holds that count (the EPSD springs that or none)
    /// and every second particle is below `n`. The row totals are scratch, sized by the pair
    /// stage, and not part of it.
    pub fn rows_fit(&self, n: usize) -> bool {
        let m = self.second.len();
        rises(&self.row_start, n, m)
            && self.history.len() == m
            && self.out.len() == m
            && (self.rolling.is_empty() || self.rolling.len() == m)
            && below(&self.second, n)
    }

    /// True when the second particles' index fits `n` particles (what the gather reads): its
    /// starts rise from 0 to its length and each entry names a pair of the list with an output.
    pub fn columns_fit(&self, n: usize) -> bool {
        let m = self.second.len().min(self.out.len());
        rises(&self.second_start, n, self.second_pairs.len()) && below(&self.second_pairs, m)
    }
}

impl WallContactList {
    /// True when the list's starts rise from 0 to its output count over `n` particles (what the
    /// gather reads; the wall stage indexes with bounds checks).
    pub fn fits(&self, n: usize) -> bool {
        rises(&self.start, n, self.out.len())
    }
}

impl Neighbours {
    /// True when both contact lists fit `p` (see [`PairList::fits`], [`WallContactList::fits`])
    /// and so do the particle arrays ([`Particles::arrays_fit`]).
    pub fn fit(&self, p: &Particles) -> bool {
        let n = p.len();
        p.arrays_fit() && self.pairs.fits(n) && self.walls.fits(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn list() -> PairList {
        // three particles: pairs (0, 1), (0, 2), (1, 2)
        PairList {
            row_start: vec![0, 2, 3, 3],
            second: vec![1, 2, 2],
            history: vec![Default::default(); 3],
            rolling: vec![],
            out: vec![Default::default(); 3],
            row_total: vec![],
            second_start: vec![0, 0, 1, 3],
            second_pairs: vec![0, 1, 2],
        }
    }

    #[test]
    fn a_built_list_fits_and_each_fault_is_found() {
        assert!(list().fits(3));
        assert!(!list().fits(2), "second particle 2 of two particles");
        assert!(PairList {
            row_start: vec![0],
            second_start: vec![0],
            ..Default::default()
        }
        .fits(0));
        let faults: [fn(&mut PairList); 8] = [
            |l| l.second[2] = 3,
            |l| l.row_start[1] = 4,
            |l| l.row_start[0] = 1,
            |l| l.row_start.truncate(3),
            |l| {
                l.history.pop();
            },
            |l| l.rolling = vec![Default::default(); 2],
            |l| l.second_start[1] = 2,
            |l| l.second_pairs[0] = 3,
        ];
        for (k, f) in faults.iter().enumerate() {
            let mut l = list();
            f(&mut l);
            assert!(!l.fits(3), "fault {k} not found");
        }
    }
}
