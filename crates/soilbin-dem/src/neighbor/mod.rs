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
use crate::particles::{Particles, PermuteScratch};
use crate::wall::{SurfacePoint, Wall};
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use grid::Grid;
pub use grid::GridOrder;
pub(crate) use trigger::DriftView;
pub use trigger::RebuildTrigger;

mod fit;
mod grid;
pub mod legacy;
mod pairs;
mod trigger;
mod walls;

/// Empties `v` and fills it with `n` copies of `x`. Where it must grow, it grows to `n` and 1/32
/// more, not to twice its size as `Vec` would: a list that gains a few pairs at a rebuild keeps
/// its memory near its length, and one that grows at every rebuild (a pour) still reallocates
/// only every few rebuilds, never in a step.
pub(crate) fn refill<T: Clone>(v: &mut Vec<T>, n: usize, x: T) {
    v.clear();
    if v.capacity() < n {
        v.reserve_exact(n + n / 32);
    }
    v.resize(n, x);
}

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

/// What a pair list keeps of a contact between steps: the law's [`ContactHistory`] less the EPSD
/// rolling spring, which only the lists of an EPSD model hold ([`PairList::rolling`]), so that the
/// other models carry 40 bytes a pair instead of 64.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PairHistory {
    /// Tangential spring displacement ξ (m), global frame.
    pub spring: DVec3,
    /// Hertz contact radius √(R*δ) at the last evaluation (m), 0 when not touching.
    pub radius: f64,
    /// √a of the JKR contact radius at the last evaluation (m^½), > 0 while a cohesive contact
    /// exists.
    pub jkr_root: f64,
}

impl PairHistory {
    /// The law's view, with this rolling spring.
    #[inline(always)]
    pub fn with_rolling(self, rolling: DVec3) -> ContactHistory {
        ContactHistory {
            spring: self.spring,
            rolling,
            radius: self.radius,
            jkr_root: self.jkr_root,
        }
    }

    /// True while the pair touches or holds a cohesive contact across a gap.
    #[inline(always)]
    pub fn in_contact(&self) -> bool {
        self.radius != 0.0 || self.jkr_root != 0.0
    }
}

impl From<ContactHistory> for PairHistory {
    #[inline(always)]
    fn from(h: ContactHistory) -> Self {
        PairHistory {
            spring: h.spring,
            radius: h.radius,
            jkr_root: h.jkr_root,
        }
    }
}

/// The Verlet pair list (half list, CSR by first particle) with per-pair history and output.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct PairList {
    /// Pairs with first particle i are `row_start[i]..row_start[i+1]`.
    pub row_start: Vec<u32>,
    /// Second particle of each pair (> first).
    pub second: Vec<u32>,
    /// Persistent contact state.
    pub history: Vec<PairHistory>,
    /// EPSD rolling spring torque M_k (N·m, global frame) of each pair; empty unless the model's
    /// rolling law is EPSD.
    pub rolling: Vec<DVec3>,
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
    /// First particle of pair `k` (the row that holds it).
    pub fn first_of(&self, k: usize) -> usize {
        self.row_start.partition_point(|&s| s as usize <= k) - 1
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
    /// Number of rebuilds of the wall list alone so far (walls moved, particles did not; not saved).
    #[serde(skip)]
    pub wall_rebuilds: u64,
    /// The walls' world boxes at the last list build (scratch, not saved).
    #[serde(skip)]
    wall_bounds: Vec<Option<(glam::DVec3, glam::DVec3)>>,
    /// Cell edge of the last rebuild (m).
    pub cell_size: f64,
    /// The grid's axis order, kept for the whole run (saved from checkpoint layout 7 on).
    pub grid_order: GridOrder,
    /// What decides a full rebuild, kept for the whole run (saved from checkpoint layout 8 on).
    pub trigger: RebuildTrigger,
    /// Under [`RebuildTrigger::CheckedMovers`], the sum of each step's longest particle step since
    /// the wall list was last built (m): no particle has moved further since, and the list is
    /// rebuilt when this and the walls' own travel pass the skin (saved from layout 8 on; 0 under
    /// [`RebuildTrigger::HalfSkin`]).
    pub wall_travel: f64,
    /// The grid of the last full rebuild, by which the particles are still sorted (scratch: a
    /// restored run finds it again from `x_ref`).
    #[serde(skip)]
    grid: Option<Grid>,
    /// The largest particle radius when `grid` was made (scratch, with it).
    #[serde(skip)]
    grid_r_max: f64,
    /// The lengths with which the lists were last found to fit the particles, cleared by every
    /// build (`fit.rs`; not saved: a restored state is checked in full).
    #[serde(skip)]
    fit_stamp: Option<fit::FitStamp>,
    /// Number of steps on which a particle had moved past skin/2 and the list was checked and
    /// found whole, so not rebuilt (not saved).
    #[serde(skip)]
    pub rebuilds_avoided: u64,
    /// Number of movers' neighbourhoods searched by those checks (not saved).
    #[serde(skip)]
    pub mover_searches: u64,
    /// The movers of the last check (scratch).
    #[serde(skip)]
    movers: Vec<u32>,
    /// The movers' current cells, sorted, with their indices (scratch).
    #[serde(skip)]
    mover_cells: Vec<(u32, u32)>,
    /// The movers whose last search has expired, and their slacks (scratch).
    #[serde(skip)]
    expired: Vec<u32>,
    #[serde(skip)]
    slack: Vec<f64>,
    /// For each of `movers`, the total travel plus its own displacement up to which its last
    /// search holds, and where it was searched (scratch, emptied at every rebuild and restore: see
    /// [`RebuildTrigger`]), and the next step's buffers.
    #[serde(skip)]
    mover_expiry: Vec<(f64, DVec3)>,
    #[serde(skip)]
    next_movers: Vec<u32>,
    #[serde(skip)]
    next_expiry: Vec<(f64, DVec3)>,
    /// Sum of each step's longest particle step since the last rebuild (m; scratch, as `mover_expiry`).
    #[serde(skip)]
    travel: f64,
    /// Per block of [`ROW_CHUNK`] particles, the largest squared displacement at the last drift.
    #[serde(skip)]
    chunk_disp2: Vec<f64>,
    /// Per block of [`ROW_CHUNK`] particles, its movers at the last drift in index order (under
    /// [`RebuildTrigger::CheckedMovers`]; scratch, reused).
    #[serde(skip)]
    chunk_movers: Vec<Vec<u32>>,
    /// Whether the pair list holds EPSD rolling springs (set from the model, never saved).
    #[serde(skip)]
    rolling_springs: bool,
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
    scratch: PermuteScratch,
    #[serde(skip)]
    counts: Vec<u32>,
    /// Each chunk of [`ROW_CHUNK`] rows' candidate partners, found once per rebuild and copied into
    /// the list (scratch, reused).
    #[serde(skip)]
    found: Vec<Vec<u32>>,
    /// Each chunk's wall candidates (wall, feature), found once per list build (scratch, reused).
    #[serde(skip)]
    found_walls: Vec<Vec<(u16, u32)>>,
}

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

    /// Makes the current lists the old ones, for the history carry, and starts new ones. The old
    /// lists keep only what the carry reads (the rows, the partners or features, the histories); the
    /// buffers that a rebuild rewrites whole move on to the new lists, so they are held once.
    fn retire_lists(&mut self) {
        use std::mem::{swap, take};
        swap(&mut self.pairs, &mut self.old_pairs);
        let (new, old) = (&mut self.pairs, &mut self.old_pairs);
        new.out = take(&mut old.out);
        new.row_total = take(&mut old.row_total);
        new.second_start = take(&mut old.second_start);
        new.second_pairs = take(&mut old.second_pairs);
        self.retire_walls();
    }

    /// Makes the current wall list the old one, as [`Neighbours::retire_lists`] does.
    fn retire_walls(&mut self) {
        use std::mem::{swap, take};
        // the lists are about to be built: checked in full again before the stages read them
        self.fit_stamp = None;
        swap(&mut self.walls, &mut self.old_walls);
        let (new, old) = (&mut self.walls, &mut self.old_walls);
        new.particle = take(&mut old.particle);
        new.out = take(&mut old.out);
        new.geometry = take(&mut old.geometry);
    }

    /// Rebuilds the particle–wall list alone, for walls that moved while the pair list still
    /// holds: no reorder, the pair list kept, the wall histories carried.
    ///
    /// Under [`RebuildTrigger::HalfSkin`] every particle is within skin/2 of its reference and
    /// `moved` is the largest displacement since the last full rebuild; the candidates reach that
    /// much further, because until either trigger fires again a particle stays within skin/2 of its
    /// reference (so within skin/2 + `moved` of where it is now) and a wall within skin/2 of its
    /// pose now: a relative motion of at most skin + `moved`, all inside the reach. Under
    /// [`RebuildTrigger::CheckedMovers`] the list is rebuilt when the particles' summed longest
    /// steps since ([`Neighbours::wall_travel`], reset here) and the walls' travel pass the skin,
    /// so it needs no margin and `moved` is not used.
    pub fn rebuild_walls(&mut self, p: &Particles, walls: &[Wall], moved: f64) {
        self.wall_rebuilds += 1;
        self.retire_walls();
        self.perm.clear();
        self.perm.extend(0..p.len() as u32);
        let margin = match self.trigger {
            RebuildTrigger::HalfSkin => moved,
            RebuildTrigger::CheckedMovers => {
                self.wall_travel = 0.0;
                0.0
            }
        };
        self.build_walls(p, walls, margin);
    }

    /// Whether the pair list keeps an EPSD rolling spring for each pair: sizes [`PairList::rolling`]
    /// to the list (springs kept, new ones zero) or empties it.
    pub fn keep_rolling_springs(&mut self, on: bool) {
        self.rolling_springs = on;
        let n = if on { self.pairs.len() } else { 0 };
        self.pairs.rolling.resize(n, DVec3::ZERO);
        self.pairs.rolling.shrink_to_fit();
        self.old_pairs.rolling.clear();
    }

    /// Gives back what the lists hold beyond their length (after a state is decoded).
    pub fn shrink_to_fit(&mut self) {
        let p = &mut self.pairs;
        p.row_start.shrink_to_fit();
        p.second.shrink_to_fit();
        p.history.shrink_to_fit();
        p.rolling.shrink_to_fit();
        p.out.shrink_to_fit();
        p.second_start.shrink_to_fit();
        p.second_pairs.shrink_to_fit();
        let w = &mut self.walls;
        w.start.shrink_to_fit();
        w.particle.shrink_to_fit();
        w.wall.shrink_to_fit();
        w.feature.shrink_to_fit();
        w.history.shrink_to_fit();
        w.out.shrink_to_fit();
        w.geometry.shrink_to_fit();
        self.x_ref.shrink_to_fit();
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
        self.retire_lists();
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
            self.wall_travel = 0.0;
            self.grid = None;
            return;
        }
        let (grid, h) = self.grid_over(&p.position, &p.radius);
        self.cell_size = h;
        self.grid = Some(grid);
        self.grid_r_max = p.radius.iter().copied().fold(0.0, f64::max);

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
        self.build_walls(p, walls, 0.0);
        self.wall_travel = 0.0;
        // the particles have new indices: every mover searched afresh
        self.movers.clear();
        self.mover_expiry.clear();
        self.travel = 0.0;
    }

    /// The cell grid over these positions, and its cell edge: cells at least one reach wide (two
    /// radii, the JKR reach and the skin), widened by 1/4 at a time until there are at most four a
    /// particle. A function of the positions as a set, so that a restored run finds the grid of its
    /// last rebuild again from the positions that rebuild saved.
    fn grid_over(&self, position: &[DVec3], radius: &[f64]) -> (Grid, f64) {
        let n = position.len();
        let r_max = radius.iter().copied().fold(0.0, f64::max);
        let (lo, hi) = position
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
        (Grid::new(lo, h, ext, self.grid_order), h)
    }

    /// Bytes held by the neighbour structures (the current lists, the old lists' carried part and
    /// the rebuild's scratch), from their capacities.
    pub fn bytes(&self) -> usize {
        fn held<T>(v: &Vec<T>) -> usize {
            v.capacity() * std::mem::size_of::<T>()
        }
        let pairs = |l: &PairList| {
            held(&l.row_start)
                + held(&l.second)
                + held(&l.history)
                + held(&l.rolling)
                + held(&l.out)
                + held(&l.row_total)
                + held(&l.second_start)
                + held(&l.second_pairs)
        };
        let walls = |l: &WallContactList| {
            held(&l.start)
                + held(&l.particle)
                + held(&l.wall)
                + held(&l.feature)
                + held(&l.history)
                + held(&l.out)
                + held(&l.geometry)
        };
        pairs(&self.pairs)
            + pairs(&self.old_pairs)
            + walls(&self.walls)
            + walls(&self.old_walls)
            + held(&self.x_ref)
            + held(&self.movers)
            + held(&self.mover_cells)
            + held(&self.expired)
            + held(&self.slack)
            + held(&self.mover_expiry)
            + held(&self.next_movers)
            + held(&self.next_expiry)
            + held(&self.chunk_disp2)
            + self.chunk_movers.iter().map(held).sum::<usize>()
            + held(&self.chunk_movers)
            + held(&self.perm)
            + held(&self.cell_of)
            + held(&self.cell_start)
            + held(&self.counts)
            + self.found.iter().map(held).sum::<usize>()
            + held(&self.found)
            + self.found_walls.iter().map(held).sum::<usize>()
            + held(&self.found_walls)
            + self.scratch.bytes()
    }
}
