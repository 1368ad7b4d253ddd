//! Stage 3a, the pair forces, row by row.

use super::*;
use crate::contact::batch::{self, ContactBatch, LaneGeometry, LaneHistory};
#[cfg(target_arch = "x86_64")]
use crate::contact::lanes::Avx;
use crate::contact::lanes::{gather, Lanes, Portable, V3, W};
use crate::contact::{holds_contact, PairKernel, PairParams, RollingModel};

/// How a block of rows is evaluated: the [`PairKernel`] resolved against the law and the CPU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Path {
    Scalar,
    Portable,
    #[cfg(target_arch = "x86_64")]
    Avx2,
}

impl Path {
    fn choose(kernel: PairKernel, law: &crate::contact::ContactLaw) -> Path {
        if kernel == PairKernel::Scalar || !batch::supports(law) {
            return Path::Scalar;
        }
        #[cfg(target_arch = "x86_64")]
        if kernel == PairKernel::Auto && std::arch::is_x86_feature_detected!("avx2") {
            return Path::Avx2;
        }
        Path::Portable
    }
}

/// Stage 3a: every particle pair once, row by row (a row is the pairs whose first particle is i).
/// The first particle's share is summed over its row in pair order into `row_total[i]`; the second
/// particle's share is written per pair for the gather. Returns the largest δ / min(R_i, R_j).
pub(crate) fn pair_forces(
    ctx: ForceContext,
    p: &Particles,
    nb: &mut Neighbours,
    kernel: PairKernel,
) -> OverlapPeak {
    let n = p.len();
    if n == 0 {
        return OverlapPeak::NONE;
    }
    // what lets the lanes index without bounds checks
    assert!(nb.fits_checked(p), "{LISTS_UNFIT}");
    let pl = &mut nb.pairs;
    pl.row_total.resize(n, RowTotal::default());
    let rows = PairRows {
        ctx,
        p,
        gap: nb.gap_pair,
        row_start: &pl.row_start,
        second: &pl.second,
    };
    let block = PairBlock {
        history: &mut pl.history[..],
        rolling: &mut pl.rolling[..],
        out: &mut pl.out[..],
        total: &mut pl.row_total[..],
    };
    let path = Path::choose(kernel, ctx.law);
    over_row_blocks(0, n, &pl.row_start, block, &|r0, r1, b| match path {
        Path::Scalar => rows.block(r0, r1, b),
        // SAFETY: the lists fit the particles (asserted above).
        Path::Portable => unsafe { rows.block_lanes::<Portable>(r0, r1, b) },
        // SAFETY: `Path::choose` found AVX2 on this CPU; the lists fit the particles.
        #[cfg(target_arch = "x86_64")]
        Path::Avx2 => unsafe { rows.block_avx2(r0, r1, b) },
    })
}

/// The pair stage's per-pair and per-row slices of one block of rows.
struct PairBlock<'a> {
    history: &'a mut [PairHistory],
    /// EPSD rolling springs: one a pair, or none at all.
    rolling: &'a mut [DVec3],
    out: &'a mut [PairOutput],
    total: &'a mut [RowTotal],
}

impl RowBlock for PairBlock<'_> {
    fn split_at(self, contacts: usize, rows: usize) -> (Self, Self) {
        let (h0, h1) = self.history.split_at_mut(contacts);
        let cut = if self.rolling.is_empty() { 0 } else { contacts };
        let (r0, r1) = self.rolling.split_at_mut(cut);
        let (o0, o1) = self.out.split_at_mut(contacts);
        let (t0, t1) = self.total.split_at_mut(rows);
        (
            PairBlock {
                history: h0,
                rolling: r0,
                out: o0,
                total: t0,
            },
            PairBlock {
                history: h1,
                rolling: r1,
                out: o1,
                total: t1,
            },
        )
    }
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
    fn block(&self, r0: usize, r1: usize, b: PairBlock) -> OverlapPeak {
        let base = self.row_start[r0] as usize;
        let mut peak = OverlapPeak::NONE;
        let springs = !b.rolling.is_empty();
        for i in r0..r1 {
            let (q0, q1) = (
                self.row_start[i] as usize - base,
                self.row_start[i + 1] as usize - base,
            );
            let rolling = if springs {
                &mut b.rolling[q0..q1]
            } else {
                &mut []
            };
            let row = (&mut b.history[q0..q1], rolling, &mut b.out[q0..q1]);
            b.total[i - r0] = self.row(i, base + q0, row, &mut peak);
        }
        peak
    }

    /// The pairs of particle `i` (global index of the first: `first`); `rolling` is empty unless
    /// the model keeps EPSD springs.
    #[inline(always)]
    fn row(
        &self,
        i: usize,
        first: usize,
        (hist, rolling, out): (&mut [PairHistory], &mut [DVec3], &mut [PairOutput]),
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
                if h.in_contact() {
                    *h = PairHistory::default();
                    if let Some(r) = rolling.get_mut(k) {
                        *r = DVec3::ZERO;
                    }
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
            let mut state = h.with_rolling(rolling.get(k).copied().unwrap_or(DVec3::ZERO));
            let result = evaluate(ctx.law, params, &input, &mut state);
            *h = state.into();
            if let Some(r) = rolling.get_mut(k) {
                *r = state.rolling;
            }
            out[k] = match result {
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

/// Four candidate pairs within reach: (pair offset in the block, first particle); the lanes past
/// the count repeat the first.
type Candidates = [(usize, usize); W];

impl PairRows<'_> {
    /// [`PairRows::block_lanes`] with AVX2 lanes, compiled for AVX2.
    ///
    /// # Safety
    /// The CPU has AVX2, and the lists fit the particles (see [`PairRows::block_lanes`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn block_avx2(&self, r0: usize, r1: usize, b: PairBlock) -> OverlapPeak {
        // SAFETY: the caller's
        unsafe { self.block_lanes::<Avx>(r0, r1, b) }
    }

    /// One block of rows `r0..r1`, four pairs within reach at a time: the same bits as
    /// [`PairRows::block`]. Each candidate is first tested for reach on its own (the positions and
    /// radii alone, the test [`PairRows::row`] makes); a candidate out of reach has its history
    /// cleared there and goes no further, and those within reach are queued in pair order, so that
    /// a batch's four lanes are four pairs that may touch, not four list entries of which half lie
    /// in the skin. Their geometry and kinematics are computed in lanes, the contact test and the
    /// overlap peak lane by lane in pair order, then the law ([`ContactBatch`]) in lanes, and the
    /// results written back lane by lane, so each row's total is still summed in pair order. Only
    /// for laws that [`batch::supports`] (no EPSD springs).
    ///
    /// Its loads are not bounds-checked (the checks were a sixth of a particle-step's instructions).
    ///
    /// # Safety
    /// The lists fit the particles (`Neighbours::fit`: the rows' part,
    /// [`crate::neighbor::PairList::rows_fit`], over `p.len()` particles, and
    /// [`Particles::arrays_fit`]): then every row index lies in `0..n`, every pair offset in the
    /// block's slices and every second particle in `0..n`.
    #[inline(always)]
    unsafe fn block_lanes<L: Lanes>(&self, r0: usize, r1: usize, mut b: PairBlock) -> OverlapPeak {
        let p = self.p;
        let base = self.row_start[r0] as usize;
        let mut peak = OverlapPeak::NONE;
        b.total.fill(RowTotal::default());
        let mut batch = ContactBatch::default();
        let mut cand: Candidates = [(0, 0); W];
        let mut count = 0;
        for i in r0..r1 {
            // SAFETY (every index of this loop): the caller's; a row i of the block lies in
            // 0..n, its pairs' offsets in the block's slices, its second particles in 0..n
            let (xi, ri) = unsafe { (*at(&p.position, i), *at(&p.radius, i)) };
            let (lo, hi) = unsafe { (*at(self.row_start, i), *at(self.row_start, i + 1)) };
            for q in lo as usize - base..hi as usize - base {
                let j = unsafe { *at(self.second, base + q) } as usize;
                let (xj, rj) = unsafe { (*at(&p.position, j), *at(&p.radius, j)) };
                let rsum = ri + rj;
                let reach = rsum + self.gap;
                // the test `PairRows::row` makes, so a NaN distance counts as within reach there
                // too (not `<`, which would drop it)
                let beyond = (xi - xj).length_squared() >= reach * reach;
                let within = !beyond;
                // queued without a branch (about half the candidates are in reach, so a branch
                // on it would be mispredicted every other time); the next candidate overwrites
                // an entry out of reach
                cand[count] = (q, i);
                count += within as usize;
                // as `PairRows::row`: an empty history's output is already zero, so only a
                // contact that has just ended is cleared (rare, so this branch is predicted)
                let h = unsafe { at_mut(b.history, q) };
                if beyond & h.in_contact() {
                    *h = PairHistory::default();
                    *unsafe { at_mut(b.out, q) } = PairOutput::default();
                }
                if count == W {
                    // SAFETY: the queue holds rows and pair offsets of this block
                    unsafe {
                        self.candidates::<L>(&cand, count, &mut batch, &mut b, &mut peak, r0)
                    };
                    count = 0;
                }
            }
        }
        if count > 0 {
            for l in count..W {
                cand[l] = cand[0];
            }
            // SAFETY: as above
            unsafe { self.candidates::<L>(&cand, count, &mut batch, &mut b, &mut peak, r0) };
        }
        peak
    }

    /// The first `count` lanes of `cand` (see [`PairRows::block_lanes`]).
    ///
    /// # Safety
    /// As [`PairRows::block_lanes`], and every lane of `cand` is a pair offset in `b`'s slices
    /// and its first particle, a row of the block (`r0..`).
    #[inline(always)]
    unsafe fn candidates<L: Lanes>(
        &self,
        cand: &Candidates,
        count: usize,
        batch: &mut ContactBatch,
        b: &mut PairBlock,
        peak: &mut OverlapPeak,
        r0: usize,
    ) {
        let (p, ctx) = (self.p, self.ctx);
        let base = self.row_start[r0] as usize;
        let fi = [cand[0].1, cand[1].1, cand[2].1, cand[3].1];
        let q = [cand[0].0, cand[1].0, cand[2].0, cand[3].0];
        // the reach test's distances are computed again here, in lanes: four stored scalars read
        // back as a vector would wait on the store buffer (see `contact/batch.rs`)
        // SAFETY (every index below): the caller's; `fi` are rows, `sj` their second particles
        let se = |l: usize| unsafe { *at(self.second, base + q[l]) } as usize;
        let sj = [se(0), se(1), se(2), se(3)];
        // the geometry, as `PairRows::row` computes it
        let gather3 = |a: &[DVec3], idx: &[usize; W]| unsafe { V3::<L>::gather(a, idx) };
        let gather1 = |a: &[f64], idx: &[usize; W]| unsafe { gather::<L>(a, idx) };
        let d = gather3(&p.position, &fi) - gather3(&p.position, &sj);
        let (ri, rj) = (gather1(&p.radius, &fi), gather1(&p.radius, &sj));
        let rsum = ri + rj;
        let r2 = d.dot(d);
        let dist = r2.sqrt();
        let inv = L::splat(1.0) / (dist * rsum);
        let normal = d.scale(rsum * inv);
        let overlap = rsum - dist;
        // min of two positive radii: `f64::min`'s bits
        let r_min = L::select(ri.lt(rj), ri, rj);
        let r_eff = ri * rj * dist * inv;
        let half = L::splat(0.5);
        let (lever_i, lever_j) = (ri - half * overlap, rj - half * overlap);
        let inv_m = gather1(&p.inv_mass, &fi) + gather1(&p.inv_mass, &sj);
        let (wi, wj) = (
            gather3(&p.angular_velocity, &fi),
            gather3(&p.angular_velocity, &sj),
        );
        let v_rel = (gather3(&p.velocity, &fi) - gather3(&p.velocity, &sj))
            - (wi.scale(lever_i) + wj.scale(lever_j)).cross(normal);
        let inv_inertia_sum = if ctx.law.rolling == RollingModel::RelativeSpin {
            gather1(&p.inv_inertia, &fi) + gather1(&p.inv_inertia, &sj)
        } else {
            L::splat(0.0)
        };
        let g = LaneGeometry {
            normal,
            overlap,
            r_eff,
            m_eff: L::splat(1.0) / inv_m,
            lever_i,
            lever_j,
            v_rel,
            omega_rel: wi - wj,
            inv_inertia_sum,
        };
        let mut lanes = [[0.0; W]; 3];
        overlap.store(&mut lanes[0]);
        r_min.store(&mut lanes[1]);
        r_eff.store(&mut lanes[2]);
        let [delta, r_min, r_eff] = lanes;
        // the contact test and the peak, lane by lane in pair order
        let mut params: [Option<&PairParams>; W] = [None; W];
        for l in 0..count {
            let h = unsafe { at_mut(b.history, q[l]) };
            if delta[l] > peak.relative * r_min[l] {
                *peak = OverlapPeak {
                    relative: delta[l] / r_min[l],
                    index: base + q[l],
                };
            }
            let (mi, mj) = unsafe { (*at(&p.material, fi[l]), *at(&p.material, sj[l])) };
            let params_l = ctx.table.get(mi, mj);
            if !holds_contact(ctx.law, params_l, delta[l], r_eff[l], h.jkr_root) {
                *h = PairHistory::default();
                *unsafe { at_mut(b.out, q[l]) } = PairOutput::default();
                continue;
            }
            params[l] = Some(params_l);
        }
        let Some(first) = params.iter().flatten().next() else {
            return;
        };
        let contact = params.map(|p| p.is_some());
        let shared = params.iter().flatten().all(|p| std::ptr::eq(*p, *first));
        let params = if shared {
            batch::Params::Shared(first)
        } else {
            batch::Params::Mixed(params.map(|p| p.unwrap_or(first)))
        };
        let h = unsafe { LaneHistory::gather(b.history, &q) };
        batch.evaluate::<L>(ctx.law, (ctx.history_dt, ctx.dt), contact, (&g, &h, params));
        let v3 = |a: &[[f64; W]; 3], l: usize| DVec3::new(a[0][l], a[1][l], a[2][l]);
        for l in 0..count {
            if !contact[l] {
                continue;
            }
            *unsafe { at_mut(b.history, q[l]) } = batch.history(l);
            let force = v3(&batch.force, l);
            let total = unsafe { at_mut(b.total, fi[l] - r0) };
            total.force += force;
            total.torque += v3(&batch.torque_i, l);
            total.rolling += batch.rolling_i[l];
            *unsafe { at_mut(b.out, q[l]) } = PairOutput {
                force,
                torque_j: v3(&batch.torque_j, l),
                rolling_j: batch.rolling_j[l],
            };
        }
    }
}
