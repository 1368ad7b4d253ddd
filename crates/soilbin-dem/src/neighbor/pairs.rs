//! The particle–particle list: candidates from the half stencil, the second-particle index, and the
//! history carried from the old list.

use super::grid::Grid;
use super::{refill, Neighbours, PairHistory, PairList, PairOutput, ROW_CHUNK};
use crate::particles::Particles;
use glam::DVec3;
use rayon::prelude::*;

/// The half-stencil search of one rebuild: the cell-sorted particles and their grid.
struct Stencil<'a> {
    p: &'a Particles,
    grid: Grid,
    cell_start: &'a [u32],
    cell_of: &'a [u32],
    /// Skin plus the JKR reach (m).
    skin_gap: f64,
}

impl Stencil<'_> {
    /// Calls `f(j)` for every candidate j > i within reach of particle i: the rest of i's own cell,
    /// then the 13 forward cells of the half stencil (`grid::HALF_STENCIL`, in its order). A cell's
    /// neighbours along the grid's fastest axis are next to it in the particle order, so the cells
    /// are scanned as five runs of consecutive particles: i's own cell with the next one along x,
    /// then the rows of up to three cells at (y + 1, z), (y − 1, z + 1), (y, z + 1) and
    /// (y + 1, z + 1), each scanned over its particles' positions and radii alone.
    #[inline]
    fn visit(&self, i: usize, mut f: impl FnMut(u32)) {
        let (p, grid) = (self.p, &self.grid);
        let xi = p.position[i];
        let ri = p.radius[i];
        let sg = self.skin_gap;
        let c = self.cell_of[i] as usize;
        let [nx, ny, nz] = grid.dims;
        let (cx, cy, cz) = (c % nx, (c / nx) % ny, c / (nx * ny));
        let mut scan = |lo: usize, hi: usize| {
            let (xs, rs) = (&p.position[lo..hi], &p.radius[lo..hi]);
            for (k, (&xj, &rj)) in xs.iter().zip(rs).enumerate() {
                let reach = ri + rj + sg;
                if (xj - xi).length_squared() < reach * reach {
                    f((lo + k) as u32);
                }
            }
        };
        let start = |cell: usize| self.cell_start[cell] as usize;
        // the rest of i's cell and the cell after it along x ([1, 0, 0])
        scan(i + 1, start(if cx + 1 < nx { c + 2 } else { c + 1 }));
        // a row of cells x − 1 ..= x + 1 (those inside the grid) at (y, z)
        let (x0, x1) = (cx.saturating_sub(1), (cx + 1).min(nx - 1));
        let mut row = |y: usize, z: usize| {
            scan(
                start(grid.linear([x0, y, z])),
                start(grid.linear([x1, y, z]) + 1),
            )
        };
        if cy + 1 < ny {
            row(cy + 1, cz);
        }
        if cz + 1 < nz {
            for y in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
                row(y, cz + 1);
            }
        }
    }
}

impl Neighbours {
    pub(super) fn build_pairs(&mut self, p: &Particles, grid: Grid) {
        let n = p.len();
        let stencil = Stencil {
            p,
            grid,
            cell_start: &self.cell_start,
            cell_of: &self.cell_of,
            skin_gap: self.gap_pair + self.skin,
        };
        // Pass 1: the candidates of each chunk of rows, searched once, and each row's count.
        let chunks = n.div_ceil(ROW_CHUNK);
        let mut found = std::mem::take(&mut self.found);
        found.resize_with(chunks, Vec::new);
        let pl = &mut self.pairs;
        refill(&mut pl.row_start, n + 1, 0);
        pl.row_start[1..]
            .par_chunks_mut(ROW_CHUNK)
            .zip(found[..chunks].par_iter_mut())
            .enumerate()
            .for_each(|(ch, (rows, list))| {
                list.clear();
                for (k, slot) in rows.iter_mut().enumerate() {
                    // grown by 1/32 as the lists are (`refill`), not doubled by `push`
                    if list.capacity() - list.len() < 64 {
                        list.reserve_exact(list.len() / 32 + 64);
                    }
                    let before = list.len();
                    stencil.visit(ch * ROW_CHUNK + k, |j| list.push(j));
                    *slot = (list.len() - before) as u32;
                }
            });
        for i in 0..n {
            pl.row_start[i + 1] += pl.row_start[i];
        }
        let total = pl.row_start[n] as usize;
        refill(&mut pl.second, total, 0);
        refill(&mut pl.history, total, PairHistory::default());
        refill(
            &mut pl.rolling,
            if self.rolling_springs { total } else { 0 },
            DVec3::ZERO,
        );
        refill(&mut pl.out, total, PairOutput::default());
        // Pass 2: each chunk's candidates copied into the list, the history carried from the old one.
        let old = &self.old_pairs;
        let perm = &self.perm;
        let row_start = &pl.row_start;
        let mut tasks = Vec::with_capacity(chunks);
        {
            let (mut s, mut h, mut r) =
                (&mut pl.second[..], &mut pl.history[..], &mut pl.rolling[..]);
            for ch in 0..chunks {
                let r0 = ch * ROW_CHUNK;
                let r1 = ((ch + 1) * ROW_CHUNK).min(n);
                let len = (row_start[r1] - row_start[r0]) as usize;
                let (s0, s1) = s.split_at_mut(len);
                let (h0, h1) = h.split_at_mut(len);
                // the rolling springs are all there or none
                let (q0, q1) = r.split_at_mut(if r.is_empty() { 0 } else { len });
                tasks.push((r0, r1, s0, h0, q0));
                s = s1;
                h = h1;
                r = q1;
            }
        }
        let has_old = !old.row_start.is_empty();
        tasks
            .into_par_iter()
            .zip(found[..chunks].par_iter())
            .for_each(|((r0, r1, s, h, roll), list)| {
                s.copy_from_slice(list);
                if !has_old {
                    return;
                }
                let base = row_start[r0] as usize;
                for i in r0..r1 {
                    for k in row_start[i] as usize - base..row_start[i + 1] as usize - base {
                        if let Some((hist, spring)) = carried(old, perm[i], perm[s[k] as usize]) {
                            h[k] = hist;
                            if let Some(r) = roll.get_mut(k) {
                                *r = spring;
                            }
                        }
                    }
                }
            });
        self.found = found;
        self.index_by_second(n, total);
    }

    /// The second-particle CSR of the pair list: for each particle, the pairs where it is second,
    /// pair indices increasing.
    fn index_by_second(&mut self, n: usize, total: usize) {
        let pl = &mut self.pairs;
        refill(&mut pl.second_start, n + 1, 0);
        for &j in &pl.second {
            pl.second_start[j as usize + 1] += 1;
        }
        for i in 0..n {
            pl.second_start[i + 1] += pl.second_start[i];
        }
        refill(&mut pl.second_pairs, total, 0);
        let mut next = std::mem::take(&mut self.counts);
        next.clear();
        next.extend_from_slice(&pl.second_start[..n]);
        for (k, &j) in pl.second.iter().enumerate() {
            let slot = &mut next[j as usize];
            pl.second_pairs[*slot as usize] = k as u32;
            *slot += 1;
        }
        self.counts = next;
    }
}

/// The history and rolling spring (zero where the old list holds none) that the old list holds for
/// the pair of particles that had indices `oi`, `oj` before the rebuild, oriented as (oi, oj).
#[inline]
fn carried(old: &PairList, oi: u32, oj: u32) -> Option<(PairHistory, DVec3)> {
    let (a, b) = (oi.min(oj) as usize, oi.max(oj));
    if a + 1 >= old.row_start.len() {
        return None;
    }
    let (lo, hi) = (old.row_start[a] as usize, old.row_start[a + 1] as usize);
    let q = old.second[lo..hi].iter().position(|&x| x == b)?;
    let mut hist = old.history[lo + q];
    let mut spring = old.rolling.get(lo + q).copied().unwrap_or(DVec3::ZERO);
    if oi > oj {
        // the pair is stored the other way round now: i↔j flips the relative displacement and the
        // relative rolling spring
        hist.spring = -hist.spring;
        spring = -spring;
    }
    Some((hist, spring))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbor::grid::HALF_STENCIL;

    /// The stencil's candidates of particle i cell by cell in [`HALF_STENCIL`]'s order, as the
    /// search made them before it scanned runs of cells: the order the runs must keep.
    fn cell_by_cell(s: &Stencil, i: usize) -> Vec<u32> {
        let (p, g) = (s.p, &s.grid);
        let c = s.cell_of[i] as usize;
        let [nx, ny, nz] = g.dims.map(|d| d as i64);
        let (cx, cy, cz) = (c as i64 % nx, (c as i64 / nx) % ny, c as i64 / (nx * ny));
        let mut out = Vec::new();
        let mut scan = |lo: usize, hi: usize| {
            for j in lo..hi {
                let reach = p.radius[i] + p.radius[j] + s.skin_gap;
                if (p.position[j] - p.position[i]).length_squared() < reach * reach {
                    out.push(j as u32);
                }
            }
        };
        scan(i + 1, s.cell_start[c + 1] as usize);
        for [dx, dy, dz] in HALF_STENCIL {
            let (x, y, z) = (cx + dx, cy + dy, cz + dz);
            if x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz {
                continue;
            }
            let cc = g.linear([x as usize, y as usize, z as usize]);
            scan(s.cell_start[cc] as usize, s.cell_start[cc + 1] as usize);
        }
        out
    }

    #[test]
    fn the_runs_of_cells_find_the_candidates_in_the_stencils_order() {
        // 600 spheres of 1–1.5 mm strewn through a 30 × 20 × 12 mm box (the factories' seeded
        // generator), dense enough that most cells hold several and every edge of the grid is met
        let n = 600;
        let mut rng = crate::factory::Rng::new(2026);
        let mut next = move || rng.uniform();
        let mut p = Particles::default();
        for k in 0..n {
            let x = DVec3::new(0.030 * next(), 0.020 * next(), 0.012 * next());
            p.position.push(x);
            p.radius.push(0.001 + 0.0005 * next());
            p.id.push(k as u32);
        }
        for v in [
            &mut p.velocity,
            &mut p.angular_velocity,
            &mut p.force,
            &mut p.torque,
        ] {
            v.resize(n, DVec3::ZERO);
        }
        for v in [&mut p.inv_mass, &mut p.inv_inertia] {
            v.resize(n, 1.0);
        }
        p.material = vec![0; n];
        let mut nb = Neighbours::new(0.0006, 0.0001, 0.0001);
        nb.rebuild(&mut p, &[]);
        let grid = nb.grid.expect("a rebuild keeps its grid");
        let s = Stencil {
            p: &p,
            grid,
            cell_start: &nb.cell_start,
            cell_of: &nb.cell_of,
            skin_gap: nb.gap_pair + nb.skin,
        };
        assert!(grid.dims.iter().all(|&d| d >= 3), "{:?}", grid.dims);
        let mut pairs = 0;
        for i in 0..n {
            let mut runs = Vec::new();
            s.visit(i, |j| runs.push(j));
            assert_eq!(runs, cell_by_cell(&s, i), "particle {i}");
            let row = &nb.pairs.second[nb.pairs.row_start[i] as usize..][..runs.len()];
            assert_eq!(row, &runs[..], "particle {i}'s row");
            pairs += runs.len();
        }
        assert_eq!(pairs, nb.pairs.len());
        assert!(pairs > 2 * n, "{pairs} pairs: too sparse a test");
    }
}
