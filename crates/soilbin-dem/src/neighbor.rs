//! Neighbour search: a counting-sort cell grid, a Verlet pair list with skin, and the contact lists
//! whose history survives rebuilds and spatial reorders.
//!
//! At each rebuild the particles are sorted by cell (counting sort, stable), so cells are contiguous in
//! memory and every pair (i, j) with i < j lies in i's own cell or one of the 13 cells after it in
//! linear order (the half stencil). Each pair is stored once, with i < j in the new order; the force of a
//! pair is computed once and gathered by both particles in a fixed order (see `step.rs`).
//!
//! History carry: a new pair (i, j) maps to old indices (perm[i], perm[j]); the old row of the smaller
//! one is scanned for the larger. Pairs are candidates while their centres are closer than
//! R_i + R_j + gap + skin, where gap is the largest JKR reach of the model, so a cohesive pair across a
//! gap is always in the list and never loses its state at a rebuild.

use crate::contact::ContactHistory;
use crate::particles::Particles;
use crate::wall::{SurfacePoint, Wall};
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Rows (particles) per parallel task. Fixed, so that nothing depends on the thread count.
pub(crate) const ROW_CHUNK: usize = 256;

/// What a particle–particle contact gives its second particle this step (the first particle's share
/// is summed over its row by the force stage itself, into [`RowTotal`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PairOutput {
    /// Force on the first particle (the second gets the opposite).
    pub force: DVec3,
    /// Torque on the second particle.
    pub torque_j: DVec3,
    /// Standard rolling-torque limit on the second particle.
    pub rolling_j: f64,
}

/// The sum, in pair order, of what a particle's own row (the pairs where it is first) gives it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RowTotal {
    /// Σ force on the particle.
    pub force: DVec3,
    /// Σ torque on the particle (without the Standard rolling torque).
    pub torque: DVec3,
    /// Σ Standard rolling-torque limits.
    pub rolling: f64,
}

/// The Verlet pair list (half list, CSR by first particle) with per-pair history and output.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct PairList {
    /// Pairs with first particle i are `row_start[i]..row_start[i+1]`.
    pub row_start: Vec<u32>,
    /// First particle of each pair.
    pub first: Vec<u32>,
    /// Second particle of each pair (> first).
    pub second: Vec<u32>,
    /// Persistent contact state.
    pub history: Vec<ContactHistory>,
    /// Output of the last force evaluation, for the second particles.
    pub out: Vec<PairOutput>,
    /// Per particle, its row's total at the last force evaluation (recomputed every evaluation, so
    /// not part of a checkpoint).
    #[serde(skip)]
    pub row_total: Vec<RowTotal>,
    /// Pairs in which particle p is second: `second_pairs[second_start[p]..second_start[p+1]]`.
    pub second_start: Vec<u32>,
    /// Pair indices, increasing within each particle's range.
    pub second_pairs: Vec<u32>,
}

impl PairList {
    /// Number of candidate pairs.
    pub fn len(&self) -> usize {
        self.second.len()
    }
    /// True when there are no pairs.
    pub fn is_empty(&self) -> bool {
        self.second.is_empty()
    }
}

/// What a particle–wall contact produced this step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct WallOutput {
    /// Force on the particle.
    pub force: DVec3,
    /// Torque on the particle.
    pub torque: DVec3,
    /// Standard rolling-torque limit on the particle.
    pub rolling: f64,
    /// Torque on the wall about the contact point (pairwise rolling models only).
    pub wall_torque: DVec3,
    /// Contact point: the middle of the overlap, x_i − (R_i − δ/2) n (m).
    pub point: DVec3,
}

/// Particle–wall candidate contacts (CSR by particle) with history and output.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct WallContactList {
    /// Contacts of particle i are `start[i]..start[i+1]`.
    pub start: Vec<u32>,
    /// Particle of each contact.
    pub particle: Vec<u32>,
    /// Wall index.
    pub wall: Vec<u16>,
    /// Feature of the wall (face, edge, triangle …).
    pub feature: Vec<u32>,
    /// Persistent contact state.
    pub history: Vec<ContactHistory>,
    /// Output of the last evaluation.
    pub out: Vec<WallOutput>,
    /// Closest point of each candidate at the last evaluation (`None`: no contact).
    pub geometry: Vec<Option<SurfacePoint>>,
}

impl WallContactList {
    /// Number of candidate contacts.
    pub fn len(&self) -> usize {
        self.wall.len()
    }
    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.wall.is_empty()
    }
}

/// Neighbour-search settings and buffers.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Neighbours {
    /// Verlet skin (m): the list is rebuilt when a particle has moved more than skin/2.
    pub skin: f64,
    /// Largest JKR reach beyond contact between two particles (m).
    pub gap_pair: f64,
    /// Largest JKR reach beyond contact between a particle and a wall (m).
    pub gap_wall: f64,
    /// Particle–particle list.
    pub pairs: PairList,
    /// Particle–wall list.
    pub walls: WallContactList,
    /// Positions at the last rebuild.
    pub x_ref: Vec<DVec3>,
    /// Number of rebuilds so far.
    pub rebuilds: u64,
    /// Cell edge of the last rebuild (m).
    pub cell_size: f64,
    // rebuild scratch: filled and used within one rebuild only, never saved
    #[serde(skip)]
    old_pairs: PairList,
    #[serde(skip)]
    old_walls: WallContactList,
    #[serde(skip)]
    perm: Vec<u32>,
    #[serde(skip)]
    cell_of: Vec<u32>,
    #[serde(skip)]
    cell_start: Vec<u32>,
    #[serde(skip)]
    scratch: Particles,
    #[serde(skip)]
    counts: Vec<u32>,
}

#[derive(Clone, Copy)]
struct Grid {
    origin: DVec3,
    inv_h: f64,
    dims: [usize; 3],
}

impl Grid {
    #[inline(always)]
    fn coords(&self, x: DVec3) -> [usize; 3] {
        let r = (x - self.origin) * self.inv_h;
        [
            (r.x as usize).min(self.dims[0] - 1),
            (r.y as usize).min(self.dims[1] - 1),
            (r.z as usize).min(self.dims[2] - 1),
        ]
    }
    #[inline(always)]
    fn linear(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }
    fn cells(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }
}

/// The 13 forward neighbour offsets of the half stencil (cells after the own cell in linear order).
const HALF_STENCIL: [[i64; 3]; 13] = [
    [1, 0, 0],
    [-1, 1, 0],
    [0, 1, 0],
    [1, 1, 0],
    [-1, -1, 1],
    [0, -1, 1],
    [1, -1, 1],
    [-1, 0, 1],
    [0, 0, 1],
    [1, 0, 1],
    [-1, 1, 1],
    [0, 1, 1],
    [1, 1, 1],
];

impl Neighbours {
    /// Empty structures with this skin and these JKR reaches.
    pub fn new(skin: f64, gap_pair: f64, gap_wall: f64) -> Self {
        Neighbours {
            skin,
            gap_pair,
            gap_wall,
            ..Default::default()
        }
    }

    /// Largest displacement² since the last rebuild that keeps the list valid.
    pub fn trigger_squared(&self) -> f64 {
        0.25 * self.skin * self.skin
    }

    /// Rebuilds everything: sorts and reorders `p` by cell, builds the pair and wall lists, carries the
    /// histories over. Allocates only when the lists grow past their previous capacity.
    pub fn rebuild(&mut self, p: &mut Particles, walls: &[Wall]) {
        let n = p.len();
        self.rebuilds += 1;
        std::mem::swap(&mut self.pairs, &mut self.old_pairs);
        std::mem::swap(&mut self.walls, &mut self.old_walls);
        if n == 0 {
            self.pairs = PairList {
                row_start: vec![0],
                second_start: vec![0],
                ..Default::default()
            };
            self.walls = WallContactList {
                start: vec![0],
                ..Default::default()
            };
            self.x_ref.clear();
            return;
        }
        let r_max = p.radius.iter().copied().fold(0.0, f64::max);
        let (lo, hi) = p
            .position
            .par_chunks(ROW_CHUNK)
            .map(|c| {
                c.iter().fold(
                    (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
                    |(a, b), &x| (a.min(x), b.max(x)),
                )
            })
            .reduce(
                || (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
                |(a, b), (c, d)| (a.min(c), b.max(d)),
            );
        let reach = 2.0 * r_max + self.gap_pair + self.skin;
        let ext = (hi - lo).max(DVec3::splat(reach));
        let mut h = reach;
        let cap = (4 * n).max(64) as f64;
        loop {
            let d = (ext / h).floor() + DVec3::ONE;
            if d.x * d.y * d.z <= cap {
                break;
            }
            h *= 1.25;
        }
        self.cell_size = h;
        let dims_f = (ext / h).floor() + DVec3::ONE;
        let grid = Grid {
            origin: lo,
            inv_h: 1.0 / h,
            dims: [dims_f.x as usize, dims_f.y as usize, dims_f.z as usize],
        };

        // Counting sort by cell (stable), then reorder every particle array.
        let nc = grid.cells();
        self.cell_of.clear();
        self.cell_of.extend(
            p.position
                .iter()
                .map(|&x| grid.linear(grid.coords(x)) as u32),
        );
        self.cell_start.clear();
        self.cell_start.resize(nc + 1, 0);
        for &c in &self.cell_of {
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..nc {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.perm.clear();
        self.perm.resize(n, 0);
        {
            let mut next = std::mem::take(&mut self.counts);
            next.clear();
            next.extend_from_slice(&self.cell_start[..nc]);
            for (old, &c) in self.cell_of.iter().enumerate() {
                let slot = &mut next[c as usize];
                self.perm[*slot as usize] = old as u32;
                *slot += 1;
            }
            self.counts = next;
        }
        p.permute(&self.perm, &mut self.scratch);
        // cell of each particle in the new order is non-decreasing
        self.cell_of.clear();
        for c in 0..nc {
            let k = (self.cell_start[c + 1] - self.cell_start[c]) as usize;
            self.cell_of.extend(std::iter::repeat_n(c as u32, k));
        }
        self.x_ref.clear();
        self.x_ref.extend_from_slice(&p.position);

        self.build_pairs(p, grid);
        self.build_walls(p, walls);
    }

    fn build_pairs(&mut self, p: &Particles, grid: Grid) {
        let n = p.len();
        let skin_gap = self.gap_pair + self.skin;
        let cell_start = &self.cell_start;
        let cell_of = &self.cell_of;
        // visit(i, f): calls f(j) for every candidate j > i
        let visit = |i: usize, f: &mut dyn FnMut(u32)| {
            let xi = p.position[i];
            let ri = p.radius[i];
            let c = cell_of[i] as usize;
            let cx = c % grid.dims[0];
            let cy = (c / grid.dims[0]) % grid.dims[1];
            let cz = c / (grid.dims[0] * grid.dims[1]);
            let mut scan = |lo: usize, hi: usize| {
                for j in lo..hi {
                    let reach = ri + p.radius[j] + skin_gap;
                    if (p.position[j] - xi).length_squared() < reach * reach {
                        f(j as u32);
                    }
                }
            };
            scan(i + 1, cell_start[c + 1] as usize);
            for o in HALF_STENCIL {
                let (x, y, z) = (cx as i64 + o[0], cy as i64 + o[1], cz as i64 + o[2]);
                if x < 0
                    || y < 0
                    || z < 0
                    || x >= grid.dims[0] as i64
                    || y >= grid.dims[1] as i64
                    || z >= grid.dims[2] as i64
                {
                    continue;
                }
                let cc = grid.linear([x as usize, y as usize, z as usize]);
                scan(cell_start[cc] as usize, cell_start[cc + 1] as usize);
            }
        };
        // Pass 1: count per row.
        let pl = &mut self.pairs;
        pl.row_start.clear();
        pl.row_start.resize(n + 1, 0);
        pl.row_start[1..]
            .par_chunks_mut(ROW_CHUNK)
            .enumerate()
            .for_each(|(ch, rows)| {
                for (k, slot) in rows.iter_mut().enumerate() {
                    let mut count = 0u32;
                    visit(ch * ROW_CHUNK + k, &mut |_| count += 1);
                    *slot = count;
                }
            });
        for i in 0..n {
            pl.row_start[i + 1] += pl.row_start[i];
        }
        let total = pl.row_start[n] as usize;
        pl.first.clear();
        pl.first.resize(total, 0);
        pl.second.clear();
        pl.second.resize(total, 0);
        pl.history.clear();
        pl.history.resize(total, ContactHistory::default());
        pl.out.clear();
        pl.out.resize(total, PairOutput::default());
        // Pass 2: fill, chunk by chunk of rows, carrying the history from the old list.
        let old = &self.old_pairs;
        let perm = &self.perm;
        let row_start = &pl.row_start;
        let mut tasks = Vec::with_capacity(n / ROW_CHUNK + 1);
        {
            let (mut f, mut s, mut h) =
                (&mut pl.first[..], &mut pl.second[..], &mut pl.history[..]);
            for ch in 0..n.div_ceil(ROW_CHUNK) {
                let r0 = ch * ROW_CHUNK;
                let r1 = ((ch + 1) * ROW_CHUNK).min(n);
                let len = (row_start[r1] - row_start[r0]) as usize;
                let (f0, f1) = f.split_at_mut(len);
                let (s0, s1) = s.split_at_mut(len);
                let (h0, h1) = h.split_at_mut(len);
                tasks.push((r0, r1, f0, s0, h0));
                f = f1;
                s = s1;
                h = h1;
            }
        }
        let has_old = !old.row_start.is_empty();
        tasks.into_par_iter().for_each(|(r0, r1, f, s, h)| {
            let mut k = 0usize;
            for i in r0..r1 {
                visit(i, &mut |j| {
                    f[k] = i as u32;
                    s[k] = j;
                    if has_old {
                        if let Some(hist) = carried(old, perm[i], perm[j as usize]) {
                            h[k] = hist;
                        }
                    }
                    k += 1;
                });
            }
        });
        self.index_by_second(n, total);
    }

    /// The second-particle CSR of the pair list: for each particle, the pairs where it is second,
    /// pair indices increasing.
    fn index_by_second(&mut self, n: usize, total: usize) {
        let pl = &mut self.pairs;
        pl.second_start.clear();
        pl.second_start.resize(n + 1, 0);
        for &j in &pl.second {
            pl.second_start[j as usize + 1] += 1;
        }
        for i in 0..n {
            pl.second_start[i + 1] += pl.second_start[i];
        }
        pl.second_pairs.clear();
        pl.second_pairs.resize(total, 0);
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

    fn build_walls(&mut self, p: &Particles, walls: &[Wall]) {
        let n = p.len();
        let extra = self.gap_wall + self.skin;
        let wl = &mut self.walls;
        wl.start.clear();
        wl.start.resize(n + 1, 0);
        if walls.is_empty() {
            for v in [&mut wl.particle, &mut wl.feature] {
                v.clear();
            }
            wl.wall.clear();
            wl.history.clear();
            wl.out.clear();
            wl.geometry.clear();
            return;
        }
        wl.start[1..]
            .par_chunks_mut(ROW_CHUNK)
            .enumerate()
            .for_each(|(ch, rows)| {
                let mut buf = Vec::with_capacity(16);
                for (k, slot) in rows.iter_mut().enumerate() {
                    let i = ch * ROW_CHUNK + k;
                    let mut count = 0;
                    for w in walls {
                        buf.clear();
                        w.candidates(p.position[i], p.radius[i] + extra, &mut buf);
                        count += buf.len() as u32;
                    }
                    *slot = count;
                }
            });
        for i in 0..n {
            wl.start[i + 1] += wl.start[i];
        }
        let total = wl.start[n] as usize;
        wl.particle.clear();
        wl.particle.resize(total, 0);
        wl.wall.clear();
        wl.wall.resize(total, 0);
        wl.feature.clear();
        wl.feature.resize(total, 0);
        wl.history.clear();
        wl.history.resize(total, ContactHistory::default());
        wl.out.clear();
        wl.out.resize(total, WallOutput::default());
        wl.geometry.clear();
        wl.geometry.resize(total, None);
        let old = &self.old_walls;
        let perm = &self.perm;
        let start = &wl.start;
        let mut tasks = Vec::with_capacity(n / ROW_CHUNK + 1);
        {
            let (mut pa, mut wa, mut fa, mut ha) = (
                &mut wl.particle[..],
                &mut wl.wall[..],
                &mut wl.feature[..],
                &mut wl.history[..],
            );
            for ch in 0..n.div_ceil(ROW_CHUNK) {
                let r0 = ch * ROW_CHUNK;
                let r1 = ((ch + 1) * ROW_CHUNK).min(n);
                let len = (start[r1] - start[r0]) as usize;
                let (p0, p1) = pa.split_at_mut(len);
                let (w0, w1) = wa.split_at_mut(len);
                let (f0, f1) = fa.split_at_mut(len);
                let (h0, h1) = ha.split_at_mut(len);
                tasks.push((r0, r1, p0, w0, f0, h0));
                pa = p1;
                wa = w1;
                fa = f1;
                ha = h1;
            }
        }
        let has_old = !old.start.is_empty();
        tasks.into_par_iter().for_each(|(r0, r1, pa, wa, fa, ha)| {
            let mut buf = Vec::with_capacity(16);
            let mut k = 0;
            for (i, &old_index) in perm.iter().enumerate().take(r1).skip(r0) {
                let oi = old_index as usize;
                for (wi, w) in walls.iter().enumerate() {
                    buf.clear();
                    w.candidates(p.position[i], p.radius[i] + extra, &mut buf);
                    for &feat in &buf {
                        pa[k] = i as u32;
                        wa[k] = wi as u16;
                        fa[k] = feat;
                        if has_old && oi + 1 < old.start.len() {
                            for q in old.start[oi] as usize..old.start[oi + 1] as usize {
                                if old.wall[q] as usize == wi && old.feature[q] == feat {
                                    ha[k] = old.history[q];
                                    break;
                                }
                            }
                        }
                        k += 1;
                    }
                }
            }
        });
    }

    /// Bytes held per particle by the neighbour structures at their current size.
    pub fn bytes(&self) -> usize {
        use std::mem::size_of;
        let pair = 2 * size_of::<u32>()
            + size_of::<ContactHistory>()
            + size_of::<PairOutput>()
            + size_of::<u32>();
        let wall = size_of::<u32>()
            + size_of::<u16>()
            + size_of::<u32>()
            + size_of::<ContactHistory>()
            + size_of::<WallOutput>()
            + size_of::<Option<SurfacePoint>>();
        let per_particle = 3 * size_of::<u32>()
            + size_of::<RowTotal>()
            + size_of::<DVec3>()
            + 2 * size_of::<u32>()
            + Particles::bytes_per_particle();
        let cur = 2 * (self.pairs.len() * pair + self.walls.len() * wall); // current + old buffers
        cur + self.x_ref.len() * per_particle + self.cell_start.len() * 4
    }
}
/// The history the old list holds for the pair of particles that had indices `oi`, `oj` before the
/// rebuild, oriented as (oi, oj).
#[inline]
fn carried(old: &PairList, oi: u32, oj: u32) -> Option<ContactHistory> {
    let (a, b) = (oi.min(oj) as usize, oi.max(oj));
    if a + 1 >= old.row_start.len() {
        return None;
    }
    let (lo, hi) = (old.row_start[a] as usize, old.row_start[a + 1] as usize);
    let q = old.second[lo..hi].iter().position(|&x| x == b)?;
    let mut hist = old.history[lo + q];
    if oi > oj {
        // the pair is stored the other way round now: i↔j flips the relative displacement and the
        // relative rolling spring
        hist.spring = -hist.spring;
        hist.rolling = -hist.rolling;
    }
    Some(hist)
}
