//! The contact law four contacts at a time ([`super::lanes`]), for the particle pairs.
//!
//! [`evaluate`](super::evaluate) is a chain of dependent operations — a square root, the JKR
//! root's divisions and the test that waits on each, another square root for the dashpots, the
//! Coulomb cap's — and one contact's chain is longer than the processor can look ahead, so the
//! scalar law waits on its own latencies. [`ContactBatch::evaluate`] runs four contacts' chains
//! side by side in the lanes of one register, operation for operation as `evaluate` does them, with
//! every branch a select: each lane ends in the bits `evaluate` gives that contact.
//!
//! It covers the laws whose rolling resistance is Standard (with or without its limiter), relative
//! spin or absent, every JKR lifecycle, friction cap and tangential option, without the tensile clamp
//! ([`supports`]); the others run `evaluate` pair by pair. Whether a pair holds a contact is
//! decided before it enters a batch ([`super::holds_contact`]), and a new or lost JKR root (no
//! warm start, or the Newton steps fail) is found by the scalar closed form, lane by lane.
//!
//! The inputs reach the lanes without a round trip through memory lane by lane: the geometry
//! ([`LaneGeometry`]) is computed in lanes, the histories ([`LaneHistory`]) are loaded straight
//! from the pair list, and a batch whose four pairs share one [`PairParams`] (one soil: nearly
//! every batch) takes its parameters splatted ([`Params::Shared`]); a batch of mixed materials
//! loads each field from its four pairs' parameters ([`Params::Mixed`]). A vector load of four
//! values just written one by one waits for the stores to retire (the store buffer cannot
//! forward them); neither path makes one.

use super::lanes::{Lanes, V3, W};
use super::{jkr, ContactLaw, FrictionCap, NormalModel, PairParams};
use crate::contact::rolling::RollingModel;
use crate::contact::tangential::SlipSpring;
use crate::neighbor::PairHistory;

/// True when [`ContactBatch::evaluate`] computes this law (see the module docs).
pub(crate) fn supports(law: &ContactLaw) -> bool {
    matches!(
        law.rolling,
        RollingModel::Standard | RollingModel::StandardNoLimiter | RollingModel::RelativeSpin
    ) && !law.tensile_clamp
}

/// Where a batch's pair parameters come from.
#[derive(Clone, Copy)]
pub(crate) enum Params<'a> {
    /// Every lane's pair has these.
    Shared(&'a PairParams),
    /// Lane by lane (the lanes that hold no contact repeat a lane that does).
    Mixed([&'a PairParams; W]),
}

/// The JKR constants of a pair's normal model as lane values: (1 for JKR or 0 for Hertz, surface
/// energy, √C, adhesion).
#[inline(always)]
fn normal_lanes(p: &PairParams) -> (f64, f64, f64, f64) {
    match p.normal {
        NormalModel::Jkr(j) => (1.0, j.surface_energy, j.sqrt_c, j.adhesion),
        NormalModel::Hertz => (0.0, 0.0, 0.0, 0.0),
    }
}

/// The results of a batch of [`W`] contacts.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ContactBatch {
    /// Results: the new history (tangential spring, Hertz radius, JKR root).
    spring: [[f64; W]; 3],
    h_radius: [f64; W],
    jkr_root: [f64; W],
    /// Results: force on i, torques on i and j, Standard rolling limits on i and j.
    pub force: [[f64; W]; 3],
    pub torque_i: [[f64; W]; 3],
    pub torque_j: [[f64; W]; 3],
    pub rolling_i: [f64; W],
    pub rolling_j: [f64; W],
}

/// The geometry and kinematics of four contacts (the lanes of [`super::ContactInput`]'s fields).
pub(crate) struct LaneGeometry<L> {
    pub normal: V3<L>,
    pub overlap: L,
    pub r_eff: L,
    pub m_eff: L,
    pub lever_i: L,
    pub lever_j: L,
    pub v_rel: V3<L>,
    /// ω_i − ω_j: read only by relative-spin rolling.
    pub omega_rel: V3<L>,
    /// 1/I_i + 1/I_j: read only by relative-spin rolling (zero lanes for the other models).
    pub inv_inertia_sum: L,
}

/// Four pairs' histories (the lanes of [`PairHistory`]'s fields).
pub(crate) struct LaneHistory<L> {
    spring: V3<L>,
    radius: L,
    jkr_root: L,
}

impl<L: Lanes> LaneHistory<L> {
    /// Lane l from `h[q[l]]`, without bounds checks.
    ///
    /// # Safety
    /// Every `q[l] < h.len()`.
    #[inline(always)]
    pub unsafe fn gather(h: &[PairHistory], q: &[usize; W]) -> Self {
        // SAFETY: the caller's
        let at = |l: usize| unsafe { crate::step::at(h, q[l]) };
        let (a, b, c, d) = (at(0), at(1), at(2), at(3));
        let lanes = |f: fn(&PairHistory) -> f64| L::load(&[f(a), f(b), f(c), f(d)]);
        LaneHistory {
            spring: V3 {
                x: lanes(|h| h.spring.x),
                y: lanes(|h| h.spring.y),
                z: lanes(|h| h.spring.z),
            },
            radius: lanes(|h| h.radius),
            jkr_root: lanes(|h| h.jkr_root),
        }
    }
}

/// The pair parameters in lanes.
struct LaneParams<L> {
    e_star: L,
    g_star: L,
    normal_damping: L,
    tangential_damping: L,
    friction: L,
    rolling_friction: L,
    jkr: L,
    surface_energy: L,
    sqrt_c: L,
    adhesion: L,
}

impl<L: Lanes> LaneParams<L> {
    #[inline(always)]
    fn new(params: Params) -> Self {
        match params {
            Params::Shared(p) => Self::from(|f: fn(&PairParams) -> f64| L::splat(f(p))),
            Params::Mixed(p) => Self::from(|f: fn(&PairParams) -> f64| {
                L::load(&[f(p[0]), f(p[1]), f(p[2]), f(p[3])])
            }),
        }
    }

    /// Each parameter's lanes from `lanes`, which reads one field of each lane's pair.
    #[inline(always)]
    fn from(lanes: impl Fn(fn(&PairParams) -> f64) -> L) -> Self {
        LaneParams {
            e_star: lanes(|p| p.e_star),
            g_star: lanes(|p| p.g_star),
            normal_damping: lanes(|p| p.normal_damping_per_root),
            tangential_damping: lanes(|p| p.tangential_damping_per_root),
            friction: lanes(|p| p.friction),
            rolling_friction: lanes(|p| p.rolling_friction),
            jkr: lanes(|p| normal_lanes(p).0),
            surface_energy: lanes(|p| normal_lanes(p).1),
            sqrt_c: lanes(|p| normal_lanes(p).2),
            adhesion: lanes(|p| normal_lanes(p).3),
        }
    }
}

impl ContactBatch {
    /// Lane `l`'s new history (tangential spring, Hertz radius, JKR root).
    #[inline(always)]
    pub fn history(&self, l: usize) -> PairHistory {
        PairHistory {
            spring: glam::DVec3::new(self.spring[0][l], self.spring[1][l], self.spring[2][l]),
            radius: self.h_radius[l],
            jkr_root: self.jkr_root[l],
        }
    }

    /// Evaluates the lanes as [`super::evaluate`] would, leaving the results and new histories in
    /// the batch; a lane whose `contact` is false computes nothing of use and must be ignored (its
    /// root is not solved).
    ///
    /// `dt` is the spring's time step (the contact input's `history_dt`), `step_dt` the step's
    /// (`dt`, which caps the relative-spin torque).
    #[inline(always)]
    pub fn evaluate<L: Lanes>(
        &mut self,
        law: &ContactLaw,
        (dt, step_dt): (f64, f64),
        contact: [bool; W],
        (g, h, params): (&LaneGeometry<L>, &LaneHistory<L>, Params),
    ) {
        let p = LaneParams::new(params);
        let s = roots(contact, g, h, &p);
        let (load, torques) = self.forces(law, dt, g, h, &p, s);
        self.rolling(law, step_dt, g, &p, load, torques);
    }
}

/// √a of each JKR lane: [`jkr::contact_root_from`]'s Newton–Chebyshev steps in the lanes with a
/// root from last step, the closed form [`jkr::contact_radius`] in the others.
#[inline(always)]
fn roots<L: Lanes>(
    contact: [bool; W],
    g: &LaneGeometry<L>,
    h: &LaneHistory<L>,
    p: &LaneParams<L>,
) -> [f64; W] {
    let zero = L::splat(0.0);
    let one = |c: bool| if c { 1.0 } else { 0.0 };
    let on = L::load(&[
        one(contact[0]),
        one(contact[1]),
        one(contact[2]),
        one(contact[3]),
    ]);
    let on = on.gt(zero);
    let jkr = p.jkr.gt(zero) & on;
    let s_prev = h.jkr_root;
    let (delta, r) = (g.overlap, g.r_eff);
    let k = L::splat(2.0) * p.sqrt_c * r;
    let dr = delta * r;
    let mut s = s_prev;
    let mut active = jkr & s_prev.gt(zero);
    let mut solved = !jkr & jkr;
    for _ in 0..jkr::ROOT_ITERATIONS {
        if !L::any(active) {
            break;
        }
        let s2 = s * s;
        let s3 = s2 * s;
        let slope = L::splat(4.0) * s3 - k;
        // a NaN or non-positive slope ends the lane's warm start (compares false)
        let good = active & slope.gt(zero);
        let inv = L::splat(1.0) / slope;
        let u = (s3 * s - k * s - dr) * inv;
        let cu = L::splat(6.0) * s2 * inv * u;
        let small = cu.abs().le(L::splat(0.1));
        let next = L::select(small, s - u * (L::splat(1.0) + cu), s - u);
        s = L::select(good, next, s);
        let tail = L::splat(2.0) * cu * cu * u.abs();
        let converged = good & small & tail.le(L::splat(1e-16) * s);
        solved = solved | converged;
        active = good & !converged;
    }
    let mut out = [0.0; W];
    s.store(&mut out);
    let unsolved = L::bools(jkr & !solved);
    if unsolved.contains(&true) {
        let lanes = |v: L| {
            let mut a = [0.0; W];
            v.store(&mut a);
            a
        };
        let (delta, r, gamma, e) = (
            lanes(delta),
            lanes(r),
            lanes(p.surface_energy),
            lanes(p.e_star),
        );
        for l in 0..W {
            if unsolved[l] {
                out[l] = jkr::contact_radius(delta[l], r[l], gamma[l], e[l]).sqrt();
            }
        }
    }
    out
}

impl ContactBatch {
    /// The law's stages 1–4 on every lane, given the JKR roots `s` (see [`super::evaluate`]);
    /// returns the friction load, which bounds the rolling resistance, and the tangential force's
    /// torques on i and j, which the rolling stage completes and stores.
    #[inline(always)]
    fn forces<L: Lanes>(
        &mut self,
        law: &ContactLaw,
        dt: f64,
        g: &LaneGeometry<L>,
        h: &LaneHistory<L>,
        p: &LaneParams<L>,
        s: [f64; W],
    ) -> (L, [V3<L>; 2]) {
        let zero = L::splat(0.0);
        let (delta, r, e) = (g.overlap, g.r_eff, p.e_star);
        let (n, v) = (g.normal, g.v_rel);
        let jkr = p.jkr.gt(zero);
        let s_prev = h.jkr_root;

        // 1. normal elastic: Hertz radius; JKR forces on the root, or Hertz
        let radius = L::select(delta.gt(zero), (r * delta).sqrt(), zero);
        let s = L::load(&s);
        let a = s * s;
        let sqrt_c = p.sqrt_c;
        let repulsive = L::splat(4.0 / 3.0) * e * a * (L::splat(2.0) * sqrt_c * s + delta);
        let f_jkr = repulsive - p.adhesion * a * s;
        let load_jkr = match law.friction_cap {
            FrictionCap::Repulsive => repulsive,
            FrictionCap::PullOffShifted => {
                (f_jkr + L::splat(6.0 * std::f64::consts::PI) * p.surface_energy * r).abs()
            }
        };
        let f_hertz = L::splat(4.0 / 3.0) * e * radius * delta;
        let f_elastic = L::select(jkr, f_jkr, f_hertz);
        let jkr_root = L::select(jkr, s, s_prev);

        // 2. normal damping; 3. friction load
        let v_n = v.dot(n);
        let root_am = (radius * g.m_eff).sqrt();
        let f_n = f_elastic - p.normal_damping * root_am * v_n;
        let load = L::select(jkr, load_jkr, f_n.abs());

        // 4. tangential spring, rotated into the plane, with the Coulomb cap
        let h_radius = h.radius;
        let mut xi = h.spring;
        if law.tangential.rescale_on_unloading {
            let shrinks = radius.lt(h_radius) & h_radius.gt(zero);
            xi = V3::select(shrinks, xi.scale(radius / h_radius), xi);
        }
        let s_t = L::splat(8.0) * p.g_star * radius;
        let v_t = v - n.scale(v_n);
        let hn = xi.dot(n);
        let proj = xi - n.scale(hn);
        let p2 = proj.dot(proj);
        let rotated = V3::select(
            p2.gt(zero),
            proj.scale((xi.dot(xi) / p2).sqrt()),
            V3::splat(zero),
        );
        let xi = V3::select(hn.eq(zero), xi, rotated) + v_t.scale(L::splat(dt));
        let damping = p.tangential_damping * root_am;
        let f = xi.scale(-s_t) - v_t.scale(damping);
        let f2 = f.dot(f);
        let limit = p.friction * load;
        let over = f2.gt(limit * limit);
        let slides = over & limit.gt(zero) & f2.gt(zero);
        let capped = f.scale(limit / f2.sqrt());
        let stored = match law.tangential.slip_spring {
            SlipSpring::Elastic => (-capped).div(s_t),
            SlipSpring::WithDamping => (-(capped + v_t.scale(damping))).div(s_t),
        };
        // sliding: the capped force; over the cap with no load: nothing; not touching: nothing
        let kept = (!over | slides) & radius.gt(zero);
        let f_t = V3::select(kept, V3::select(slides, capped, f), V3::splat(zero));
        let xi = V3::select(kept, V3::select(slides, stored, xi), V3::splat(zero));

        // the force, and the tangential force's torques
        let arm = n.cross(f_t);
        let (li, lj) = (g.lever_i, g.lever_j);
        (n.scale(f_n) + f_t).store(&mut self.force);
        xi.store(&mut self.spring);
        radius.store(&mut self.h_radius);
        jkr_root.store(&mut self.jkr_root);
        (load, [arm.scale(-li), arm.scale(-lj)])
    }

    /// Stage 5, rolling resistance, where the pair has rolling friction: Standard's limits for the
    /// gather, or relative spin's torque added to both torques ([`super::rolling`]'s
    /// `relative_spin_torque`, operation for operation); then the torques stored.
    #[inline(always)]
    fn rolling<L: Lanes>(
        &mut self,
        law: &ContactLaw,
        step_dt: f64,
        g: &LaneGeometry<L>,
        p: &LaneParams<L>,
        load: L,
        [t_i, t_j]: [V3<L>; 2],
    ) {
        let zero = L::splat(0.0);
        let mu_r = p.rolling_friction;
        let rolls = mu_r.gt(zero);
        if law.rolling != RollingModel::RelativeSpin {
            t_i.store(&mut self.torque_i);
            t_j.store(&mut self.torque_j);
            L::select(rolls, mu_r * load * g.lever_i, zero).store(&mut self.rolling_i);
            L::select(rolls, mu_r * load * g.lever_j, zero).store(&mut self.rolling_j);
            return;
        }
        zero.store(&mut self.rolling_i);
        zero.store(&mut self.rolling_j);
        let (n, w_rel) = (g.normal, g.omega_rel);
        let w = w_rel - n.scale(w_rel.dot(n));
        let wl = w.dot(w).sqrt();
        let tau = mu_r * load * g.r_eff;
        let cap = wl / (L::splat(step_dt) * g.inv_inertia_sum);
        let tau = L::select(tau.gt(cap), cap, tau);
        let spin = V3::select(
            wl.eq(zero) | mu_r.eq(zero),
            V3::splat(zero),
            (-w).scale(tau / wl),
        );
        V3::select(rolls, t_i + spin, t_i).store(&mut self.torque_i);
        V3::select(rolls, t_j - spin, t_j).store(&mut self.torque_j);
    }
}
