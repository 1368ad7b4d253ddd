//! Walls: geometry that particles touch and that accumulates the particles' wrench.
//!
//! A wall is a [`WallShape`] (which features may touch a sphere, and the closest point on each), a
//! material, its velocity field and the point its torque is reported about. The contact kernel sees only
//! a closest point, a normal and the wall's velocity at that point, so triangle meshes and moving bodies
//! are new shapes and new motions, not new kernels.

use crate::material::MaterialId;
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::fmt;

/// The closest point of a wall feature to a sphere centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// Closest point on the surface (m).
    pub point: DVec3,
    /// Unit normal from the surface towards the sphere centre.
    pub normal: DVec3,
    /// Distance of the centre from the surface along `normal` (m); the overlap is R − distance.
    pub distance: f64,
}

/// A wall geometry: a set of features (faces, edges, …) with closest-point queries.
pub trait WallShape: Send + Sync + fmt::Debug {
    /// Appends to `out` the features whose surface may lie within `reach` of `centre`.
    fn candidates(&self, centre: DVec3, reach: f64, out: &mut Vec<u32>);
    /// Closest point of `feature` to `centre`, or `None` when the feature cannot touch it.
    fn closest(&self, feature: u32, centre: DVec3) -> Option<SurfacePoint>;
    /// A boxed copy.
    fn clone_box(&self) -> Box<dyn WallShape>;
}

impl Clone for Box<dyn WallShape> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// An infinite plane: a half-space whose surface passes through `point` with outward `normal`
/// (particles live on the side the normal points to).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Plane {
    /// A point of the plane.
    pub point: DVec3,
    /// Unit normal pointing into the particle side.
    pub normal: DVec3,
}

impl Plane {
    /// A plane through `point` with normal `normal` (normalised here).
    pub fn new(point: DVec3, normal: DVec3) -> Self {
        Plane {
            point,
            normal: normal.normalize(),
        }
    }
}

impl WallShape for Plane {
    fn candidates(&self, centre: DVec3, reach: f64, out: &mut Vec<u32>) {
        if (centre - self.point).dot(self.normal) < reach {
            out.push(0);
        }
    }
    #[inline]
    fn closest(&self, _feature: u32, centre: DVec3) -> Option<SurfacePoint> {
        let d = (centre - self.point).dot(self.normal);
        Some(SurfacePoint {
            point: centre - d * self.normal,
            normal: self.normal,
            distance: d,
        })
    }
    fn clone_box(&self) -> Box<dyn WallShape> {
        Box::new(*self)
    }
}

/// Faces of a box, by index: 0 = x min, 1 = x max, 2 = y min, 3 = y max, 4 = z min (floor), 5 = z max.
pub const BOX_FACES: [&str; 6] = ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"];

/// The inner faces of an axis-aligned box (a soil bin), each a thin rectangular sheet; `open[k]` removes
/// face k (a bin has `open[5] = true`). A sphere beyond a face's rim touches the rim edge or corner.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoxInner {
    /// Lower corner (m).
    pub min: DVec3,
    /// Upper corner (m).
    pub max: DVec3,
    /// Which faces are open, in [`BOX_FACES`] order.
    pub open: [bool; 6],
}

impl BoxInner {
    /// A bin: floor and four sides, open top.
    pub fn bin(min: DVec3, max: DVec3) -> Self {
        BoxInner {
            min,
            max,
            open: [false, false, false, false, false, true],
        }
    }

    #[inline]
    fn face(&self, k: u32) -> (usize, f64, f64) {
        // (axis, plane coordinate, inward sign)
        let axis = (k / 2) as usize;
        if k % 2 == 0 {
            (axis, self.min[axis], 1.0)
        } else {
            (axis, self.max[axis], -1.0)
        }
    }
}

impl WallShape for BoxInner {
    fn candidates(&self, centre: DVec3, reach: f64, out: &mut Vec<u32>) {
        for k in 0..6u32 {
            if self.open[k as usize] {
                continue;
            }
            if let Some(sp) = self.closest(k, centre) {
                if sp.distance < reach {
                    out.push(k);
                }
            }
        }
    }

    #[inline]
    fn closest(&self, feature: u32, centre: DVec3) -> Option<SurfacePoint> {
        let (axis, coord, sign) = self.face(feature);
        let mut p = centre.clamp(self.min, self.max);
        p[axis] = coord;
        let v = centre - p;
        let inside_rect =
            (0..3).all(|a| a == axis || (centre[a] >= self.min[a] && centre[a] <= self.max[a]));
        if inside_rect {
            // face contact: a two-sided sheet, inward normal on the inner side
            let d = v[axis] * sign;
            let mut n = DVec3::ZERO;
            n[axis] = if d >= 0.0 { sign } else { -sign };
            Some(SurfacePoint {
                point: p,
                normal: n,
                distance: d.abs(),
            })
        } else {
            let d = v.length();
            if d == 0.0 {
                return None;
            }
            Some(SurfacePoint {
                point: p,
                normal: v / d,
                distance: d,
            })
        }
    }

    fn clone_box(&self) -> Box<dyn WallShape> {
        Box::new(*self)
    }
}

/// Force and torque (about a named point).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Wrench {
    /// Force (N).
    pub force: DVec3,
    /// Torque about the wall's reference point (N·m).
    pub torque: DVec3,
}

/// A wall: shape, material, rigid velocity field and torque reference point.
#[derive(Debug, Clone)]
pub struct Wall {
    /// Name, for diagnostics and logs.
    pub name: String,
    /// Geometry.
    pub shape: Box<dyn WallShape>,
    /// Material (mixes with the particle's like a particle would).
    pub material: MaterialId,
    /// Point the torque is taken about (m).
    pub torque_point: DVec3,
    /// Velocity of the point `origin` (m/s).
    pub velocity: DVec3,
    /// Angular velocity about `origin` (rad/s).
    pub angular_velocity: DVec3,
    /// Reference point of the velocity field.
    pub origin: DVec3,
}

impl Wall {
    /// A fixed wall with its torque taken about the origin.
    pub fn fixed(name: &str, shape: impl WallShape + 'static, material: MaterialId) -> Self {
        Wall {
            name: name.to_string(),
            shape: Box::new(shape),
            material,
            torque_point: DVec3::ZERO,
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
            origin: DVec3::ZERO,
        }
    }

    /// Sets the torque reference point.
    pub fn with_torque_point(mut self, p: DVec3) -> Self {
        self.torque_point = p;
        self
    }

    /// Rigid velocity of the wall material at point `p`: v + ω × (p − origin).
    #[inline(always)]
    pub fn velocity_at(&self, p: DVec3) -> DVec3 {
        self.velocity + self.angular_velocity.cross(p - self.origin)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_corner_touches_both_faces_and_rim_is_an_edge() {
        let b = BoxInner::bin(DVec3::ZERO, DVec3::new(1.0, 1.0, 1.0));
        let mut out = vec![];
        b.candidates(DVec3::new(0.01, 0.5, 0.01), 0.02, &mut out);
        assert_eq!(out, vec![0, 4]);
        // above the rim of the x_min wall, just outside the box: an edge contact with upward normal
        let sp = b.closest(0, DVec3::new(0.0, 0.5, 1.01)).unwrap();
        assert!((sp.distance - 0.01).abs() < 1e-12);
        assert!((sp.normal - DVec3::Z).length() < 1e-12);
        // open top face is never a candidate
        out.clear();
        b.candidates(DVec3::new(0.5, 0.5, 0.999), 0.01, &mut out);
        assert!(out.is_empty());
    }
}
