//! Flat analytic walls: the infinite plane (a half-space) and the inner faces of a box.

use super::{Location, SurfacePoint, WallShape};
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// An infinite plane: a half-space whose surface passes through `point` with outward `normal`
/// (particles live on the side the normal points to). Torque is reported about `point`.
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
            location: Location::Face,
        })
    }
    fn bounding_radius(&self) -> f64 {
        f64::INFINITY
    }
    fn symmetry_axis(&self) -> Option<(DVec3, DVec3)> {
        Some((self.point, self.normal))
    }
    fn default_torque_point(&self) -> DVec3 {
        self.point
    }
    fn clone_box(&self) -> Box<dyn WallShape> {
        Box::new(*self)
    }
}

/// Faces of a box, by index: 0 = x min, 1 = x max, 2 = y min, 3 = y max, 4 = z min (floor), 5 = z max.
pub const BOX_FACES: [&str; 6] = ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"];

/// Corner `k` (0–7: bit 0 picks max x, bit 1 max y, bit 2 max z) of the box from `min` to `max`.
pub(super) fn box_corner(min: DVec3, max: DVec3, k: u8) -> DVec3 {
    DVec3::new(
        if k & 1 == 0 { min.x } else { max.x },
        if k & 2 == 0 { min.y } else { max.y },
        if k & 4 == 0 { min.z } else { max.z },
    )
}

/// The inner faces of an axis-aligned box (a soil bin), each a thin rectangular sheet; `open[k]` removes
/// face k (a bin has `open[5] = true`). A sphere beyond a face's rim touches the rim edge or corner.
/// Torque is reported about the centre of the floor (z min face).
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
        if k.is_multiple_of(2) {
            (axis, self.min[axis], 1.0)
        } else {
            (axis, self.max[axis], -1.0)
        }
    }
}

impl WallShape for BoxInner {
    fn candidates(&self, centre: DVec3, reach: f64, out: &mut Vec<u32>) {
        // a centre inside the box and at least `reach` from each face's plane is at least that far
        // from each face (the face test below measures the plane distance for a centre inside its
        // rectangle): none is a candidate, the case of nearly every sphere in a bin
        if (centre - self.min).min_element() >= reach && (self.max - centre).min_element() >= reach
        {
            return;
        }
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
                location: Location::Face,
            })
        } else {
            SurfacePoint::towards(centre, p, Location::Edge(0))
        }
    }

    fn feature_count(&self) -> usize {
        6
    }
    fn bounding_radius(&self) -> f64 {
        (0..8).fold(0.0, |r: f64, k| {
            r.max(box_corner(self.min, self.max, k).length())
        })
    }
    fn default_torque_point(&self) -> DVec3 {
        DVec3::new(
            0.5 * (self.min.x + self.max.x),
            0.5 * (self.min.y + self.max.y),
            self.min.z,
        )
    }
    fn clone_box(&self) -> Box<dyn WallShape> {
        Box::new(*self)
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

    /// The candidates are the faces nearer than the reach, inside the box, at its walls' planes
    /// (where the cull of the spheres deep inside ends) and outside it.
    #[test]
    fn the_candidates_are_the_faces_within_reach() {
        let b = BoxInner::bin(DVec3::ZERO, DVec3::new(0.020, 0.015, 0.012));
        let reach = 0.004;
        let mut out = vec![];
        for ix in -6..=26 {
            for iy in -6..=21 {
                for iz in -6..=18 {
                    // a 1 mm lattice, some of its points exactly `reach` from a plane
                    let c = DVec3::new(ix as f64, iy as f64, iz as f64) * 0.001;
                    out.clear();
                    b.candidates(c, reach, &mut out);
                    let near: Vec<u32> = (0..6)
                        .filter(|&k| !b.open[k as usize])
                        .filter(|&k| b.closest(k, c).is_some_and(|sp| sp.distance < reach))
                        .collect();
                    assert_eq!(out, near, "centre {c}");
                }
            }
        }
    }
}
