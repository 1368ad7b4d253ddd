//! Passive resistance of a vertical face on a rotational log-spiral failure (the mechanism of
//! Soubra & Macuh 2002, after Terzaghi 1943 and Caquot & Kérisel 1948), beside the planar wedge of
//! [`crate::tine`]: a plane failure overestimates passive resistance once the interface angle δ
//! exceeds about φ/3, and the curved one is the classical remedy (docs/validation.md).
//!
//! The face AB is vertical (A at the surface, B at depth d), the surface horizontal. A rigid block
//! ABC turns about a pole O with the face's side of it rising; its lower boundary BC is the log
//! spiral r(θ) = r_B exp((θ − θ_B) tan φ) from B to the surface at C, widening in the sense of the
//! rotation, so that the velocity crosses it at φ, away from the soil at rest (the associated flow
//! of a Mohr–Coulomb soil). The rate of work of the face's thrust P (inclined at δ below the
//! normal: the soil rises against the face) equals the work against gravity plus the dissipation of
//! the cohesion c on BC and of the adhesion c_a on AB, which is moment equilibrium about O:
//!
//! - P_γ m(2d/3) = γ A (x_G − x_O), with m(z) = cos δ (y_O + z) + sin δ x_O the arm about O of a
//!   unit thrust at depth z, A and x_G the block's area and centroid;
//! - P_c m(d/2) = c ∫ r² dθ = c r_B² (e^{2Δ tan φ} − 1) / (2 tan φ) over the sweep Δ of BC;
//! - P_ca m(d/2) = c_a d (−x_O) (the face's soil rises at the speed −x_O ω).
//!
//! The weight's thrust acts at two thirds of the depth and the cohesive ones at half (the
//! distributions of the Rankine state): K_γ = 2 P_γ/(γ d²), K_c = P_c/(c d), K_ca = P_ca/(c_a d) of
//! one block, and in the factors of [`crate::tine`]: N_γ = K_γ/2, N_c = K_c, N_ca = K_ca. The block
//! is the one whose whole static thrust ½γd²K_γ + c d K_c + c_a d K_ca is least (as the wedge's β
//! minimises its static force). The pole at infinity is the planar wedge ([`crate::tine::wedge_2d`]),
//! kept among the trials, so the result never exceeds it; with δ = 0 it is Rankine's. The narrow tine widens the centre as McKyes & Ali (1977) do, with the spiral's own
//! rupture distance r = AC: N_γ × (1 + 2r/3w), N_c × (1 + r/w). No inertia: the static part.

use crate::tine::{Factors, Tine, TineError, TineForces};
use crate::Soil;

/// Segments of the spiral in each trial's area and centroid.
const SEGMENTS: usize = 240;

/// One trial block: its pole and what the balance needs.
#[derive(Debug, Clone, Copy)]
struct Block {
    /// Pole O (m).
    pole: (f64, f64),
    /// Area A (m² per metre of width) and centroid's x (m).
    area: f64,
    x_centroid: f64,
    /// ∫ r² dθ over BC (m²).
    r2_integral: f64,
    /// Where BC meets the surface, AC (m).
    rupture_distance: f64,
}

/// The block with B's polar angle `theta_b` (rad) and radius `r_b` (m) about its pole, or `None`
/// where it is not admissible (the face's soil must rise, BC reach the surface within half a turn
/// and stay ahead of the face).
fn block(d: f64, tan_phi: f64, theta_b: f64, r_b: f64) -> Option<Block> {
    let (ox, oy) = (-r_b * theta_b.cos(), -d - r_b * theta_b.sin());
    if ox > 1e-12 * d {
        return None;
    }
    let point = |t: f64| {
        let r = r_b * (t * tan_phi).exp();
        (ox + r * (theta_b + t).cos(), oy + r * (theta_b + t).sin())
    };
    // the sweep Δ to the surface: march, then bisect
    let step = std::f64::consts::PI / 720.0;
    let mut lo = 0.0;
    let mut hi = None;
    while lo < std::f64::consts::PI {
        if point(lo + step).1 >= 0.0 {
            hi = Some(lo + step);
            break;
        }
        lo += step;
    }
    let mut hi = hi?;
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if point(mid).1 >= 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let sweep = hi;
    // the polygon A, B, the spiral, C, back along the surface to A: its shoelace sums edge by edge
    // (A is the origin, so the closing edge C → A and the first A → B add nothing)
    let (mut a2, mut cx6) = (0.0, 0.0);
    let mut prev = (0.0, -d);
    for k in 0..=SEGMENTS {
        let (x, y) = point(sweep * k as f64 / SEGMENTS as f64);
        if x < -1e-9 * d {
            return None;
        }
        let next = (x, y.min(0.0));
        let cross = prev.0 * next.1 - next.0 * prev.1;
        a2 += cross;
        cx6 += (prev.0 + next.0) * cross;
        prev = next;
    }
    if a2 <= 0.0 {
        return None;
    }
    let r2_integral = if tan_phi > 1e-12 {
        r_b * r_b * (2.0 * sweep * tan_phi).exp_m1() / (2.0 * tan_phi)
    } else {
        r_b * r_b * sweep
    };
    Some(Block {
        pole: (ox, oy),
        area: 0.5 * a2,
        x_centroid: cx6 / (3.0 * a2),
        r2_integral,
        rupture_distance: prev.0,
    })
}

/// The three thrust coefficients of one block (`None` where a thrust would not push it).
fn coefficients(b: &Block, d: f64, delta: f64) -> Option<[f64; 3]> {
    let (ox, oy) = b.pole;
    let arm = |z: f64| delta.cos() * (oy + z) + delta.sin() * ox;
    let (m_g, m_c) = (arm(2.0 * d / 3.0), arm(0.5 * d));
    if m_g <= 0.0 || m_c <= 0.0 {
        return None;
    }
    let k_g = 2.0 * b.area * (b.x_centroid - ox) / (d * d * m_g);
    let k_c = b.r2_integral / (d * m_c);
    let k_ca = -ox / m_c;
    (k_g > 0.0).then_some([k_g, k_c, k_ca])
}

/// Coulomb's passive coefficient of a vertical face on a horizontal surface (the plane, the pole at
/// infinity), for the weight.
pub fn coulomb_k_gamma(phi_deg: f64, delta_deg: f64) -> f64 {
    let (p, dl) = (phi_deg.to_radians(), delta_deg.to_radians());
    let root = ((p + dl).sin() * p.sin() / dl.cos()).sqrt();
    p.cos().powi(2) / (dl.cos() * (1.0 - root).powi(2))
}

/// The coefficients K_γ, K_c, K_ca of the block that makes the thrust `weights · K` least, and its
/// rupture distance (in depths): a scan of B's polar angle (1°) and radius (0.05 to 300 depths),
/// then a compass search about the best. Rotations alone; the plane is compared by the caller.
fn least(phi: f64, delta: f64, weights: [f64; 3]) -> ([f64; 3], f64) {
    let d = 1.0;
    let tan_phi = phi.tan();
    let eval = |tb: f64, lr: f64| {
        block(d, tan_phi, tb, f64::exp(lr)).and_then(|b| {
            coefficients(&b, d, delta).map(|k| {
                let p = weights[0] * k[0] + weights[1] * k[1] + weights[2] * k[2];
                (p, k, b.rupture_distance)
            })
        })
    };
    let mut best = (f64::INFINITY, [f64::NAN; 3], f64::NAN, 0.0, 0.0);
    let half = std::f64::consts::FRAC_PI_2;
    for i in 0..180 {
        let tb = -half + (i as f64 + 0.5) * half / 90.0;
        for j in 0..=64 {
            let lr = (0.05f64).ln() + j as f64 * (6000f64).ln() / 64.0;
            if let Some((p, k, r)) = eval(tb, lr) {
                if p < best.0 {
                    best = (p, k, r, tb, lr);
                }
            }
        }
    }
    let (mut p, mut k, mut r, mut tb, mut lr) = best;
    let (mut s_t, mut s_r) = (0.5f64.to_radians(), 0.05);
    while p.is_finite() && s_t > 1e-7 {
        let mut moved = false;
        for (dt, dr) in [(s_t, 0.0), (-s_t, 0.0), (0.0, s_r), (0.0, -s_r)] {
            if let Some((pp, kk, rr)) = eval(tb + dt, lr + dr) {
                if pp < p {
                    (p, k, r, tb, lr) = (pp, kk, rr, tb + dt, lr + dr);
                    moved = true;
                }
            }
        }
        if !moved {
            s_t *= 0.5;
            s_r *= 0.5;
        }
    }
    (k, r)
}

fn forces(t: &Tine, s: &Soil, g: f64, narrow: bool) -> Result<TineForces, TineError> {
    if t.rake_deg != 90.0 {
        return Err(TineError::Input {
            what: "rake_deg",
            value: t.rake_deg,
            expected: "90 (the log-spiral model is a vertical face's)",
        });
    }
    // the pole at infinity, the planar wedge (its errors name any input out of range)
    let plane = crate::tine::wedge_2d(t, s, 0.0, g)?;
    let (phi, delta) = (
        s.friction_angle_deg.to_radians(),
        s.interface_angle_deg.to_radians(),
    );
    let (w, d) = (t.width_m, t.depth_m);
    let gamma = s.bulk_density_kg_m3 * g;
    let weights = [0.5 * gamma * d * d, s.cohesion_pa * d, s.adhesion_pa * d];
    let (k, r) = least(phi, delta, weights);
    let thrust = |k: [f64; 3]| weights[0] * k[0] + weights[1] * k[1] + weights[2] * k[2];
    let pf = plane.factors;
    let k_plane = [2.0 * pf.n_gamma, pf.n_c, pf.n_ca];
    // the plane where it carries less (or no rotation is admissible)
    let rotation_wins = thrust(k) <= thrust(k_plane);
    let (k, r) = if !rotation_wins {
        (k_plane, plane.rupture_distance_m / d)
    } else {
        (k, r)
    };
    let (side_g, side_c) = if narrow {
        (1.0 + 2.0 / 3.0 * r * d / w, 1.0 + r * d / w)
    } else {
        (1.0, 1.0)
    };
    let f = Factors {
        n_gamma: 0.5 * k[0] * side_g,
        n_c: k[1] * side_c,
        n_q: f64::NAN,
        n_ca: k[2],
        n_a: 0.0,
    };
    let p =
        w * (gamma * d * d * f.n_gamma + s.cohesion_pa * d * f.n_c + s.adhesion_pa * d * f.n_ca);
    let h = p * delta.cos();
    Ok(TineForces {
        draft_n: h,
        lift_n: p * delta.sin() + s.adhesion_pa * w * d,
        static_draft_n: h,
        speed2_coefficient: 0.0,
        rupture_angle_deg: f64::NAN,
        rupture_distance_m: r * d,
        factors: f,
    })
}

/// The plane-strain passive force on a vertical face (per the tine's width), on the log spiral:
/// static, no inertia (`speed2_coefficient` 0, `rupture_angle_deg` and `n_q` not defined).
pub fn passive_2d(t: &Tine, s: &Soil, gravity_m_s2: f64) -> Result<TineForces, TineError> {
    forces(t, s, gravity_m_s2, false)
}

/// A narrow vertical tine: the log-spiral centre widened by McKyes & Ali's crescents on the
/// spiral's rupture distance; static, as [`passive_2d`].
pub fn narrow_tine(t: &Tine, s: &Soil, gravity_m_s2: f64) -> Result<TineForces, TineError> {
    forces(t, s, gravity_m_s2, true)
}

#[cfg(test)]
mod tests;
