//! The stages of one step. Each is `fn stage(model, state…)` over the data that flows through it.
//!
//! Velocity Verlet (contact-model.md §4, LAMMPS `fix nve/sphere`):
//! 1. [`kick_drift`]: v^{n+½} = v^n + (Δt/2)F^n/m, ω likewise; x^{n+1} = x^n + Δt v^{n+½};
//! 2. neighbour rebuild when the largest displacement passes skin/2;
//! 3. [`pair_forces`] and [`wall_forces`] at x^{n+1} with v^{n+½}, ω^{n+½} (each pair once);
//! 4. [`gather_kick`]: per particle, in a fixed order, Σ pair + wall + gravity, the Standard rolling
//!    torque, then v^{n+1} = v^{n+½} + (Δt/2)F^{n+1}/m.

use crate::contact::rolling::{standard_torque, standard_torque_unlimited};
use crate::contact::PairTable;
use crate::contact::{evaluate, ContactHistory, ContactInput, ContactLaw};
use crate::neighbor::{Neighbours, PairOutput, RowTotal, WallOutput, ROW_CHUNK};
use crate::particles::Particles;
use crate::wall::{SurfacePoint, Wall, Wrench};
use glam::DVec3;
use rayon::prelude::*;

/// Immutable numbers every force stage needs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ForceContext<'a> {
    pub law: &'a ContactLaw,
    pub table: &'a PairTable,
    pub dt: f64,
    pub history_dt: f64,
}

/// Largest relative overlap found by a force stage, with its contact index.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct OverlapPeak {
    pub relative: f64,
    pub index: usize,
}

impl OverlapPeak {
    const NONE: OverlapPeak = OverlapPeak {
        relative: f64::NEG_INFINITY,
        index: usize::MAX,
    };
    fn max(a: OverlapPeak, b: OverlapPeak) -> OverlapPeak {
        // deterministic: larger overlap, then smaller index
        if b.relative > a.relative || (b.relative == a.relative && b.index < a.index) {
            b
        } else {
            a
        }
    }
}

/// What the drift found: the largest squared displacement since the last rebuild (NaN if a position
/// is not finite) and the first particle that moved more than `overlap_bound` of its radius in one step.
pub(crate) struct Drift {
    pub disp2: f64,
    pub runaway: Option<usize>,
}

/// Stage 1: first half kick and drift. A particle that travels more than `overlap_bound` × R in one
/// step cannot be resolved by contact (its overlap could pass the bound within the step): the energy
/// is blowing up, and it is reported.
pub(crate) fn kick_drift(p: &mut Particles, x_ref: &[DVec3], dt: f64, overlap_bound: f64) -> Drift {
    let half = 0.5 * dt;
    let Particles {
        position,
        velocity,
        angular_velocity,
        inv_mass,
        inv_inertia,
        force,
        torque,
        radius,
        ..
    } = p;
    let (disp2, runaway) = position
        .par_chunks_mut(ROW_CHUNK)
        .zip(velocity.par_chunks_mut(ROW_CHUNK))
        .zip(angular_velocity.par_chunks_mut(ROW_CHUNK))
        .enumerate()
        .map(|(ch, ((x, v), w))| {
            let base = ch * ROW_CHUNK;
            let mut worst: f64 = 0.0;
            let mut runaway = None;
            for k in 0..x.len() {
                let i = base + k;
                v[k] += half * inv_mass[i] * force[i];
                w[k] += half * inv_inertia[i] * torque[i];
                let step = dt * v[k];
                x[k] += step;
                let reach = overlap_bound * radius[i];
                if runaway.is_none() && step.length_squared() > reach * reach {
                    runaway = Some(i);
                }
                let d2 = (x[k] - x_ref[i]).length_squared();
                worst = if d2.is_nan() { f64::NAN } else { worst.max(d2) };
            }
            (worst, runaway)
        })
        .reduce(
            || (0.0, None),
            |a, b| {
                let d = if a.0.is_nan() || b.0.is_nan() {
                    f64::NAN
                } else {
                    a.0.max(b.0)
                };
                let r = match (a.1, b.1) {
                    (Some(x), Some(y)) => Some(x.min(y)),
                    (x, None) => x,
                    (None, y) => y,
                };
                (d, r)
            },
        );
    Drift { disp2, runaway }
}

/// Stage 3a: every particle pair once, row by row (a row is the pairs whose first particle is i).
/// The first particle's share is summed over its row in pair order into `row_total[i]`; the second
/// particle's share is written per pair for the gather. Returns the largest δ / min(R_i, R_j).
pub(crate) fn pair_forces(ctx: ForceContext, p: &Particles, nb: &mut Neighbours) -> OverlapPeak {
    let n = p.len();
    let pl = &mut nb.pairs;
    pl.row_total.resize(n, RowTotal::default());
    if n == 0 {
        return OverlapPeak::NONE;
    }
    let rows = PairRows {
        ctx,
        p,
        gap: nb.gap_pair,
        row_start: &pl.row_start,
        second: &pl.second,
    };
    let block = (&mut pl.history[..], &mut pl.out[..], &mut pl.row_total[..]);
    over_row_blocks(0, n, &pl.row_start, block, &|r0, r1, b| {
        rows.block(r0, r1, b)
    })
}

/// The pair stage's per-pair and per-row slices of one block of rows.
type PairBlock<'a> = (
    &'a mut [ContactHistory],
    &'a mut [PairOutput],
    &'a mut [RowTotal],
);

/// The wall stage's per-candidate slices of one block of rows.
type WallBlock<'a> = (
    &'a mut [ContactHistory],
    &'a mut [WallOutput],
    &'a mut [Option<SurfacePoint>],
);

/// The slices of a block of rows, cut in two at a contact offset and a row offset.
trait RowBlock: Send + Sized {
    fn split_at(self, contacts: usize, rows: usize) -> (Self, Self);
}

impl RowBlock for PairBlock<'_> {
    fn split_at(self, contacts: usize, rows: usize) -> (Self, Self) {
        let (h0, h1) = self.0.split_at_mut(contacts);
        let (o0, o1) = self.1.split_at_mut(contacts);
        let (t0, t1) = self.2.split_at_mut(rows);
        ((h0, o0, t0), (h1, o1, t1))
    }
}

impl RowBlock for WallBlock<'_> {
    fn split_at(self, contacts: usize, _rows: usize) -> (Self, Self) {
        let (h0, h1) = self.0.split_at_mut(contacts);
        let (o0, o1) = self.1.split_at_mut(contacts);
        let (g0, g1) = self.2.split_at_mut(contacts);
        ((h0, o0, g0), (h1, o1, g1))
    }
}

/// Runs `leaf(r0, r1, block)` over rows `r0..r1` of a CSR list (`start`), halving at multiples of
/// [`ROW_CHUNK`] rows with `rayon::join` until a block has at most that many rows. No allocation;
/// the split points do not depend on the thread count, and nothing that is summed depends on them.
/// Returns the largest overlap the leaves found.
fn over_row_blocks<B: RowBlock, F: Fn(usize, usize, B) -> OverlapPeak + Sync>(
    r0: usize,
    r1: usize,
    start: &[u32],
    block: B,
    leaf: &F,
) -> OverlapPeak {
    if r1 - r0 > ROW_CHUNK {
        let mid = r0 + (r1 - r0).div_ceil(2 * ROW_CHUNK) * ROW_CHUNK;
        let cut = (start[mid] - start[r0]) as usize;
        let (a, b) = block.split_at(cut, mid - r0);
        let (pa, pb) = rayon::join(
            || over_row_blocks(r0, mid, start, a, leaf),
            || over_row_blocks(mid, r1, start, b, leaf),
        );
        return OverlapPeak::max(pa, pb);
    }
    leaf(r0, r1, block)
}

/// The read-only inputs of [`pair_forces`], one block of rows at a time.
struct PairRows<'a> {
    ctx: ForceContext<'a>,
    p: &'a Particles,
    gap: f64,
    row_start: &'a [u32],
    second: &'a [u32],
}

impl PairRows<'_> {
    /// One block of rows `r0..r1`, whose pairs are the given slices.
    fn block(&self, r0: usize, r1: usize, (hist, out, total): PairBlock) -> OverlapPeak {
        let base = self.row_start[r0] as usize;
        let mut peak = OverlapPeak::NONE;
        for i in r0..r1 {
            let (q0, q1) = (
                self.row_start[i] as usize - base,
                self.row_start[i + 1] as usize - base,
            );
            total[i - r0] = self.row(i, base + q0, &mut hist[q0..q1], &mut out[q0..q1], &mut peak);
        }
        peak
    }

    /// The pairs of particle `i` (global index of the first: `first`).
    #[inline(always)]
    fn row(
        &self,
        i: usize,
        first: usize,
        hist: &mut [ContactHistory],
        out: &mut [PairOutput],
        peak: &mut OverlapPeak,
    ) -> RowTotal {
        let p = self.p;
        let ctx = self.ctx;
        let (xi, ri, vi, wi) = (
            p.position[i],
            p.radius[i],
            p.velocity[i],
            p.angular_velocity[i],
        );
        let (inv_mi, inv_ii, mat_i) = (p.inv_mass[i], p.inv_inertia[i], p.material[i]);
        let second = &self.second[first..first + hist.len()];
        let mut acc = RowTotal::default();
        for k in 0..hist.len() {
            let j = second[k] as usize;
            let d = xi - p.position[j];
            let rj = p.radius[j];
            let rsum = ri + rj;
            let r2 = d.length_squared();
            let h = &mut hist[k];
            let reach = rsum + self.gap;
            if r2 >= reach * reach {
                // an empty history means no contact last step, so its output is already zero (a
                // rebuild zeroes them all): untouched lines are not written
                if h.radius != 0.0 || h.jkr_root != 0.0 {
                    *h = ContactHistory::default();
                    out[k] = PairOutput::default();
                }
                continue;
            }
            let dist = r2.sqrt();
            // one division for both 1/|d| and R* = R_i R_j / (R_i + R_j)
            let q = 1.0 / (dist * rsum);
            let n = d * (rsum * q);
            let delta = rsum - dist;
            let r_min = ri.min(rj);
            if delta > peak.relative * r_min {
                *peak = OverlapPeak {
                    relative: delta / r_min,
                    index: first + k,
                };
            }
            let (li, lj) = (ri - 0.5 * delta, rj - 0.5 * delta);
            let wj = p.angular_velocity[j];
            let input = ContactInput {
                normal: n,
                overlap: delta,
                r_eff: ri * rj * dist * q,
                m_eff: 1.0 / (inv_mi + p.inv_mass[j]),
                lever_i: li,
                lever_j: lj,
                v_rel: (vi - p.velocity[j]) - (li * wi + lj * wj).cross(n),
                omega_rel: wi - wj,
                inv_inertia_sum: inv_ii + p.inv_inertia[j],
                dt: ctx.dt,
                history_dt: ctx.history_dt,
            };
            let params = ctx.table.get(mat_i, p.material[j]);
            out[k] = match evaluate(ctx.law, params, &input, h) {
                Some(o) => {
                    acc.force += o.force;
                    acc.torque += o.torque_i;
                    acc.rolling += o.rolling_limit_i;
                    PairOutput {
                        force: o.force,
                        torque_j: o.torque_j,
                        rolling_j: o.rolling_limit_j,
                    }
                }
                None => PairOutput::default(),
            };
        }
        acc
    }
}

/// Stage 3b: every particle–wall candidate, particle by particle (a particle's candidates with one
/// wall are resolved together: a mesh drops duplicate features and carries histories across coplanar
/// triangles). Returns the largest δ / R_i.
pub(crate) fn wall_forces(
    ctx: ForceContext,
    p: &Particles,
    walls: &[Wall],
    nb: &mut Neighbours,
) -> OverlapPeak {
    let wl = &mut nb.walls;
    let rows = WallRows {
        ctx,
        p,
        walls,
        gap: nb.gap_wall,
        start: &wl.start,
        wall: &wl.wall,
        feature: &wl.feature,
    };
    let n = p.len();
    if n == 0 || wl.history.is_empty() {
        return OverlapPeak::NONE;
    }
    let block = (&mut wl.history[..], &mut wl.out[..], &mut wl.geometry[..]);
    over_row_blocks(0, n, &wl.start, block, &|r0, r1, b| rows.block(r0, r1, b))
}

/// The read-only inputs of [`wall_forces`], one block of rows at a time.
struct WallRows<'a> {
    ctx: ForceContext<'a>,
    p: &'a Particles,
    walls: &'a [Wall],
    gap: f64,
    start: &'a [u32],
    wall: &'a [u16],
    feature: &'a [u32],
}

impl WallRows<'_> {
    /// One block of rows `r0..r1`, whose candidates are the given slices.
    fn block(&self, r0: usize, r1: usize, (hist, out, geom): WallBlock) -> OverlapPeak {
        let base = self.start[r0] as usize;
        let mut peak = OverlapPeak::NONE;
        for i in r0..r1 {
            let (q0, q1) = (
                self.start[i] as usize - base,
                self.start[i + 1] as usize - base,
            );
            if q0 == q1 {
                continue;
            }
            let row_peak = self.row(
                i,
                base + q0,
                &mut hist[q0..q1],
                &mut out[q0..q1],
                &mut geom[q0..q1],
            );
            peak = OverlapPeak::max(peak, row_peak);
        }
        peak
    }

    /// The candidates of particle `i` (global index of the first: `first`).
    fn row(
        &self,
        i: usize,
        first: usize,
        hist: &mut [ContactHistory],
        out: &mut [WallOutput],
        geom: &mut [Option<SurfacePoint>],
    ) -> OverlapPeak {
        let p = self.p;
        let xi = p.position[i];
        let ri = p.radius[i];
        let m = hist.len();
        let wall = &self.wall[first..first + m];
        let feature = &self.feature[first..first + m];
        for k in 0..m {
            geom[k] = self.walls[wall[k] as usize]
                .closest(feature[k], xi)
                .filter(|sp| sp.distance < ri + self.gap);
        }
        // per wall: the shape's own filter, then the coincident-point safety filter (spec §5.2)
        let mut g0 = 0;
        while g0 < m {
            let w = wall[g0];
            let mut g1 = g0 + 1;
            while g1 < m && wall[g1] == w {
                g1 += 1;
            }
            if g1 - g0 > 1 {
                self.walls[w as usize].shape.resolve(
                    &feature[g0..g1],
                    &mut geom[g0..g1],
                    &mut hist[g0..g1],
                );
                let tol2 = (1e-9 * ri) * (1e-9 * ri);
                for a in g0 + 1..g1 {
                    if let Some(pa) = geom[a] {
                        if (g0..a).any(|b| {
                            geom[b].is_some_and(|pb| (pb.point - pa.point).length_squared() <= tol2)
                        }) {
                            geom[a] = None;
                        }
                    }
                }
            }
            g0 = g1;
        }
        let mut peak = OverlapPeak::NONE;
        for k in 0..m {
            let h = &mut hist[k];
            let Some(sp) = geom[k] else {
                if !h.is_empty() {
                    *h = ContactHistory::default();
                }
                out[k] = WallOutput::default();
                continue;
            };
            let w = &self.walls[wall[k] as usize];
            let n = sp.normal;
            let delta = ri - sp.distance;
            let rel = delta / ri;
            if rel > peak.relative {
                peak = OverlapPeak {
                    relative: rel,
                    index: first + k,
                };
            }
            let li = ri - 0.5 * delta;
            let wi = p.angular_velocity[i];
            let input = ContactInput {
                normal: n,
                overlap: delta,
                r_eff: ri,
                m_eff: 1.0 / p.inv_mass[i],
                lever_i: li,
                lever_j: 0.0,
                v_rel: p.velocity[i] - li * wi.cross(n) - w.velocity_at(sp.point),
                omega_rel: wi - w.angular_velocity,
                inv_inertia_sum: p.inv_inertia[i],
                dt: self.ctx.dt,
                history_dt: self.ctx.history_dt,
            };
            let params = self.ctx.table.get(p.material[i], w.material.0);
            out[k] = match evaluate(self.ctx.law, params, &input, h) {
                Some(o) => WallOutput {
                    force: o.force,
                    torque: o.torque_i,
                    rolling: o.rolling_limit_i,
                    wall_torque: o.torque_j,
                    // where the particle's lever arm ℓ puts the force: the wall's torque is then
                    // exactly the reaction of the particle's
                    point: xi - li * n,
                },
                None => WallOutput::default(),
            };
        }
        peak
    }
}

/// Stage 3c: the wrench of the particles on each wall, summed in contact order (deterministic), and
/// the per-feature force totals of the walls that keep them.
///
/// With the Standard rolling model the torque a particle gets from its rolling limiter is shared among
/// its contacts in proportion to their limits μ_r F_n ℓ; a wall contact's share reacts on the wall.
pub(crate) fn wall_wrenches(
    walls: &[Wall],
    nb: &Neighbours,
    rolling: &[(DVec3, f64)],
    wrench: &mut [Wrench],
    feature_forces: &mut [Vec<DVec3>],
) {
    for (w, wall) in wrench.iter_mut().zip(walls) {
        *w = Wrench {
            point: wall.torque_point_world(),
            ..Wrench::default()
        };
    }
    for f in feature_forces.iter_mut() {
        f.fill(DVec3::ZERO);
    }
    let wl = &nb.walls;
    for (k, o) in wl.out.iter().enumerate() {
        if o.force == DVec3::ZERO && o.wall_torque == DVec3::ZERO {
            continue;
        }
        let wi = wl.wall[k] as usize;
        let f = -o.force;
        let w = &mut wrench[wi];
        w.force += f;
        w.torque += (o.point - w.point).cross(f) + o.wall_torque;
        if o.rolling > 0.0 {
            let (tr, limit) = rolling[wl.particle[k] as usize];
            if limit > 0.0 {
                w.torque -= tr * (o.rolling / limit);
            }
        }
        if let Some(totals) = feature_forces.get_mut(wi).filter(|t| !t.is_empty()) {
            totals[wl.feature[k] as usize] += f;
        }
    }
}

/// Stage 4: gather every contribution per particle in a fixed order, then the second half kick.
/// Returns the index of the first particle whose state is not finite, if any.
pub(crate) fn gather_kick(
    p: &mut Particles,
    nb: &Neighbours,
    gravity: DVec3,
    dt: f64,
    rolling: &mut [(DVec3, f64)],
    at_rest_limiter: bool,
) -> Option<usize> {
    let half = 0.5 * dt;
    let pl = &nb.pairs;
    let wl = &nb.walls;
    let Particles {
        velocity,
        angular_velocity,
        inv_mass,
        inv_inertia,
        force,
        torque,
        ..
    } = p;
    velocity
        .par_chunks_mut(ROW_CHUNK)
        .zip(angular_velocity.par_chunks_mut(ROW_CHUNK))
        .zip(force.par_chunks_mut(ROW_CHUNK))
        .zip(torque.par_chunks_mut(ROW_CHUNK))
        .zip(rolling.par_chunks_mut(ROW_CHUNK))
        .enumerate()
        .map(|(ch, ((((v, w), f), t), roll))| {
            let base = ch * ROW_CHUNK;
            let mut bad = None;
            for k in 0..v.len() {
                let i = base + k;
                let row = &pl.row_total[i];
                let mut fi = gravity / inv_mass[i] + row.force;
                let mut ti = row.torque;
                let mut limit = row.rolling;
                for &q in
                    &pl.second_pairs[pl.second_start[i] as usize..pl.second_start[i + 1] as usize]
                {
                    let o = &pl.out[q as usize];
                    fi -= o.force;
                    ti += o.torque_j;
                    limit += o.rolling_j;
                }
                for o in &wl.out[wl.start[i] as usize..wl.start[i + 1] as usize] {
                    fi += o.force;
                    ti += o.torque;
                    limit += o.rolling;
                }
                if limit > 0.0 {
                    let tr = if at_rest_limiter {
                        standard_torque(limit, w[k], ti, inv_inertia[i], dt)
                    } else {
                        standard_torque_unlimited(limit, w[k])
                    };
                    roll[k] = (tr, limit);
                    ti += tr;
                } else {
                    roll[k] = (DVec3::ZERO, 0.0);
                }
                f[k] = fi;
                t[k] = ti;
                v[k] += half * inv_mass[i] * fi;
                w[k] += half * inv_inertia[i] * ti;
                if bad.is_none() && !(v[k].is_finite() && w[k].is_finite()) {
                    bad = Some(i);
                }
            }
            bad
        })
        .reduce(
            || None,
            |a, b| match (a, b) {
                (Some(x), Some(y)) => Some(x.min(y)),
                (x, None) => x,
                (None, y) => y,
            },
        )
}
