//! When the pair list must be rebuilt.
//!
//! The Verlet list holds every pair closer than R_i + R_j + gap + skin at its build, so it stays
//! whole while no two particles have closed in by more than the skin: certainly while each has
//! moved at most skin/2 from its reference position (the classic rule, [`RebuildTrigger::HalfSkin`]).
//! A tool ploughing through a resting bed breaks that rule near the tool at once, while the rest of
//! the bed has not moved at all, and every such rebuild sorts and lists the whole bed again.
//!
//! [`RebuildTrigger::CheckedMovers`] looks first: once some particle has passed skin/2 (a *mover*),
//! the pairs that may have closed in by more than the skin all have a mover in them (two resting
//! particles have closed in by at most skin/2 + skin/2). So each mover's neighbourhood is searched
//! at its current position — the resting particles through the last rebuild's grid (their
//! reference cells lie within one cell of any partner, since a reference is within skin/2 of its
//! particle and the cell is wider than a reach plus the skin), the movers through their own cells
//! now — and the list is rebuilt only when a pair within reach, R_i + R_j + gap, is missing from it.
//!
//! A search also measures the mover's *slack* s: how much nearer any particle off its list row may
//! come before it is within reach (at most skin/2, what the cells promise beyond those searched).
//! Two particles close in by at most the sum of their travels: the mover's own is its displacement
//! d since the search, and any other particle's at most what T = Σ (the step's longest particle
//! step) has grown by since; so the mover is searched again only once d + ΔT reaches s. (Bounding
//! both by ΔT, searching again at ΔT = s/2, searched 28 % more often in the duckbill run, whose
//! flung spheres drive T faster than most movers move.) Every step the list is whole by construction, and the rebuild comes at the first
//! step a pair within reach is missing, whenever the movers were searched. The wall list, which the
//! old rule tied to the same references, is rebuilt alone when T since its build
//! ([`Neighbours::wall_travel`]) and the farthest wall's travel together pass the skin its
//! candidates reach beyond contact. When more than an eighth of the bed moves (a pour), a rebuild
//! is cheaper than the check.

use super::grid::Grid;
use super::Neighbours;
use crate::particles::Particles;
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// What decides a full rebuild of the lists. A run keeps the rule it began with (checkpoint
/// layout 8 records it; older layouts continue under the rule they ran with), since the rebuilds
/// reorder the particles and so every sum.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum RebuildTrigger {
    /// Everything rebuilt as soon as any particle has moved skin/2 from its reference: every run
    /// before checkpoint layout 8, and their restarts.
    HalfSkin,
    /// Past skin/2, the movers' neighbourhoods are searched and the lists rebuilt only when a pair
    /// within reach is missing (this module's text). Every new run.
    #[default]
    CheckedMovers,
}

/// Movers a check takes on beyond which it rebuilds instead: an eighth of the particles, and a few.
fn mover_cap(n: usize) -> usize {
    n / 8 + 16
}

/// Movers per parallel task of the check (a fixed size, so nothing depends on the thread count;
/// each task writes its own movers' slacks).
const MOVER_CHUNK: usize = 64;

/// What the drift reads and fills of the lists ([`Neighbours::drift_view`]).
pub(crate) struct DriftView<'a> {
    /// The positions at the last rebuild.
    pub x_ref: &'a [DVec3],
    /// Per block of [`ROW_CHUNK`](super::ROW_CHUNK) particles: its largest squared displacement.
    pub chunk_disp2: &'a mut [f64],
    /// Per block: its particles displaced by more than √`mover2`, in index order.
    pub chunk_movers: &'a mut [Vec<u32>],
    /// The squared displacement past which a particle is a mover (∞: none collected).
    pub mover2: f64,
}

/// One check's view: the particles, the last rebuild's grid and the movers by their current cell.
struct Check<'a> {
    p: &'a Particles,
    grid: Grid,
    cell_start: &'a [u32],
    movers: &'a [(u32, u32)],
    row_start: &'a [u32],
    second: &'a [u32],
    gap: f64,
    half_skin: f64,
    /// The largest radius at the last rebuild.
    r_max: f64,
}

impl Check<'_> {
    /// Mover `m`'s slack: how much nearer than now any particle off its list row may come before it
    /// is within reach (at most skin/2, all that the cells promise beyond the ones searched);
    /// −∞ when one already is.
    fn slack(&self, m: usize) -> f64 {
        let (p, grid) = (self.p, &self.grid);
        let xm = p.position[m];
        // of the 27 cells around the mover's, those that can hold a particle nearer than
        // R_m + R_j + the JKR reach + the slack (at most skin/2) now, or its reference position
        // (skin/2 from it): the others' particles would fail the distance test below
        let d = p.radius[m] + self.r_max + self.gap + 2.0 * self.half_skin;
        let [(x0, x1), (y0, y1), (z0, z1)] = grid.reach_cells(xm, d);
        let mut slack = self.half_skin;
        for z in z0..=z1 {
            for y in y0..=y1 {
                // a row of up to three cells, contiguous in the linear index
                let (lo, hi) = (grid.linear([x0, y, z]), grid.linear([x1, y, z]) + 1);
                // every particle whose reference lies in them (the resting ones among them), in
                // a tight scan of their contiguous positions and radii: nearly all are farther
                // than reach + slack (164 looked at a search in the duckbill run, 4.6 % nearer);
                // the others are tested as before, so the pass lets through a little more than
                // they need (the slack at the row's start, a margin for the sums' rounding)
                let (a, b) = (self.cell_start[lo] as usize, self.cell_start[hi] as usize);
                let (xs, rs) = (&p.position[a..b], &p.radius[a..b]);
                let far = p.radius[m] + self.gap + slack;
                for (k, (&xj, &rj)) in xs.iter().zip(rs).enumerate() {
                    let near = (far + rj) * (1.0 + 1e-9);
                    if (xj - xm).length_squared() >= near * near {
                        continue;
                    }
                    if !self.nearest_is_listed(m, a + k, &mut slack) {
                        return f64::NEG_INFINITY;
                    }
                }
                // the movers now in them
                let (lo, hi) = (lo as u32, hi as u32);
                let a = self.movers.partition_point(|&(k, _)| k < lo);
                let b = self.movers.partition_point(|&(k, _)| k < hi);
                for &(_, j) in &self.movers[a..b] {
                    if !self.nearest_is_listed(m, j as usize, &mut slack) {
                        return f64::NEG_INFINITY;
                    }
                }
            }
        }
        slack
    }

    /// Narrows `slack` by particle `j` if it is off `m`'s list and nearer than reach + slack;
    /// false if it is off the list and within reach (R_m + R_j + the JKR reach).
    #[inline]
    fn nearest_is_listed(&self, m: usize, j: usize, slack: &mut f64) -> bool {
        let p = self.p;
        let reach = p.radius[m] + p.radius[j] + self.gap;
        let d2 = (p.position[j] - p.position[m]).length_squared();
        let near = reach + *slack;
        if j == m || d2 >= near * near || self.listed(m, j) {
            return true;
        }
        if d2 <= reach * reach {
            return false;
        }
        *slack = slack.min(d2.sqrt() - reach);
        true
    }

    /// Whether the pair (i, j) is in the list (stored in the row of the smaller index).
    fn listed(&self, i: usize, j: usize) -> bool {
        let (a, b) = (i.min(j), i.max(j) as u32);
        let (lo, hi) = (self.row_start[a] as usize, self.row_start[a + 1] as usize);
        self.second[lo..hi].contains(&b)
    }
}

impl Neighbours {
    /// The drift's view of the lists: the reference positions, and for each block of
    /// [`ROW_CHUNK`](super::ROW_CHUNK) particles a slot for its largest squared displacement and a
    /// list for its movers, the particles farther than skin/2 from their reference (collected only
    /// under [`RebuildTrigger::CheckedMovers`], where [`Neighbours::pairs_still_hold`] reads them).
    pub(crate) fn drift_view(&mut self, n: usize) -> DriftView<'_> {
        let chunks = n.div_ceil(super::ROW_CHUNK);
        if self.chunk_disp2.len() != chunks {
            super::refill(&mut self.chunk_disp2, chunks, 0.0);
        }
        // kept, not refilled: each block's list keeps the room it has grown
        self.chunk_movers.resize_with(chunks, Vec::new);
        let mover2 = match self.trigger {
            RebuildTrigger::CheckedMovers => self.trigger_squared(),
            RebuildTrigger::HalfSkin => f64::INFINITY,
        };
        DriftView {
            x_ref: &self.x_ref,
            chunk_disp2: &mut self.chunk_disp2,
            chunk_movers: &mut self.chunk_movers,
            mover2,
        }
    }

    /// Under [`RebuildTrigger::CheckedMovers`], after the drift's longest step `step`: whether the
    /// wall list must be rebuilt, because the particles' summed longest steps since its build
    /// ([`Neighbours::wall_travel`]) and the farthest wall's travel `walls_moved` could together
    /// have closed a gap by more than the skin its candidates reach beyond contact (a millionth of
    /// the skin and a picometre kept back for the rounding).
    pub(crate) fn walls_need_rebuild(&mut self, step: f64, walls_moved: f64) -> bool {
        self.wall_travel += step;
        self.wall_travel + walls_moved > self.skin * (1.0 - 1e-6) - 1e-12
    }

    /// Under [`RebuildTrigger::CheckedMovers`], after the drift (largest squared displacement
    /// `disp2` since the rebuild, longest step `step` of any particle): whether the pair list still
    /// holds every pair within reach at the current positions (this module's text). False asks for
    /// a full rebuild; so does a bed with more movers than the check takes on.
    ///
    /// A mover's check holds while no particle can have closed in on it by its slack: each check
    /// records the distance all particles together may still travel, the sum of each step's
    /// longest step, before that mover is searched again. Which steps rebuild does not depend on
    /// when the movers were searched (a rebuild comes at the first step a pair within reach is
    /// missing), so the record is not saved and a restored run searches every mover once more.
    /// Allocates nothing once its scratch has grown.
    pub(crate) fn pairs_still_hold(&mut self, p: &Particles, disp2: f64, step: f64) -> bool {
        let n = p.len();
        if n != self.x_ref.len() {
            return false;
        }
        self.travel += step;
        let limit2 = self.trigger_squared();
        if disp2 <= limit2 {
            self.movers.clear();
            self.mover_expiry.clear();
            return true;
        }
        // this step's movers (the drift's, block by block: in index order), each with the record
        // of its last search (merged from the last step's movers, which are in index order too)
        let cap = mover_cap(n);
        if self.chunk_movers.iter().map(Vec::len).sum::<usize>() > cap {
            return false;
        }
        self.next_movers.clear();
        self.next_expiry.clear();
        self.expired.clear();
        let mut q = 0;
        for block in &self.chunk_movers {
            for &i in block {
                while q < self.movers.len() && self.movers[q] < i {
                    q += 1;
                }
                let (expiry, origin) = match self.movers.get(q) {
                    Some(&m) if m == i => self.mover_expiry[q],
                    _ => (f64::NEG_INFINITY, DVec3::ZERO),
                };
                if expiry <= self.travel + (p.position[i as usize] - origin).length() {
                    self.expired.push(self.next_movers.len() as u32);
                }
                self.next_movers.push(i);
                self.next_expiry.push((expiry, origin));
            }
        }
        std::mem::swap(&mut self.movers, &mut self.next_movers);
        std::mem::swap(&mut self.mover_expiry, &mut self.next_expiry);
        if !self.expired.is_empty() && !self.search_expired(p) {
            return false;
        }
        self.rebuilds_avoided += 1;
        true
    }

    /// Searches the expired movers' neighbourhoods (`expired` holds their places in `movers`);
    /// records each one's next search, or returns false if a pair within reach is missing.
    fn search_expired(&mut self, p: &Particles) -> bool {
        if self.grid.is_none() && !self.recover_grid(p) {
            return false;
        }
        let Some(grid) = self.grid else {
            return false;
        };
        self.mover_cells.clear();
        self.mover_cells.extend(
            self.movers
                .iter()
                .map(|&m| (grid.linear(grid.coords(p.position[m as usize])) as u32, m)),
        );
        self.mover_cells.sort_unstable();
        let check = Check {
            p,
            grid,
            cell_start: &self.cell_start,
            movers: &self.mover_cells,
            row_start: &self.pairs.row_start,
            second: &self.pairs.second,
            gap: self.gap_pair,
            half_skin: 0.5 * self.skin,
            r_max: self.grid_r_max,
        };
        let movers = &self.movers;
        super::refill(&mut self.slack, self.expired.len(), 0.0);
        self.slack
            .par_chunks_mut(MOVER_CHUNK)
            .zip(self.expired.par_chunks(MOVER_CHUNK))
            .for_each(|(out, ks)| {
                for (s, &k) in out.iter_mut().zip(ks) {
                    *s = check.slack(movers[k as usize] as usize);
                }
            });
        self.mover_searches += self.expired.len() as u64;
        if self.slack.contains(&f64::NEG_INFINITY) {
            return false;
        }
        // two particles close in by at most the sum of their travels: the mover's own displacement
        // from here, and the other's at most the growth of the total of the longest steps; a
        // millionth of the slack and a picometre kept back for the rounding
        for (&k, &s) in self.expired.iter().zip(&self.slack) {
            let m = self.movers[k as usize] as usize;
            self.mover_expiry[k as usize] = (self.travel + s * (1.0 - 1e-6) - 1e-12, p.position[m]);
        }
        true
    }

    /// The last rebuild's grid and cell ranges, found again from the reference positions (a
    /// restored run: the grid is a function of the positions the rebuild saved, and the particles
    /// are still in its cell order). False, asking for a rebuild, if they are not in cell order.
    fn recover_grid(&mut self, p: &Particles) -> bool {
        let (grid, _) = self.grid_over(&self.x_ref, &p.radius);
        self.grid_r_max = p.radius.iter().copied().fold(0.0, f64::max);
        let nc = grid.cells();
        self.cell_start.clear();
        self.cell_start.resize(nc + 1, 0);
        let mut last = 0;
        for &x in &self.x_ref {
            let c = grid.linear(grid.coords(x));
            if c < last {
                return false;
            }
            last = c;
            self.cell_start[c + 1] += 1;
        }
        for c in 0..nc {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.grid = Some(grid);
        true
    }

    /// Pairs within reach (R_i + R_j + the JKR reach) at the current positions that the list does
    /// not hold, by brute force over all pairs: what a whole list leaves empty (for tests; O(N²)).
    pub fn pairs_missing(&self, p: &Particles) -> Vec<(usize, usize)> {
        let pl = &self.pairs;
        let mut out = Vec::new();
        for i in 0..p.len() {
            let row = &pl.second[pl.row_start[i] as usize..pl.row_start[i + 1] as usize];
            for j in i + 1..p.len() {
                let reach = p.radius[i] + p.radius[j] + self.gap_pair;
                let d: DVec3 = p.position[j] - p.position[i];
                if d.length_squared() <= reach * reach && !row.contains(&(j as u32)) {
                    out.push((i, j));
                }
            }
        }
        out
    }
}
