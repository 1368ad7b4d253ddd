//! Whether the contact lists fit the particles they were built for: the check that lets the pair
//! stage and the gather index the particle arrays and the lists without a bounds check on every
//! load (`step::pairs`, `step::gather`).
//!
//! Those two loops make about fifteen indexed loads a candidate pair; with a bounds check each (a
//! compare and a branch), the checks were an eighth of the instructions a particle-step on the
//! reference bed. The lists are public fields and come back from checkpoints, so nothing in the
//! types says their indices are in range: [`Neighbours::fit`] says it, from the lists alone (one
//! pass over each index, in vector compares), and a checkpoint whose lists do not fit is refused
//! on restore. The stages do not pay that pass every step: [`Neighbours::fits_checked`] makes it
//! once after each build of the lists (a build clears its record) and then compares lengths, since
//! between builds nothing changes an index — the stages write histories and outputs only, and a
//! [`Simulation`](crate::Simulation) lends its lists out read-only — while a change in the number
//! of particles or of any list's entries shows in the lengths.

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

/// The lengths of the particles and the lists when they were last found to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct FitStamp([usize; 10]);

impl FitStamp {
    fn of(nb: &Neighbours, p: &Particles) -> Self {
        let (pl, wl) = (&nb.pairs, &nb.walls);
        FitStamp([
            p.len(),
            pl.row_start.len(),
            pl.second.len(),
            pl.history.len(),
            pl.out.len(),
            pl.rolling.len(),
            pl.second_start.len(),
            pl.second_pairs.len(),
            wl.start.len(),
            wl.out.len(),
        ])
    }
}

impl Neighbours {
    /// True when both contact lists fit `p` (see [`PairList::fits`], [`WallContactList::fits`])
    /// and so do the particle arrays ([`Particles::arrays_fit`]).
    pub fn fit(&self, p: &Particles) -> bool {
        let n = p.len();
        p.arrays_fit() && self.pairs.fits(n) && self.walls.fits(n)
    }

    /// [`Neighbours::fit`], in full the first time after the lists were built (or restored) and
    /// recorded; after that, while the lengths are the recorded ones, the particle arrays' lengths
    /// alone (the module's text).
    pub(crate) fn fits_checked(&mut self, p: &Particles) -> bool {
        let stamp = FitStamp::of(self, p);
        if self.fit_stamp == Some(stamp) {
            return p.arrays_fit();
        }
        let fits = self.fit(p);
        self.fit_stamp = fits.then_some(stamp);
        fits
    }

    /// [`Neighbours::fits_checked`] without recording: the full check unless the lengths are
    /// those recorded since the lists were last built.
    pub(crate) fn fits_recorded(&self, p: &Particles) -> bool {
        if self.fit_stamp == Some(FitStamp::of(self, p)) {
            return p.arrays_fit();
        }
        self.fit(p)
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

    /// The record spares the full check only until the lists are built again, and never a change
    /// of length.
    #[test]
    fn the_record_is_kept_until_the_next_build() {
        let mut p = Particles::default();
        for v in [&mut p.position, &mut p.velocity, &mut p.angular_velocity] {
            v.resize(3, Default::default());
        }
        for v in [&mut p.radius, &mut p.inv_mass, &mut p.inv_inertia] {
            v.resize(3, 1.0);
        }
        p.id = vec![0, 1, 2];
        p.material = vec![0; 3];
        p.force.resize(3, Default::default());
        p.torque.resize(3, Default::default());
        let mut nb = Neighbours {
            pairs: list(),
            walls: WallContactList {
                start: vec![0; 4],
                ..Default::default()
            },
            ..Default::default()
        };
        assert!(nb.fits_checked(&p) && nb.fit_stamp.is_some());
        // an index changed in place is not looked for again (nothing between builds does that) …
        nb.pairs.second[2] = 7;
        assert!(nb.fits_recorded(&p) && nb.fits_checked(&p));
        // … until the lists are built again, which clears the record (the retired wall list
        // put back as a build would make it anew: every length as recorded)
        nb.retire_walls();
        nb.walls = WallContactList {
            start: vec![0; 4],
            ..Default::default()
        };
        assert!(!nb.fits_recorded(&p) && !nb.fits_checked(&p));
        nb.pairs.second[2] = 2;
        assert!(nb.fits_checked(&p));
        // a length that changed is checked in full
        nb.pairs.second.push(1);
        assert!(!nb.fits_checked(&p));
        nb.pairs.second.pop();
        p.id.push(3);
        assert!(!nb.fits_checked(&p));
    }
}
