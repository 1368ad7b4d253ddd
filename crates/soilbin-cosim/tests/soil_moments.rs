//! `/soil_resistance`'s three moments against their closed form: a single force F at a point X on
//! the arm (plus no couple) has the moment ((X − Q) × F)·e_axis about each point Q, for Q = B, the
//! arm's centre of mass and the claw tip, placed by the arm's pose.

use glam::{DQuat, DVec3};
use soilbin_cosim::{ArmPoints, MechanismFrame};
use soilbin_dem::{Pose, Wrench};

#[test]
fn moments_about_b_the_centre_of_mass_and_the_tip() {
    // the mechanism plane is the world's x–z plane seen along +y (e_x = up × axis = −x)
    let length = soilbin_mech::TrainParams::reference().arm_length;
    let frame = MechanismFrame::new(DVec3::new(0.25, 0.05, 0.44), DVec3::Y, DVec3::Z).unwrap();
    let (b_plane, phi) = ([0.06, -0.11], 250f64.to_radians());
    let b = frame.point(b_plane);
    let arm = Pose::new(frame.rotation() * DQuat::from_rotation_z(phi), b);
    let points = ArmPoints {
        com: [0.081, 0.004],
        tip: [length, 0.0],
    };
    // where the points are, by hand: B + R(φ) q in the plane
    let place = |q: [f64; 2]| {
        frame.point([
            b_plane[0] + q[0] * phi.cos() - q[1] * phi.sin(),
            b_plane[1] + q[0] * phi.sin() + q[1] * phi.cos(),
        ])
    };
    let x = place([0.29, -0.006]); // near the claw
    let force = frame.vector([12.0, -30.0]) + 2.0 * frame.e_axis;
    let wrench = Wrench {
        force,
        torque: DVec3::ZERO,
        point: x,
    };
    let r = frame.soil_resistance(&wrench, &arm, &points, 4.5);
    let moment = |q: DVec3| (x - q).cross(force).dot(frame.e_axis);
    assert!((r.torque_about_b - moment(b)).abs() < 1e-12);
    assert!((r.torque_about_com - moment(place(points.com))).abs() < 1e-12);
    assert!((r.torque_about_tip - moment(place(points.tip))).abs() < 1e-12);
    // a force at the tip has no moment about it, and the lever to B is the arm's length
    let at_tip = Wrench {
        point: place(points.tip),
        ..wrench
    };
    let r = frame.soil_resistance(&at_tip, &arm, &points, 4.5);
    assert!(r.torque_about_tip.abs() < 1e-12);
    let f = frame.to_plane(force);
    let expected_b = length * (phi.cos() * f[1] - phi.sin() * f[0]);
    assert!((r.torque_about_b - expected_b).abs() < 1e-12);
    assert_eq!(r.force, f);
    assert!((r.carrier_angle_deg - 4.5f64.to_degrees()).abs() < 1e-12);
}
