//! The stages of one step. Each is `fn stage(model, state…)` over the data that flows through it.
//!
//! Velocity Verlet (contact-model.md §4, LAMMPS `fix nve/sphere`):
//! 1. [`kick_drift`]: v^{n+½} = v^n + (Δt/2)F^n/m, ω likewise; x^{n+1} = x^n + Δt v^{n+½};
//! 2. neighbour rebuild when the largest displacement passes skin/2;
//! 3. [`pair_forces`] and [`wall_forces`] at x^{n+1} with v^{n+½}, ω^{n+½} (each pair once);
//! 4. [`gather_kick`]: per particle, in a fixed order, Σ pair + wall + gravity, the Standard rolling
//!    torque, then v^{n+1} = v^{n+½} + (Δt/2)F^{n+1}/m.

mod gather;
mod pairs;
mod walls;

pub(crate) use gather::gather_kick;
pub(crate) use pairs::pair_forces;
pub(crate) use walls::{wall_forces, wall_wrenches};

use crate::contact::rolling::{standard_torque, standard_torque_unlimited};
use crate::contact::PairTable;
use crate::contact::{evaluate, ContactHistory, ContactInput, ContactLaw};
use crate::neighbor::{
    DriftView, Neighbours, PairHistory, PairOutput, RowTotal, WallOutput, ROW_CHUNK,
};
use crate::particles::Particles;
use crate::wall::{SurfacePoint, Wall, Wrench};
use glam::DVec3;
use rayon::prelude::*;

/// `s[i]` without a bounds check: for the pair stage's and the gather's loops, whose every index
/// [`Neighbours::fit`] has vouched for (checked in debug builds).
///
/// # Safety
/// `i < s.len()`.
#[inline(always)]
pub(crate) unsafe fn at<T>(s: &[T], i: usize) -> &T {
    debug_assert!(i < s.len(), "index {i} of {}", s.len());
    // SAFETY: the caller's
    unsafe { s.get_unchecked(i) }
}

/// `s[i]` without a bounds check, mutable (see [`at`]).
///
/// # Safety
/// `i < s.len()`.
#[inline(always)]
pub(crate) unsafe fn at_mut<T>(s: &mut [T], i: usize) -> &mut T {
    debug_assert!(i < s.len(), "index {i} of {}", s.len());
    // SAFETY: the caller's
    unsafe { s.get_unchecked_mut(i) }
}

/// What the pair stage and the gather say when the lists do not fit the particles.
const LISTS_UNFIT: &str =
    "the contact lists do not fit the particles (changed since the lists were built?)";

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
/// is not finite), the largest squared step of any particle, and the first particle that moved more
/// than `overlap_bound` of its radius in one step.
pub(crate) struct Drift {
    pub disp2: f64,
    pub step2: f64,
    pub runaway: Option<usize>,
}

/// Stage 1: first half kick and drift. A particle that travels more than `overlap_bound` × R in one
/// step cannot be resolved by contact (its overlap could pass the bound within the step): the energy
/// is blowing up, and it is reported.
///
/// `view.chunk_disp2` receives each block of [`ROW_CHUNK`] particles' largest squared
/// displacement since the last rebuild (one slot a block) and `view.chunk_movers` the block's
/// particles displaced farther than √`view.mover2`, where the rebuild rule looks for the particles
/// that moved.
pub(crate) fn kick_drift(p: &mut Particles, view: DriftView, dt: f64, overlap_bound: f64) -> Drift {
    let DriftView {
        x_ref,
        chunk_disp2,
        chunk_movers,
        mover2,
    } = view;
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
    let (disp2, step2, runaway) = position
        .par_chunks_mut(ROW_CHUNK)
        .zip(velocity.par_chunks_mut(ROW_CHUNK))
        .zip(angular_velocity.par_chunks_mut(ROW_CHUNK))
        .zip(chunk_disp2.par_iter_mut())
        .zip(chunk_movers.par_iter_mut())
        .enumerate()
        .map(|(ch, ((((x, v), w), slot), movers))| {
            let base = ch * ROW_CHUNK;
            let mut worst: f64 = 0.0;
            let mut longest: f64 = 0.0;
            let mut runaway = None;
            movers.clear();
            // the block's part of every array, each as long as the block (so indexed unchecked)
            let len = x.len();
            let span = base..base + len;
            let (v, w) = (&mut v[..len], &mut w[..len]);
            let (inv_m, inv_i, r) = (
                &inv_mass[span.clone()],
                &inv_inertia[span.clone()],
                &radius[span.clone()],
            );
            let (f, t, x_ref) = (&force[span.clone()], &torque[span.clone()], &x_ref[span]);
            for k in 0..len {
                let i = base + k;
                v[k] += half * inv_m[k] * f[k];
                w[k] += half * inv_i[k] * t[k];
                let step = dt * v[k];
                x[k] += step;
                let reach = overlap_bound * r[k];
                let s2 = step.length_squared();
                if runaway.is_none() && s2 > reach * reach {
                    runaway = Some(i);
                }
                longest = longest.max(s2);
                let d2 = (x[k] - x_ref[k]).length_squared();
                worst = if d2.is_nan() { f64::NAN } else { worst.max(d2) };
                if d2 > mover2 {
                    movers.push(i as u32);
                }
            }
            *slot = worst;
            (worst, longest, runaway)
        })
        .reduce(
            || (0.0, 0.0, None),
            |a, b| {
                let d = if a.0.is_nan() || b.0.is_nan() {
                    f64::NAN
                } else {
                    a.0.max(b.0)
                };
                let r = match (a.2, b.2) {
                    (Some(x), Some(y)) => Some(x.min(y)),
                    (x, None) => x,
                    (None, y) => y,
                };
                (d, a.1.max(b.1), r)
            },
        );
    Drift {
        disp2,
        step2,
        runaway,
    }
}

/// The slices of a block of rows, cut in two at a contact offset and a row offset.
trait RowBlock: Send + Sized {
    fn split_at(self, contacts: usize, rows: usize) -> (Self, Self);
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
