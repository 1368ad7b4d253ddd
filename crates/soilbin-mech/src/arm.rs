//! The transplanting arm as a triangle mesh, and mass properties of closed meshes.
//!
//! Arm frame: origin at the planet centre B, x along B → claw tip P, y in the mechanism plane, z along
//! the carrier axis. The parametric arm is a square housing tube from B to the claws' root and two claws
//! closing to a pointed "duckbill" tip at x = L: a box from x = 0 to L − claw_length joined to a pyramid
//! whose apex is the tip. The mesh is closed and oriented outwards, so it has a volume and inertia.

use crate::error::{bad, MechResult};
use glam::{DMat3, DVec3};

/// A parametric arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParametricArm {
    /// B → tip distance L (m).
    pub length: f64,
    /// Housing width, in the plane and across it (m).
    pub width: f64,
    /// Length of the claws from their root to the tip (m).
    pub claw_length: f64,
}

impl ParametricArm {
    /// Checks the dimensions: all positive, claws shorter than the arm.
    pub fn new(length: f64, width: f64, claw_length: f64) -> MechResult<Self> {
        for (what, v) in [
            ("arm length", length),
            ("arm width", width),
            ("claw length", claw_length),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(bad(what, v, "must be positive (m)"));
            }
        }
        if claw_length >= length {
            return Err(bad(
                "claw length",
                claw_length,
                "must be shorter than the arm (B to tip)",
            ));
        }
        Ok(ParametricArm {
            length,
            width,
            claw_length,
        })
    }

    /// The closed, outward-oriented triangle mesh in the arm frame (m).
    pub fn triangles(&self) -> Vec<[DVec3; 3]> {
        let h = 0.5 * self.width;
        let x1 = self.length - self.claw_length;
        let tip = DVec3::new(self.length, 0.0, 0.0);
        // corners of a square cross-section at x, counter-clockwise seen from +x
        let ring = |x: f64| {
            [
                DVec3::new(x, -h, -h),
                DVec3::new(x, h, -h),
                DVec3::new(x, h, h),
                DVec3::new(x, -h, h),
            ]
        };
        let (a, b) = (ring(0.0), ring(x1));
        let mut t = Vec::new();
        // back cap at x = 0 (normal −x): reverse order
        t.push([a[0], a[2], a[1]]);
        t.push([a[0], a[3], a[2]]);
        // housing sides
        for k in 0..4 {
            let n = (k + 1) % 4;
            t.push([a[k], a[n], b[n]]);
            t.push([a[k], b[n], b[k]]);
        }
        // claws: the pyramid to the tip
        for k in 0..4 {
            let n = (k + 1) % 4;
            t.push([b[k], b[n], tip]);
        }
        t
    }

    /// Volume of the solid (m³): the box plus the pyramid.
    pub fn volume(&self) -> f64 {
        let w2 = self.width * self.width;
        w2 * (self.length - self.claw_length) + w2 * self.claw_length / 3.0
    }
}

/// Mass properties of a solid bounded by a closed, outward-oriented mesh of uniform density.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass (m), mesh frame.
    pub com: DVec3,
    /// Inertia tensor about the centre of mass (kg·m²), mesh frame.
    pub inertia: DMat3,
}

/// Mass, centre of mass and inertia of the solid a closed mesh bounds, by signed tetrahedra from the
/// origin (divergence theorem; Tonon 2004, "Explicit exact formulas for the 3-D tetrahedron inertia
/// tensor"). Errors when the mesh encloses no positive volume (open, inside out).
pub fn mass_properties(triangles: &[[DVec3; 3]], density: f64) -> MechResult<MassProperties> {
    if !(density > 0.0 && density.is_finite()) {
        return Err(bad("density", density, "must be positive (kg/m³)"));
    }
    let mut vol = 0.0;
    let mut first = DVec3::ZERO;
    // second moments Σ ∫ x_i x_j dV about the origin
    let mut s = [[0.0f64; 3]; 3];
    for t in triangles {
        let [a, b, c] = *t;
        let v = a.dot(b.cross(c)) / 6.0; // signed volume of (0, a, b, c)
        vol += v;
        first += v * (a + b + c) / 4.0;
        for i in 0..3 {
            for j in 0..3 {
                // ∫ x_i x_j over the tetrahedron (0, a, b, c) = V/20 (Σ_k p_k,i p_k,j + (Σ p_i)(Σ p_j))
                let pi = [a[i], b[i], c[i]];
                let pj = [a[j], b[j], c[j]];
                let mut sum = 0.0;
                for k in 0..3 {
                    sum += pi[k] * pj[k];
                }
                let (si, sj) = (pi.iter().sum::<f64>(), pj.iter().sum::<f64>());
                s[i][j] += v / 20.0 * (sum + si * sj);
            }
        }
    }
    if vol.is_nan() || vol <= 0.0 {
        return Err(bad(
            "mesh volume",
            vol,
            "the mesh must be closed and oriented outwards to have a mass",
        ));
    }
    let com = first / vol;
    let mass = density * vol;
    let mut inertia = DMat3::ZERO;
    for i in 0..3 {
        for j in 0..3 {
            // about the origin: I_ij = ρ(δ_ij tr(S) − S_ij), then shift to the centre of mass
            let tr = s[0][0] + s[1][1] + s[2][2];
            let about_o = density * (if i == j { tr } else { 0.0 } - s[i][j]);
            let shift = mass * (if i == j { com.length_squared() } else { 0.0 } - com[i] * com[j]);
            inertia.col_mut(j)[i] = about_o - shift;
        }
    }
    Ok(MassProperties { mass, com, inertia })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cuboid(l: DVec3, at: DVec3) -> Vec<[DVec3; 3]> {
        let c = |x: f64, y: f64, z: f64| at + DVec3::new(x * l.x, y * l.y, z * l.z);
        let q = |t: &mut Vec<[DVec3; 3]>, a, b, cc, d| {
            t.push([a, b, cc]);
            t.push([a, cc, d]);
        };
        let mut t = vec![];
        q(
            &mut t,
            c(0., 0., 0.),
            c(0., 1., 0.),
            c(1., 1., 0.),
            c(1., 0., 0.),
        ); // z = 0, −z
        q(
            &mut t,
            c(0., 0., 1.),
            c(1., 0., 1.),
            c(1., 1., 1.),
            c(0., 1., 1.),
        ); // z = 1, +z
        q(
            &mut t,
            c(0., 0., 0.),
            c(1., 0., 0.),
            c(1., 0., 1.),
            c(0., 0., 1.),
        ); // y = 0, −y
        q(
            &mut t,
            c(0., 1., 0.),
            c(0., 1., 1.),
            c(1., 1., 1.),
            c(1., 1., 0.),
        ); // y = 1, +y
        q(
            &mut t,
            c(0., 0., 0.),
            c(0., 0., 1.),
            c(0., 1., 1.),
            c(0., 1., 0.),
        ); // x = 0, −x
        q(
            &mut t,
            c(1., 0., 0.),
            c(1., 1., 0.),
            c(1., 1., 1.),
            c(1., 0., 1.),
        ); // x = 1, +x
        t
    }

    #[test]
    fn cuboid_mass_properties_match_closed_forms() {
        let l = DVec3::new(0.3, 0.02, 0.05);
        let at = DVec3::new(0.1, -0.2, 0.05);
        let mp = mass_properties(&cuboid(l, at), 2700.0).unwrap();
        let m = 2700.0 * l.x * l.y * l.z;
        assert!((mp.mass - m).abs() < 1e-12 * m);
        assert!((mp.com - (at + 0.5 * l)).length() < 1e-14);
        let ixx = m / 12.0 * (l.y * l.y + l.z * l.z);
        let izz = m / 12.0 * (l.x * l.x + l.y * l.y);
        assert!((mp.inertia.col(0)[0] - ixx).abs() < 1e-12 * ixx);
        assert!((mp.inertia.col(2)[2] - izz).abs() < 1e-12 * izz);
        assert!(mp.inertia.col(1)[0].abs() < 1e-15);
        // inside out has no mass
        let flipped: Vec<_> = cuboid(l, at).iter().map(|t| [t[0], t[2], t[1]]).collect();
        assert!(mass_properties(&flipped, 2700.0).is_err());
    }

    #[test]
    fn parametric_arm_is_closed_with_its_tip_at_l() {
        let arm = ParametricArm::new(318.0 * 1e-3, 0.03, 0.05).unwrap();
        let t = arm.triangles();
        // every edge shared by exactly two triangles, in opposite directions
        let mut edges = std::collections::HashMap::new();
        for tri in &t {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                let key = |p: DVec3| (p * 1e9).round().to_array().map(|x| x as i64);
                *edges.entry((key(a), key(b))).or_insert(0) += 1;
            }
        }
        for ((a, b), n) in &edges {
            assert_eq!(*n, 1);
            assert_eq!(edges.get(&(*b, *a)), Some(&1), "edge without its twin");
        }
        let far = t.iter().flatten().map(|p| p.x).fold(0.0, f64::max);
        assert!((far - 318.0 * 1e-3).abs() < 1e-15);
        let mp = mass_properties(&t, 1000.0).unwrap();
        assert!((mp.mass - 1000.0 * arm.volume()).abs() < 1e-12);
        assert!(mp.com.y.abs() < 1e-15 && mp.com.z.abs() < 1e-15 && mp.com.x > 0.1);
        assert!(ParametricArm::new(0.1, 0.03, 0.2).is_err());
    }
}
