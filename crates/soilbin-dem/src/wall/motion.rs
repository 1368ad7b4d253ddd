//! How a wall moves: fixed, prescribed in closed form, or driven from outside every step.

use super::Pose;
use crate::error::{DemError, DemResult};
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// A wall's motion.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum Motion {
    /// Never moves (its pose and velocity stay as set).
    #[default]
    Fixed,
    /// Rotation about an axis at constant speed plus a constant translation, between two times.
    Prescribed(PrescribedMotion),
    /// Pose and velocity set by the caller before every step
    /// ([`crate::Simulation::set_wall_state`]): the seam the multibody coupling uses.
    Driven,
}

/// Rotation at `angular_speed` about the axis through `axis_point` along `axis`, and translation at
/// `velocity`, active from `start` to `stop` (s). Evaluated in closed form from the wall's reference
/// pose, so a long run accumulates no drift: with τ = clamp(t, start, stop) − start and
/// q = rotation by `angular_speed`·τ about `axis`, the pose is R = q R₀, t = c + q (t₀ − c) + v τ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PrescribedMotion {
    /// A point of the rotation axis at time `start` (world frame, m); it moves with `velocity`.
    pub axis_point: DVec3,
    /// Unit direction of the rotation axis (world frame).
    pub axis: DVec3,
    /// Angular speed about `axis`, right-handed (rad/s).
    pub angular_speed: f64,
    /// Translation velocity (m/s).
    pub velocity: DVec3,
    /// Time the motion starts (s).
    pub start: f64,
    /// Time the motion stops (s); infinity for never.
    pub stop: f64,
}

impl PrescribedMotion {
    /// A rotation at `angular_speed` (rad/s) about the axis through `axis_point` along `axis`.
    pub fn rotation(axis_point: DVec3, axis: DVec3, angular_speed: f64) -> Self {
        PrescribedMotion {
            axis_point,
            axis: axis.normalize(),
            angular_speed,
            velocity: DVec3::ZERO,
            start: 0.0,
            stop: f64::INFINITY,
        }
    }
    /// A translation at `velocity` (m/s).
    pub fn translation(velocity: DVec3) -> Self {
        PrescribedMotion {
            axis_point: DVec3::ZERO,
            axis: DVec3::Z,
            angular_speed: 0.0,
            velocity,
            start: 0.0,
            stop: f64::INFINITY,
        }
    }
    /// Active only from `start` to `stop` (s).
    pub fn between(mut self, start: f64, stop: f64) -> Self {
        self.start = start;
        self.stop = stop;
        self
    }

    /// Checks the axis, speeds and window.
    pub fn validate(&self) -> DemResult<()> {
        let bad = |what: &str, value: f64, reason: &str| {
            Err(DemError::InvalidParameter {
                what: format!("prescribed motion {what}"),
                value,
                reason: reason.into(),
            })
        };
        if !(self.axis.is_finite() && (self.axis.length() - 1.0).abs() < 1e-9) {
            return bad(
                "axis",
                self.axis.length(),
                "must be a finite non-zero vector",
            );
        }
        if !self.angular_speed.is_finite() {
            return bad("angular speed", self.angular_speed, "must be finite");
        }
        if !(self.velocity.is_finite() && self.axis_point.is_finite()) {
            return bad(
                "velocity",
                f64::NAN,
                "velocity and axis point must be finite",
            );
        }
        if !(self.start.is_finite() && self.stop >= self.start) {
            return bad("stop", self.stop, "must not come before the start time");
        }
        Ok(())
    }

    /// Pose, velocity of the body origin and angular velocity at time `t`, from the pose at time 0.
    pub fn state(&self, reference: &Pose, t: f64) -> (Pose, DVec3, DVec3) {
        let tau = t.clamp(self.start, self.stop) - self.start;
        let q = DQuat::from_axis_angle(self.axis, self.angular_speed * tau);
        let c = self.axis_point;
        let pose = Pose {
            rotation: (q * reference.rotation).normalize(),
            translation: c + q * (reference.translation - c) + self.velocity * tau,
        };
        let active = t >= self.start && t < self.stop;
        if !active {
            return (pose, DVec3::ZERO, DVec3::ZERO);
        }
        let omega = self.angular_speed * self.axis;
        let centre_now = c + self.velocity * tau;
        let v_origin = self.velocity + omega.cross(pose.translation - centre_now);
        (pose, v_origin, omega)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_pose_matches_its_velocity() {
        let m =
            PrescribedMotion::rotation(DVec3::new(0.1, 0.0, 0.0), DVec3::Z, 3.0).between(0.5, 2.0);
        m.validate().unwrap();
        let r = Pose::from_translation(DVec3::new(0.3, 0.0, 0.2));
        let (p0, v0, w0) = m.state(&r, 0.2);
        assert_eq!(p0, Pose::new(DQuat::IDENTITY, r.translation));
        assert_eq!((v0, w0), (DVec3::ZERO, DVec3::ZERO));
        let h = 1e-6;
        let (pa, _, _) = m.state(&r, 1.0 - h);
        let (pb, v, w) = m.state(&r, 1.0);
        let (pc, _, _) = m.state(&r, 1.0 + h);
        let fd = (pc.translation - pa.translation) / (2.0 * h);
        assert!((fd - v).length() < 1e-8, "{fd} vs {v}");
        assert_eq!(w, DVec3::new(0.0, 0.0, 3.0));
        // radius about the axis is kept
        assert!(((pb.translation - DVec3::new(0.1, 0.0, 0.2)).length() - 0.2).abs() < 1e-14);
    }
}
