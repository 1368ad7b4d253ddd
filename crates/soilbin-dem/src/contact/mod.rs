//! The contact law: a composition of sub-models evaluated in one fixed order, as LAMMPS GRANULAR
//! composes them (`granular_model.cpp`).
//!
//! - normal elastic: [`NormalModel`] per material pair, chosen once at mixing (Hertz, or JKR with
//!   its constants where the interaction has a surface energy) — [`hertz`], [`jkr`];
//! - normal damping: EDEM's restitution dashpot (in [`PairParams`]);
//! - tangential: Mindlin spring with Coulomb cap, [`TangentialModel`] — [`tangential`];
//! - rolling: [`RollingModel`] — [`rolling`];
//! - the model-wide options ([`JkrLifecycle`], [`FrictionCap`], the tensile clamp) in
//!   [`ContactLaw`], checked by [`ContactLaw::validate`] when a simulation is built.
//!
//! [`evaluate`] is the single function that fixes the order (normal elastic → normal damping →
//! friction load → tangential → rolling) and hands derived values explicitly from one stage to the
//! next: the friction load F_crit is computed once and used by both the Coulomb cap and the rolling
//! limit. Particle–particle and particle–wall contacts use the same function; a wall is a body of
//! infinite radius and mass (R* = R_i, m* = m_i, ℓ_j = 0).

pub(crate) mod batch;
pub mod hertz;
pub mod jkr;
pub(crate) mod lanes;
pub mod params;
pub mod rolling;
pub mod tangential;

pub use jkr::JkrLifecycle;
pub use params::{PairParams, PairTable};
pub use rolling::RollingModel;
pub use tangential::SlipSpring;

use crate::error::{DemError, DemResult};
use glam::DVec3;
use jkr::JkrConstants;
use serde::{Deserialize, Serialize};

/// Which normal load bounds friction (and rolling) in a cohesive contact (contact-model.md §2.1, §2.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum FrictionCap {
    /// EDEM: the repulsive part of the JKR force, 4E*a³/(3R*) (default).
    #[default]
    Repulsive,
    /// LAMMPS / Thornton: |F_JKR + 2 F_pulloff| = |F_JKR + 6πγR*|.
    PullOffShifted,
}

/// Tangential model options (contact-model.md §1.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TangentialModel {
    /// How the spring is stored while sliding (see [`tangential::SlipSpring`]).
    pub slip_spring: tangential::SlipSpring,
    /// Scale the spring by a/a_prev when the contact radius shrinks (LAMMPS `mindlin_rescale`),
    /// which removes the energy the "total" spring creates on unloading. Off by default (EDEM parity).
    pub rescale_on_unloading: bool,
}

/// Which implementation evaluates the particle pairs' contact law ([`batch`]). Every choice gives
/// the same bits: the batched law runs the scalar law's operations, lane by lane.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum PairKernel {
    /// Four contacts at a time, in AVX2 registers where the CPU has them (detected at run time),
    /// else as [`PairKernel::Portable`]; pair by pair for laws the batch does not cover
    /// (EPSD rolling, the tensile clamp).
    #[default]
    Auto,
    /// Four contacts at a time in plain arrays, on any CPU (where the law allows, as `Auto`).
    Portable,
    /// [`evaluate`] pair by pair.
    Scalar,
}

/// The complete contact law of a model; the per-pair numbers live in [`PairParams`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ContactLaw {
    /// JKR contact lifecycle for pairs with surface energy > 0.
    pub jkr_lifecycle: JkrLifecycle,
    /// Friction load of cohesive contacts.
    pub friction_cap: FrictionCap,
    /// Tangential options.
    pub tangential: TangentialModel,
    /// Rolling resistance model.
    pub rolling: RollingModel,
    /// Clamp the total normal force so damping never pulls (LIGGGHTS `limitForce`); off by default.
    pub tensile_clamp: bool,
}

impl ContactLaw {
    /// Overlap (≤ 0) below which no cohesive contact of effective radius `r_eff` exists; 0 without
    /// cohesion. Used to size neighbour cut-offs.
    pub fn max_gap(&self, r_eff: f64, p: &PairParams) -> f64 {
        match p.normal {
            NormalModel::Jkr(j) => {
                -self.jkr_lifecycle.break_overlap_over_l()
                    * jkr::length_scale(r_eff, j.surface_energy, p.e_star)
            }
            NormalModel::Hertz => 0.0,
        }
    }

    /// Checks the combination of sub-models and their parameters (LAMMPS `GranularModel::init`):
    /// an EPSD rolling damping ratio must be finite and ≥ 0.
    pub fn validate(&self) -> DemResult<()> {
        if let RollingModel::Epsd { damping_ratio } = self.rolling {
            if !(damping_ratio >= 0.0 && damping_ratio.is_finite()) {
                return Err(DemError::InvalidParameter {
                    what: "contact law: EPSD rolling damping ratio".into(),
                    value: damping_ratio,
                    reason: "must be finite and ≥ 0".into(),
                });
            }
        }
        Ok(())
    }
}

/// The normal elastic sub-model of one material pair, chosen once at mixing
/// ([`PairParams::mix`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum NormalModel {
    /// Hertz, F = (4/3) E* √R* δ^{3/2}; no force across a gap (contact-model.md §1.2).
    Hertz,
    /// JKR with the pair's constants (contact-model.md §2); the contact's lifecycle is the law's
    /// [`JkrLifecycle`].
    Jkr(JkrConstants),
}

/// The normal elastic stage's result for one contact.
#[derive(Debug, Clone, Copy)]
struct NormalElastic {
    /// Elastic normal force, positive repulsive (N).
    force: f64,
    /// The load that caps friction and rolling when the model fixes it (JKR: the repulsive part or
    /// the pull-off-shifted force); `None`: the total normal force |F_n|, known after damping.
    friction_load: Option<f64>,
}

/// Normal elastic stage: Hertz, or JKR with its lifecycle and warm-started root. `None` when there is
/// no contact (the caller clears the history).
#[inline(always)]
fn normal_elastic(
    law: &ContactLaw,
    p: &PairParams,
    c: &ContactInput,
    radius: f64,
    h: &mut ContactHistory,
) -> Option<NormalElastic> {
    let (delta, r) = (c.overlap, c.r_eff);
    match &p.normal {
        NormalModel::Hertz => (delta > 0.0).then(|| NormalElastic {
            force: hertz::elastic_force(p.e_star, radius, delta),
            friction_load: None,
        }),
        NormalModel::Jkr(j) => {
            if !jkr_alive(law, j, delta, r, h.jkr_root) {
                return None;
            }
            // √a: Newton from last step's root, or the closed form for a new contact
            let warm = if h.jkr_root > 0.0 {
                jkr::contact_root_from(h.jkr_root, delta, r, j.sqrt_c)
            } else {
                None
            };
            let s = warm.unwrap_or_else(|| {
                jkr::contact_radius(delta, r, j.surface_energy, p.e_star).sqrt()
            });
            h.jkr_root = s;
            let (force, repulsive) = j.forces_on_root(s, delta, p.e_star);
            let load = match law.friction_cap {
                FrictionCap::Repulsive => repulsive,
                FrictionCap::PullOffShifted => {
                    (force + 6.0 * std::f64::consts::PI * j.surface_energy * r).abs()
                }
            };
            Some(NormalElastic {
                force,
                friction_load: Some(load),
            })
        }
    }
}

/// Whether a JKR pair at overlap `delta` holds a contact this step under the law's lifecycle
/// (`jkr_root` > 0: it held one last step).
#[inline(always)]
fn jkr_alive(law: &ContactLaw, j: &JkrConstants, delta: f64, r: f64, jkr_root: f64) -> bool {
    if delta > 0.0 {
        return true;
    }
    let k = law.jkr_lifecycle.break_overlap_over_l();
    if law.jkr_lifecycle.is_hysteretic() {
        jkr_root > 0.0 && jkr::within_reach(delta, r, j.l3_per_radius, k, false)
    } else {
        jkr::within_reach(delta, r, j.l3_per_radius, k, true)
    }
}

/// Whether [`evaluate`] finds a contact (the same test it makes first): Hertz while the pair
/// overlaps, JKR by its lifecycle.
#[inline(always)]
pub(crate) fn holds_contact(
    law: &ContactLaw,
    p: &PairParams,
    delta: f64,
    r: f64,
    jkr_root: f64,
) -> bool {
    match &p.normal {
        NormalModel::Hertz => delta > 0.0,
        NormalModel::Jkr(j) => jkr_alive(law, j, delta, r, jkr_root),
    }
}

/// Persistent state of one contact, carried from step to step and across neighbour rebuilds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ContactHistory {
    /// Tangential spring displacement ξ (m), global frame.
    pub spring: DVec3,
    /// EPSD rolling spring torque M_k (N·m), global frame.
    pub rolling: DVec3,
    /// Hertz contact radius √(R*δ) at the last evaluation (m), 0 when not touching.
    pub radius: f64,
    /// √a of the JKR contact radius at the last evaluation (m^½); > 0 while a cohesive contact
    /// exists. It is the hysteretic lifecycles' memory (formed and not yet broken) and the start
    /// of the next step's root solve.
    pub jkr_root: f64,
}

impl ContactHistory {
    /// True when the history carries nothing (a fresh contact).
    pub fn is_empty(&self) -> bool {
        *self == ContactHistory::default()
    }
}

/// Geometry and kinematics of one contact, as seen by the law.
#[derive(Debug, Clone, Copy)]
pub struct ContactInput {
    /// Unit normal pointing from j (or the wall) to i.
    pub normal: DVec3,
    /// Overlap δ (m), negative across a gap.
    pub overlap: f64,
    /// Effective radius R*.
    pub r_eff: f64,
    /// Effective mass m*.
    pub m_eff: f64,
    /// Lever arm of i, ℓ_i = R_i − δ/2.
    pub lever_i: f64,
    /// Lever arm of j (0 for a wall).
    pub lever_j: f64,
    /// Relative velocity of i with respect to j at the contact point.
    pub v_rel: DVec3,
    /// ω_i − ω_j.
    pub omega_rel: DVec3,
    /// 1/I_i + 1/I_j.
    pub inv_inertia_sum: f64,
    /// Time-step length.
    pub dt: f64,
    /// Step length for history increments (equals `dt`; 0 during the setup force evaluation).
    pub history_dt: f64,
}

/// What a contact does this step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactOutput {
    /// Force on i (N); j gets −force.
    pub force: DVec3,
    /// Torque on i (N·m), excluding the Standard rolling torque.
    pub torque_i: DVec3,
    /// Torque on j (N·m), excluding the Standard rolling torque.
    pub torque_j: DVec3,
    /// Standard rolling torque limit μ_r F_crit ℓ_i on i (N·m).
    pub rolling_limit_i: f64,
    /// Standard rolling torque limit μ_r F_crit ℓ_j on j (N·m).
    pub rolling_limit_j: f64,
    /// Normal force magnitude (signed, positive repulsive) (N).
    pub normal_force: f64,
}

/// Evaluates one contact for one step, updating its history. Returns `None` when there is no contact
/// (the history is then cleared).
#[inline(always)]
pub fn evaluate(
    law: &ContactLaw,
    p: &PairParams,
    c: &ContactInput,
    h: &mut ContactHistory,
) -> Option<ContactOutput> {
    let n = c.normal;
    let delta = c.overlap;
    let r = c.r_eff;
    // 1. Normal elastic force, contact radius and lifecycle.
    let radius = hertz::contact_radius(r, delta);
    let Some(elastic) = normal_elastic(law, p, c, radius, h) else {
        *h = ContactHistory::default();
        return None;
    };
    let f_elastic = elastic.force;

    // 2. Normal damping (EDEM form; S_n = 0 across a JKR gap).
    let v_n = c.v_rel.dot(n);
    // η = c √(S m*) with S_n = 2E*a, S_t = 8G*a: one square root √(a m*) serves both dashpots
    let root_am = (radius * c.m_eff).sqrt();
    let eta_n = p.normal_damping_per_root * root_am;
    let mut f_n = f_elastic - eta_n * v_n;
    if law.tensile_clamp {
        f_n = f_n.max(f_elastic.min(0.0));
    }
    // 3. Friction load, computed once for the Coulomb cap and the rolling limit.
    let load = elastic.friction_load.unwrap_or(f_n.abs());

    // 4. Tangential spring (only while physically touching).
    let mut out = ContactOutput {
        normal_force: f_n,
        ..Default::default()
    };
    let mut f_t = DVec3::ZERO;
    if radius > 0.0 {
        if law.tangential.rescale_on_unloading && radius < h.radius && h.radius > 0.0 {
            h.spring *= radius / h.radius;
        }
        let s_t = hertz::tangential_stiffness(p.g_star, radius);
        let v_t = c.v_rel - v_n * n;
        let t = tangential::TangentialInput {
            normal: n,
            v_t,
            stiffness: s_t,
            damping: p.tangential_damping_per_root * root_am,
            limit: p.friction * load,
            dt: c.history_dt,
            slip: law.tangential.slip_spring,
        };
        f_t = tangential::mindlin(&mut h.spring, &t);
    } else {
        h.spring = DVec3::ZERO;
    }
    h.radius = radius;
    let arm = n.cross(f_t);
    out.force = f_n * n + f_t;
    out.torque_i = -c.lever_i * arm;
    out.torque_j = -c.lever_j * arm;

    // 5. Rolling resistance.
    let mu_r = p.rolling_friction;
    if mu_r > 0.0 {
        match law.rolling {
            RollingModel::Standard | RollingModel::StandardNoLimiter => {
                out.rolling_limit_i = mu_r * load * c.lever_i;
                out.rolling_limit_j = mu_r * load * c.lever_j;
            }
            RollingModel::RelativeSpin | RollingModel::Epsd { .. } => {
                let k_n = if delta > 0.0 {
                    hertz::elastic_force(p.e_star, radius, delta) / delta
                } else {
                    0.0
                };
                let ri = rolling::PairRollingInput {
                    normal: n,
                    omega_rel: c.omega_rel,
                    load,
                    r_eff: r,
                    mu: mu_r,
                    k_n,
                    inv_inertia_sum: c.inv_inertia_sum,
                    dt: c.history_dt,
                    dt_cap: c.dt,
                };
                let tau = match law.rolling {
                    RollingModel::Epsd { damping_ratio } => {
                        rolling::epsd_torque(&mut h.rolling, &ri, damping_ratio)
                    }
                    _ => rolling::relative_spin_torque(&ri),
                };
                out.torque_i += tau;
                out.torque_j -= tau;
            }
        }
    }
    Some(out)
}
