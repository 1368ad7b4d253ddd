//! The three-gear planetary train and the arm (spec `mechanism.md` §1.6, §2).
//!
//! In the carrier frame (Willis) the fixed sun turns by −φ; its contact parameter on ray OC is
//! θ1 = θ1_0 + φ, r1 = r(θ1), and the intermediate turns relative to the carrier at
//! i12 = r1/(A − r1) = dα2/dφ. The intermediate's own pitch curve R2 is what the sun contact traces on
//! it: at body parameter t = ∠CO − α2(φ′) its radius is A − r1(θ1_0 + φ′). Its contact with the planet
//! lies on ray CB, at parameter θ2p = ∠CO − α2(φ) + ∠(CO→CB); r2p = R2(θ2p), i23 = r2p/(A − r2p),
//! i13 = i12 i23, and the arm's absolute angle is Φ = Φ0 + φ − ∫₀^φ i13 dφ′.
//!
//! α2 and ∫ i13 are tabulated once on a uniform grid of φ by 5-point Gauss–Legendre per interval and
//! read back by cubic Hermite interpolation with the exact slopes (i12, i13), so both are C¹ and
//! accurate to about 1e-11 rad; R2 is evaluated by inverting α2 with Newton's method. Derivatives are
//! closed-form: di12/dφ = A r1′/(A − r1)², dr2p/dφ = −i12 R2′(θ2p) with R2′ = r1′/i12 at the inverse
//! point, di23/dφ = A/(A − r2p)² dr2p/dφ.

use crate::error::{bad, MechResult};
use crate::pitch::{closure_center_distance, closure_residual, gauss_legendre, PitchCurve};
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// The train's parameters (SI, angles in rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrainParams {
    /// The pitch curve shared by sun, intermediate and planet.
    pub curve: PitchCurve,
    /// Angle O-C-B at the intermediate centre β (rad).
    pub center_angle: f64,
    /// +1: C lies counter-clockwise of OB; −1: clockwise.
    pub c_side: f64,
    /// Sun pitch-curve angle on ray OC at φ = 0, θ1_0 (rad).
    pub sun_phase: f64,
    /// Planet centre B to claw tip P, L (m).
    pub arm_length: f64,
    /// Absolute arm angle at φ = 0, Φ0 (rad).
    pub arm_install_angle: f64,
    /// Absolute angle of OB at φ = 0 (rad).
    pub carrier_offset: f64,
    /// Centre distance OC = CB; `None` = the closure value (2a for n = 1).
    pub center_distance: Option<f64>,
}

impl TrainParams {
    /// The spec's estimated parameter set (§2.4), in SI.
    pub fn reference() -> Self {
        TrainParams {
            curve: PitchCurve {
                a: 0.029,
                k: 0.16,
                m: 1.44,
                n: 1,
            },
            center_angle: 142f64.to_radians(),
            c_side: 1.0,
            sun_phase: 9.5f64.to_radians(),
            arm_length: 318.0 * 1e-3, // L = 318 mm
            arm_install_angle: (-121f64).to_radians(),
            carrier_offset: 0.0,
            center_distance: None,
        }
    }
}

/// Everything about the train at one carrier angle (rad, m, per radian of carrier angle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrainState {
    /// Carrier angle φ (rad).
    pub carrier: f64,
    /// Intermediate angle relative to the carrier α2 (rad, CCW).
    pub intermediate_rel: f64,
    /// Planet (arm) angle relative to the carrier, −∫ i13 (rad).
    pub planet_rel: f64,
    /// Absolute arm angle Φ (rad).
    pub arm: f64,
    /// i12 = dα2/dφ.
    pub i12: f64,
    /// i23.
    pub i23: f64,
    /// i13 = i12 i23.
    pub i13: f64,
    /// di12/dφ.
    pub di12: f64,
    /// di13/dφ.
    pub di13: f64,
    /// Sun radius at the sun–intermediate pitch point r1 (m).
    pub r1: f64,
    /// Intermediate radius at the intermediate–planet pitch point r2p (m).
    pub r2p: f64,
    /// Centres: O is the origin; C and B (m), mechanism plane.
    pub c: [f64; 2],
    /// Planet centre B (m).
    pub b: [f64; 2],
    /// Claw tip P (m).
    pub tip: [f64; 2],
    /// dP/dφ (m/rad).
    pub tip_d: [f64; 2],
    /// d²P/dφ² (m/rad²).
    pub tip_dd: [f64; 2],
}

/// The three-gear planetary train with its tables.
#[derive(Debug, Clone)]
pub struct GearTrain {
    /// Its parameters.
    pub params: TrainParams,
    /// Centre distance A = OC = CB (m).
    pub center_distance: f64,
    /// Carrier radius R_B = OB = 2A sin(β/2) (m).
    pub carrier_radius: f64,
    gc: f64,
    ang_co: f64,
    dgam: f64,
    h: f64,
    alpha2: Vec<f64>,
    f13: Vec<f64>,
}

const GRID: usize = 3600;

fn e(x: f64) -> [f64; 2] {
    [x.cos(), x.sin()]
}
fn ep(x: f64) -> [f64; 2] {
    [-x.sin(), x.cos()]
}

impl GearTrain {
    /// Builds and checks the train: closure (or the given centre distance, which must span the curves
    /// and close the mate), the angle β, the arm.
    pub fn new(params: TrainParams) -> MechResult<Self> {
        let c = PitchCurve::new(
            params.curve.a,
            params.curve.k,
            params.curve.m,
            params.curve.n,
        )?;
        let a_c = match params.center_distance {
            None => closure_center_distance(&c, 1.0)?,
            Some(a_c) => {
                let res = closure_residual(&c, a_c, 1.0)?;
                if res.abs() > 1e-6 {
                    return Err(bad(
                        "center distance",
                        a_c,
                        &format!(
                            "does not close the mate: it turns {:+.4}° too far per revolution \
                             (the closing distance is {:.6} m)",
                            res.to_degrees(),
                            closure_center_distance(&c, 1.0)?
                        ),
                    ));
                }
                a_c
            }
        };
        let beta = params.center_angle;
        if !(beta > 0.0 && beta <= PI) {
            return Err(bad(
                "center_angle_deg",
                beta.to_degrees(),
                "must lie in (0°, 180°]",
            ));
        }
        if !(params.c_side == 1.0 || params.c_side == -1.0) {
            return Err(bad("c_side", params.c_side, "must be +1 or −1"));
        }
        if !(params.arm_length > 0.0 && params.arm_length.is_finite()) {
            return Err(bad("arm length", params.arm_length, "must be positive (m)"));
        }
        let rb = 2.0 * a_c * (beta / 2.0).sin();
        let gc = params.c_side * (PI - beta) / 2.0;
        let cc = [a_c * gc.cos(), a_c * gc.sin()];
        let ang_co = (-cc[1]).atan2(-cc[0]);
        let ang_cb = (0.0 - cc[1]).atan2(rb - cc[0]);
        let mut t = GearTrain {
            params: TrainParams {
                curve: c,
                center_distance: Some(a_c),
                ..params
            },
            center_distance: a_c,
            carrier_radius: rb,
            gc,
            ang_co,
            dgam: ang_cb - ang_co,
            h: TAU / GRID as f64,
            alpha2: Vec::new(),
            f13: Vec::new(),
        };
        t.alpha2 = t.tabulate(|s, phi| s.i12(phi));
        t.f13 = t.tabulate(|s, phi| s.ratios(phi).2);
        Ok(t)
    }

    fn tabulate(&self, f: impl Fn(&Self, f64) -> f64) -> Vec<f64> {
        let mut v = Vec::with_capacity(GRID + 1);
        v.push(0.0);
        let mut acc = 0.0;
        for i in 0..GRID {
            let (lo, hi) = (i as f64 * self.h, (i + 1) as f64 * self.h);
            acc += gauss_legendre(lo, hi, 2, &|x| f(self, x));
            v.push(acc);
        }
        v
    }

    /// Cubic Hermite read of a table with slope `slope` (periodic, growing by its end value per turn).
    fn hermite(&self, table: &[f64], phi: f64, slope: impl Fn(f64) -> f64) -> f64 {
        let turns = (phi / TAU).floor();
        let x = phi - turns * TAU;
        let total = table[GRID];
        let i = ((x / self.h) as usize).min(GRID - 1);
        let (x0, x1) = (i as f64 * self.h, (i + 1) as f64 * self.h);
        let s = (x - x0) / self.h;
        let (y0, y1) = (table[i], table[i + 1]);
        let (m0, m1) = (slope(x0) * self.h, slope(x1) * self.h);
        let (s2, s3) = (s * s, s * s * s);
        let y = (2.0 * s3 - 3.0 * s2 + 1.0) * y0
            + (s3 - 2.0 * s2 + s) * m0
            + (-2.0 * s3 + 3.0 * s2) * y1
            + (s3 - s2) * m1;
        y + turns * total
    }

    fn i12(&self, phi: f64) -> f64 {
        let r1 = self.params.curve.radius(self.params.sun_phase + phi);
        r1 / (self.center_distance - r1)
    }

    /// α2(φ), the intermediate's rotation relative to the carrier.
    pub fn intermediate_rel(&self, phi: f64) -> f64 {
        self.hermite(&self.alpha2, phi, |x| self.i12(x))
    }

    /// The planet's (arm's) rotation relative to the carrier, −∫₀^φ i13 (rad), unwrapped over turns.
    pub fn planet_rel(&self, phi: f64) -> f64 {
        -self.hermite(&self.f13, phi, |x| self.ratios(x).2)
    }

    /// The intermediate's pitch radius R2 and dR2/dt at its own body parameter t.
    pub fn intermediate_radius(&self, t: f64) -> (f64, f64) {
        // solve ∠CO − α2(φ′) ≡ t (mod 2π) for φ′ ∈ [0, 2π)
        let target = (self.ang_co - t).rem_euclid(TAU);
        let k = self.alpha2.partition_point(|&v| v <= target).clamp(1, GRID);
        let mut x = (k - 1) as f64 * self.h
            + self.h * (target - self.alpha2[k - 1]) / (self.alpha2[k] - self.alpha2[k - 1]);
        for _ in 0..6 {
            let g = self.intermediate_rel(x) - target;
            x -= g / self.i12(x);
        }
        let c = &self.params.curve;
        let th = self.params.sun_phase + x;
        let r1 = c.radius(th);
        (
            self.center_distance - r1,
            c.radius_derivative(th) / self.i12(x),
        )
    }

    /// (i12, i23, i13, r1, r2p, dR2/dt at the planet contact) at carrier angle φ.
    fn ratios(&self, phi: f64) -> (f64, f64, f64, f64, f64, f64) {
        let a_c = self.center_distance;
        let r1 = self.params.curve.radius(self.params.sun_phase + phi);
        let i12 = r1 / (a_c - r1);
        let th2p = self.ang_co - self.intermediate_rel(phi) + self.dgam;
        let (r2p, dr2) = self.intermediate_radius(th2p);
        let i23 = r2p / (a_c - r2p);
        (i12, i23, i12 * i23, r1, r2p, dr2)
    }

    /// i13(φ): the planet's speed relative to the carrier over the carrier speed (magnitude).
    pub fn i13(&self, phi: f64) -> f64 {
        self.ratios(phi).2
    }

    /// The planet's turn relative to the carrier per carrier revolution, ∫₀^{2π} i13 (2π when closed).
    pub fn planet_turn_per_revolution(&self) -> f64 {
        self.f13[GRID]
    }

    /// The train and the arm at carrier angle φ (rad).
    pub fn state(&self, phi: f64) -> TrainState {
        let p = &self.params;
        let a_c = self.center_distance;
        let (i12, i23, i13, r1, r2p, dr2) = self.ratios(phi);
        let dr1 = p.curve.radius_derivative(p.sun_phase + phi);
        let di12 = a_c * dr1 / ((a_c - r1) * (a_c - r1));
        let dr2p = -i12 * dr2;
        let di23 = a_c / ((a_c - r2p) * (a_c - r2p)) * dr2p;
        let di13 = di12 * i23 + i12 * di23;
        let f = self.hermite(&self.f13, phi, |x| self.ratios(x).2);
        let arm = p.arm_install_angle + phi - f;
        let psi_b = phi + p.carrier_offset;
        let rb = self.carrier_radius;
        let l = p.arm_length;
        let (eb, epb, ea, epa) = (e(psi_b), ep(psi_b), e(arm), ep(arm));
        let b = [rb * eb[0], rb * eb[1]];
        let c = e(psi_b + self.gc).map(|x| a_c * x);
        let tip = [b[0] + l * ea[0], b[1] + l * ea[1]];
        let w = 1.0 - i13;
        let tip_d = [rb * epb[0] + l * w * epa[0], rb * epb[1] + l * w * epa[1]];
        let tip_dd = [
            -rb * eb[0] - l * w * w * ea[0] - l * di13 * epa[0],
            -rb * eb[1] - l * w * w * ea[1] - l * di13 * epa[1],
        ];
        TrainState {
            carrier: phi,
            intermediate_rel: self.intermediate_rel(phi),
            planet_rel: -f,
            arm,
            i12,
            i23,
            i13,
            di12,
            di13,
            r1,
            r2p,
            c,
            b,
            tip,
            tip_d,
            tip_dd,
        }
    }
}

/// The working-cycle angles of the reference study (carrier angle, degrees).
pub mod cycle {
    /// Seedling pick-up (cam rise, claws close).
    pub const PICK_UP_DEG: (f64, f64) = (35.0, 108.0);
    /// Tip in the soil.
    pub const SOIL_DEG: (f64, f64) = (216.0, 339.0);
    /// Release (follower drops, claws open).
    pub const RELEASE_DEG: (f64, f64) = (306.0, 309.0);
}
