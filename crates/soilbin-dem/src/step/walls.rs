//! Stage 3b and 3c: the wall forces and the wrenches on the walls.

use super::*;

/// The wall stage's per-candidate slices of one block of rows.
type WallBlock<'a> = (
    &'a mut [ContactHistory],
    &'a mut [WallOutput],
    &'a mut [Option<SurfacePoint>],
);

impl RowBlock for WallBlock<'_> {
    fn split_at(self, contacts: usize, _rows: usize) -> (Self, Self) {
        let (h0, h1) = self.0.split_at_mut(contacts);
        let (o0, o1) = self.1.split_at_mut(contacts);
        let (g0, g1) = self.2.split_at_mut(contacts);
        ((h0, o0, g0), (h1, o1, g1))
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
