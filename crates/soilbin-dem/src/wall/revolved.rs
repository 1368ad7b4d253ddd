//! Surfaces of revolution about the body z axis: cylinder, cone frustum (a funnel with its outlet) and
//! disc (a plate or an annulus). Each is a straight segment in the meridian plane (ρ, z) swept about z,
//! so the closest point is exact: project the centre's meridian coordinates onto the segment and turn
//! the result back to the centre's azimuth. A sphere beyond the segment's ends touches the rim circle
//! (an edge contact). Torque is reported about the body origin (on the axis).

use super::{Location, SurfacePoint, WallShape};
use crate::error::{DemError, DemResult};
use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

/// The meridian segment from `a` to `b`, each (ρ, z).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Meridian {
    a: DVec2,
    b: DVec2,
}

impl Meridian {
    #[inline]
    fn closest(&self, c: DVec3) -> Option<SurfacePoint> {
        let rho = (c.x * c.x + c.y * c.y).sqrt();
        let (ex, ey) = if rho > 0.0 {
            (c.x / rho, c.y / rho)
        } else {
            (1.0, 0.0)
        };
        let p = DVec2::new(rho, c.z);
        let ab = self.b - self.a;
        let t = ((p - self.a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
        let q = self.a + t * ab;
        let location = if t == 0.0 {
            Location::Edge(0)
        } else if t == 1.0 {
            Location::Edge(1)
        } else {
            Location::Face
        };
        SurfacePoint::towards(c, DVec3::new(q.x * ex, q.x * ey, q.y), location)
    }

    fn candidates(&self, c: DVec3, reach: f64, out: &mut Vec<u32>) {
        if let Some(sp) = self.closest(c) {
            if sp.distance < reach {
                out.push(0);
            }
        }
    }

    fn bounding_radius(&self) -> f64 {
        self.a.length().max(self.b.length())
    }
}

fn check(what: &str, v: f64, ok: bool, reason: &str) -> DemResult<()> {
    if ok && v.is_finite() {
        Ok(())
    } else {
        Err(DemError::InvalidParameter {
            what: what.into(),
            value: v,
            reason: reason.into(),
        })
    }
}

/// The lateral surface of a cylinder of radius `radius` about the body z axis from `z0` to `z1`, open at
/// both ends; particles may be inside it (a drum) or outside it (a shaft).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cylinder {
    m: Meridian,
}

impl Cylinder {
    /// A cylinder; needs `radius > 0` and `z1 > z0`.
    pub fn new(radius: f64, z0: f64, z1: f64) -> DemResult<Self> {
        check(
            "cylinder radius",
            radius,
            radius > 0.0,
            "must be positive (m)",
        )?;
        check(
            "cylinder length",
            z1 - z0,
            z1 > z0,
            "the top must lie above the bottom (m)",
        )?;
        Ok(Cylinder {
            m: Meridian {
                a: DVec2::new(radius, z0),
                b: DVec2::new(radius, z1),
            },
        })
    }
    /// Radius (m).
    pub fn radius(&self) -> f64 {
        self.m.a.x
    }
}

/// A cone frustum about the body z axis: radius `outlet_radius` at `z_outlet` (the bottom opening of
/// a funnel) widening to `top_radius` at `z_top`. Open at both ends.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Funnel {
    m: Meridian,
}

impl Funnel {
    /// A funnel; needs `0 ≤ outlet_radius`, `top_radius > 0` and `z_top > z_outlet`.
    pub fn new(outlet_radius: f64, z_outlet: f64, top_radius: f64, z_top: f64) -> DemResult<Self> {
        check(
            "funnel outlet radius",
            outlet_radius,
            outlet_radius >= 0.0,
            "must be ≥ 0 (m)",
        )?;
        check(
            "funnel top radius",
            top_radius,
            top_radius > 0.0,
            "must be positive (m)",
        )?;
        check(
            "funnel height",
            z_top - z_outlet,
            z_top > z_outlet,
            "the top must lie above the outlet (m)",
        )?;
        Ok(Funnel {
            m: Meridian {
                a: DVec2::new(outlet_radius, z_outlet),
                b: DVec2::new(top_radius, z_top),
            },
        })
    }
    /// Half-angle of the cone from its axis (rad).
    pub fn half_angle(&self) -> f64 {
        let d = self.m.b - self.m.a;
        d.x.atan2(d.y)
    }
}

/// A flat disc in the body plane z = 0 of radius `radius`, with a central hole of `inner_radius`
/// (0 for a plate, > 0 for an annulus).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Disc {
    m: Meridian,
}

impl Disc {
    /// A disc; needs `0 ≤ inner_radius < radius`.
    pub fn new(radius: f64, inner_radius: f64) -> DemResult<Self> {
        check("disc radius", radius, radius > 0.0, "must be positive (m)")?;
        check(
            "disc inner radius",
            inner_radius,
            (0.0..radius).contains(&inner_radius),
            "must be ≥ 0 and smaller than the radius (m)",
        )?;
        Ok(Disc {
            m: Meridian {
                a: DVec2::new(inner_radius, 0.0),
                b: DVec2::new(radius, 0.0),
            },
        })
    }
}

macro_rules! revolved_shape {
    ($t:ty) => {
        impl WallShape for $t {
            fn candidates(&self, centre: DVec3, reach: f64, out: &mut Vec<u32>) {
                self.m.candidates(centre, reach, out)
            }
            #[inline]
            fn closest(&self, _feature: u32, centre: DVec3) -> Option<SurfacePoint> {
                self.m.closest(centre)
            }
            fn bounding_radius(&self) -> f64 {
                self.m.bounding_radius()
            }
            fn symmetry_axis(&self) -> Option<(DVec3, DVec3)> {
                Some((DVec3::ZERO, DVec3::Z))
            }
            fn clone_box(&self) -> Box<dyn WallShape> {
                Box::new(*self)
            }
        }
    };
}
revolved_shape!(Cylinder);
revolved_shape!(Funnel);
revolved_shape!(Disc);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cylinder_inside_and_outside_and_rim() {
        let c = Cylinder::new(0.1, 0.0, 0.2).unwrap();
        let sp = c.closest(0, DVec3::new(0.0, 0.09, 0.1)).unwrap();
        assert!((sp.distance - 0.01).abs() < 1e-14);
        assert!(
            (sp.normal + DVec3::Y).length() < 1e-14,
            "inward normal inside"
        );
        let out = c.closest(0, DVec3::new(0.12, 0.0, 0.05)).unwrap();
        assert!((out.distance - 0.02).abs() < 1e-14 && (out.normal - DVec3::X).length() < 1e-14);
        let rim = c.closest(0, DVec3::new(0.1, 0.0, 0.21)).unwrap();
        assert_eq!(rim.location, Location::Edge(1));
        assert!((rim.distance - 0.01).abs() < 1e-14);
        assert!(Cylinder::new(-1.0, 0.0, 1.0).is_err());
    }

    #[test]
    fn funnel_distance_is_perpendicular_to_the_cone() {
        // 45° funnel: outlet radius 0.01 at z = 0, radius 0.11 at z = 0.1
        let f = Funnel::new(0.01, 0.0, 0.11, 0.1).unwrap();
        assert!((f.half_angle() - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        // a point on the axis side at (ρ, z) = (0.01, 0.05): the cone passes ρ = 0.06 there
        let sp = f.closest(0, DVec3::new(0.0, 0.01, 0.05)).unwrap();
        assert!((sp.distance - 0.05 / 2f64.sqrt()).abs() < 1e-14);
        assert_eq!(sp.location, Location::Face);
        // below the outlet rim: an edge contact
        let below = f.closest(0, DVec3::new(0.01, 0.0, -0.003)).unwrap();
        assert_eq!(below.location, Location::Edge(0));
        assert!((below.distance - 0.003).abs() < 1e-14);
    }

    #[test]
    fn disc_is_two_sided_with_a_hole() {
        let d = Disc::new(0.05, 0.01).unwrap();
        let above = d.closest(0, DVec3::new(0.02, 0.0, 0.004)).unwrap();
        assert!(
            (above.normal - DVec3::Z).length() < 1e-15 && (above.distance - 0.004).abs() < 1e-15
        );
        let below = d.closest(0, DVec3::new(0.0, 0.03, -0.002)).unwrap();
        assert!((below.normal + DVec3::Z).length() < 1e-15);
        // over the hole the inner rim is the closest point
        let hole = d.closest(0, DVec3::new(0.0, 0.0, 0.01)).unwrap();
        assert!((hole.distance - (0.01f64.powi(2) * 2.0).sqrt()).abs() < 1e-15);
        assert!(Disc::new(0.05, 0.06).is_err());
    }
}
