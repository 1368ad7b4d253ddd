//! The arm moved by the analytic kinematics of the gear train at a constant carrier speed, and the
//! soil's resistance on it in the mechanism's axes.

use crate::frame::{ArmPoints, MechanismFrame, SoilResistance};
use glam::{DQuat, DVec3};
use soilbin_dem::{Pose, Wrench};
use soilbin_mech::{GearTrain, TrainState};

/// The arm moved by the analytic kinematics at a constant carrier speed.
#[derive(Debug, Clone)]
pub struct KinematicArm {
    /// The gear train.
    pub train: GearTrain,
    /// Its plane in the world.
    pub frame: MechanismFrame,
    /// Carrier speed ω (rad/s, counter-clockwise about the axis positive).
    pub omega: f64,
    /// Carrier angle at `start_time` (rad).
    pub start_angle: f64,
    /// The time the carrier is at `start_angle`: the run's start (0, or a restart's time) (s).
    pub start_time: f64,
    /// The arm's moment points besides B.
    pub points: ArmPoints,
}

/// The arm's rigid state for a DEM wall: pose (arm frame: origin B, x towards the tip, z along the
/// carrier axis), velocity of B and angular velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmState {
    /// Carrier angle (rad).
    pub carrier: f64,
    /// Pose of the arm frame in the world.
    pub pose: Pose,
    /// Velocity of B (m/s).
    pub velocity: DVec3,
    /// Angular velocity (rad/s).
    pub angular_velocity: DVec3,
    /// The train's state at this angle.
    pub train: TrainState,
}

impl KinematicArm {
    /// Carrier angle at time t.
    pub fn carrier_angle(&self, t: f64) -> f64 {
        self.start_angle + self.omega * (t - self.start_time)
    }

    /// The arm at time t.
    pub fn state(&self, t: f64) -> ArmState {
        let phi = self.carrier_angle(t);
        let s = self.train.state(phi);
        let f = &self.frame;
        let rotation = (f.rotation() * DQuat::from_rotation_z(s.arm)).normalize();
        let translation = f.point(s.b);
        let db = [-s.b[1], s.b[0]]; // dB/dφ = e_z × B
        ArmState {
            carrier: phi,
            pose: Pose::new(rotation, translation),
            velocity: self.omega * f.vector(db),
            angular_velocity: self.omega * (1.0 - s.i13) * f.e_axis,
            train: s,
        }
    }

    /// The tip in the world at time t (m).
    pub fn tip(&self, t: f64) -> DVec3 {
        let s = self.train.state(self.carrier_angle(t));
        self.frame.point(s.tip)
    }

    /// The soil's resistance from the particles' wrench on the arm wall at time t.
    pub fn soil_resistance(&self, wrench: &Wrench, t: f64) -> SoilResistance {
        let st = self.state(t);
        self.frame
            .soil_resistance(wrench, &st.pose, &self.points, st.carrier)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use soilbin_mech::TrainParams;

    #[test]
    fn arm_pose_puts_the_mesh_tip_on_the_analytic_tip() {
        let frame =
            MechanismFrame::new(DVec3::new(0.25, 0.05, 0.4356), DVec3::Y, DVec3::Z).unwrap();
        assert!((frame.e_x - DVec3::NEG_X).length() < 1e-15, "z × y = −x");
        let arm = KinematicArm {
            train: GearTrain::new(TrainParams::reference()).unwrap(),
            frame,
            omega: 240.0 * std::f64::consts::TAU / 60.0,
            start_angle: 200f64.to_radians(),
            start_time: 0.0,
            points: ArmPoints {
                com: [0.1, 0.0],
                tip: [0.2, 0.0],
            },
        };
        for t in [0.0, 0.01, 0.037, 0.08] {
            let s = arm.state(t);
            let tip_from_pose =
                s.pose
                    .transform_point(DVec3::new(arm.train.params.arm_length, 0.0, 0.0));
            assert!((tip_from_pose - arm.tip(t)).length() < 1e-14);
            // the pose's velocity field gives the tip's velocity
            let v_tip = s.velocity + s.angular_velocity.cross(tip_from_pose - s.pose.translation);
            let h = 1e-7;
            let fd = (arm.tip(t + h) - arm.tip(t - h)) / (2.0 * h);
            assert!(
                (v_tip - fd).length() < 1e-6 * fd.length(),
                "{v_tip} vs {fd}"
            );
        }
        assert!(MechanismFrame::new(DVec3::ZERO, DVec3::new(0.0, 1.0, 1.0), DVec3::Z).is_err());
    }
}
