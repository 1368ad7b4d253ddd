//! Building the multibody: the mass split of body 3, the rigid bodies at the start pose, the
//! joints, the drive, and every body set moving at the drive speed.

use super::{planar_mass, x_to_z, ArmLoad, MultibodyMechanism, MultibodyOptions};
use crate::error::{bad, MechResult};
use crate::kinetostatics::KinetoStatics;
use crate::train::TrainState;
use glam::{DQuat, DVec3};
use rapier3d_f64::math::Pose;
use rapier3d_f64::prelude::{
    FixedJointBuilder, GenericJointBuilder, JointAxesMask, JointAxis, MassProperties, MotorModel,
    MultibodyJointHandle, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle,
};

/// Body 3 split into the planet gear (mass `planet_mass` at B, its plate's own inertia) and the arm
/// (the rest), with exactly the kineto-static model's m3, centre of mass and J3; and the
/// intermediate's mass properties.
struct MassSplit {
    /// Intermediate mass (kg), centre of mass in its frame (m), inertia (kg·m²).
    intermediate: (f64, [f64; 2], f64),
    /// Planet mass (kg) and inertia (kg·m²).
    planet: (f64, f64),
    /// Arm mass (kg), centre of mass from B (m), inertia about it (kg·m²).
    arm: (f64, DVec3, f64),
    /// The arm's centre of mass, in the arm frame (m).
    arm_com: DVec3,
}

impl MassSplit {
    /// The split, with the options checked.
    fn of(ks: &KinetoStatics, opts: &MultibodyOptions) -> MechResult<Self> {
        if !(opts.dt > 0.0 && opts.dt.is_finite()) {
            return Err(bad("dt", opts.dt, "must be a positive time step (s)"));
        }
        let d = opts.drive;
        if !(d.damping > 0.0 && d.damping.is_finite()) {
            return Err(bad(
                "drive.damping",
                d.damping,
                "must be a positive torque/speed slope (N·m·s)",
            ));
        }
        if d.max_torque.is_nan() || d.max_torque <= 0.0 {
            return Err(bad("drive.max_torque", d.max_torque, "must be > 0 N·m"));
        }
        if !d.speed.is_finite() {
            return Err(bad("speed", d.speed, "must be finite"));
        }
        let mass = *ks.mass();
        let m3 = mass.arm_mass;
        let mp = opts.planet_mass;
        if !(mp > 0.0 && mp < m3) {
            return Err(bad(
                "planet_mass",
                mp,
                "must lie strictly between 0 and the arm body's mass m3",
            ));
        }
        let (m2, c2, j2) = ks.intermediate_mass();
        let jp = j2 * mp / m2.max(1e-300);
        let com3 = DVec3::new(mass.arm_com[0], mass.arm_com[1], 0.0);
        let ma = m3 - mp;
        let ca = com3 * (m3 / ma);
        let ja =
            mass.arm_inertia - jp - mp * com3.length_squared() - ma * (ca - com3).length_squared();
        if ja.is_nan() || ja <= 0.0 {
            return Err(bad(
                "arm_inertia",
                mass.arm_inertia,
                "too small for the planet share at B: the arm alone would need a negative inertia",
            ));
        }
        Ok(MassSplit {
            intermediate: (m2, c2, j2),
            planet: (mp, jp),
            arm: (ma, ca, ja),
            arm_com: ca,
        })
    }
}

/// The multibody's rigid bodies.
struct Bodies {
    frame: RigidBodyHandle,
    carrier: RigidBodyHandle,
    intermediate: RigidBodyHandle,
    planet: RigidBodyHandle,
    arm: RigidBodyHandle,
}

impl Bodies {
    /// Inserts the bodies at the train's state `s0` (carrier at ψB = `psi_b0`).
    fn insert(
        world: &mut PhysicsWorld,
        ks: &KinetoStatics,
        split: &MassSplit,
        s0: &TrainState,
        psi_b0: f64,
    ) -> Bodies {
        let mass = ks.mass();
        let rot_z = |a: f64| DQuat::from_rotation_z(a);
        let v3 = |p: [f64; 2]| DVec3::new(p[0], p[1], 0.0);
        let dynamic = |pose: Pose, mprops: MassProperties| {
            RigidBodyBuilder::dynamic()
                .pose(pose)
                .additional_mass_properties(mprops)
                .can_sleep(false)
                .allow_fast_rotation(true)
                .build()
        };
        let (m2, c2, j2) = split.intermediate;
        let (mp, jp) = split.planet;
        let (ma, ca, ja) = split.arm;
        let frame = world
            .bodies
            .insert(RigidBodyBuilder::fixed().pose(Pose::IDENTITY).build());
        let carrier = world.bodies.insert(dynamic(
            Pose::from_parts(DVec3::ZERO, rot_z(psi_b0)),
            planar_mass(
                mass.carrier_mass.max(1e-9),
                DVec3::new(mass.carrier_com[0], mass.carrier_com[1], 0.0),
                mass.carrier_inertia.max(1e-12),
            ),
        ));
        let alpha_abs0 = psi_b0 + s0.intermediate_rel;
        let intermediate = world.bodies.insert(dynamic(
            Pose::from_parts(v3(s0.c), rot_z(alpha_abs0)),
            planar_mass(m2.max(1e-9), DVec3::new(c2[0], c2[1], 0.0), j2.max(1e-12)),
        ));
        let planet = world.bodies.insert(dynamic(
            Pose::from_parts(v3(s0.b), rot_z(s0.arm)),
            planar_mass(mp, DVec3::ZERO, jp.max(1e-12)),
        ));
        let arm = world.bodies.insert(dynamic(
            Pose::from_parts(v3(s0.b), rot_z(s0.arm)),
            planar_mass(ma, ca, ja),
        ));
        Bodies {
            frame,
            carrier,
            intermediate,
            planet,
            arm,
        }
    }

    /// The multibody joints (carrier, intermediate, planet; the arm fixed to the planet): frame1 on
    /// the parent holds the initial relative angle, so q = 0 is the start pose.
    fn joints(
        &self,
        world: &mut PhysicsWorld,
        s0: &TrainState,
        psi_b0: f64,
    ) -> MechResult<[MultibodyJointHandle; 3]> {
        let rot_z = |a: f64| DQuat::from_rotation_z(a);
        let v3 = |p: [f64; 2]| DVec3::new(p[0], p[1], 0.0);
        let revolute = |anchor_in_parent: DVec3, rel0: f64| {
            GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                .local_frame1(Pose::from_parts(anchor_in_parent, rot_z(rel0) * x_to_z()))
                .local_frame2(Pose::from_parts(DVec3::ZERO, x_to_z()))
                .build()
        };
        let to_carrier = |p: [f64; 2]| rot_z(-psi_b0) * v3(p);
        let mbj = &mut world.multibody_joints;
        let err = |what: &str| bad(what, 0.0, "rapier refused the multibody joint");
        let j_carrier = mbj
            .insert(
                self.frame,
                self.carrier,
                revolute(DVec3::ZERO, psi_b0),
                true,
            )
            .ok_or_else(|| err("carrier joint"))?;
        let j_inter = mbj
            .insert(
                self.carrier,
                self.intermediate,
                revolute(to_carrier(s0.c), s0.intermediate_rel),
                true,
            )
            .ok_or_else(|| err("intermediate joint"))?;
        let j_planet = mbj
            .insert(
                self.carrier,
                self.planet,
                revolute(to_carrier(s0.b), s0.arm - psi_b0),
                true,
            )
            .ok_or_else(|| err("planet joint"))?;
        mbj.insert(
            self.planet,
            self.arm,
            FixedJointBuilder::new().build(),
            true,
        )
        .ok_or_else(|| err("arm joint"))?;
        Ok([j_carrier, j_inter, j_planet])
    }
}

impl MultibodyMechanism {
    /// Builds the multibody at φ = `opts.start_angle`, every body moving at the drive speed.
    pub fn new(ks: KinetoStatics, opts: MultibodyOptions) -> MechResult<Self> {
        let split = MassSplit::of(&ks, &opts)?;
        let train = ks.train();
        let phi0 = opts.start_angle;
        let s0 = train.state(phi0);
        let psi_b0 = phi0 + train.params.carrier_offset;
        let d = opts.drive;
        let mut world = PhysicsWorld {
            gravity: DVec3::new(0.0, -ks.mass().gravity, 0.0),
            ..Default::default()
        };
        let ip = &mut world.integration_parameters;
        ip.dt = opts.dt;
        ip.num_solver_iterations = 1;
        ip.num_internal_pgs_iterations = opts.pgs_iterations.max(1);
        let bodies = Bodies::insert(&mut world, &ks, &split, &s0, psi_b0);
        let joints = bodies.joints(&mut world, &s0, psi_b0)?;
        // the drive: motor-only joint ground → carrier about +z
        let drive_joint = GenericJointBuilder::new(JointAxesMask::empty())
            .local_frame1(Pose::from_parts(DVec3::ZERO, x_to_z()))
            .local_frame2(Pose::from_parts(DVec3::ZERO, x_to_z()))
            .motor_model(JointAxis::AngX, MotorModel::ForceBased)
            .motor_velocity(JointAxis::AngX, d.speed, d.damping)
            .motor_max_force(JointAxis::AngX, d.max_torque)
            .build();
        let drive = world
            .impulse_joints
            .insert(bodies.frame, bodies.carrier, drive_joint, true);
        let mut mech = MultibodyMechanism {
            world,
            ks,
            opts,
            carrier: bodies.carrier,
            arm: bodies.arm,
            joints,
            links: [0; 3],
            drive,
            g0: (s0.intermediate_rel, s0.planet_rel),
            time: 0.0,
            load: ArmLoad::default(),
            drive_torque: 0.0,
            arm_com: split.arm_com,
        };
        mech.start_moving(&bodies, &s0)?;
        Ok(mech)
    }

    /// Settles the root type, learns the link ids, zeroes the joints' damping and sets every body
    /// moving at the drive speed: velocities live at half steps (each step's coupling is the chord
    /// over it), so they start at the chord over the step before φ0 and the first step carries no
    /// start-up impulse.
    fn start_moving(&mut self, bodies: &Bodies, s0: &TrainState) -> MechResult<()> {
        let train = self.ks.train();
        let (w, dt, phi0) = (self.opts.drive.speed, self.opts.dt, self.opts.start_angle);
        let (wi, wp) = if (w * dt).abs() > 1e-9 {
            let back = phi0 - w * dt;
            (
                (s0.intermediate_rel - train.intermediate_rel(back)) / dt,
                (s0.planet_rel - train.planet_rel(back)) / dt,
            )
        } else {
            (w * s0.i12, -w * s0.i13)
        };
        let err = |what: &str| bad(what, 0.0, "rapier refused the multibody joint");
        let j_carrier = self.joints[0];
        let (mb, _) = self
            .world
            .multibody_joints
            .get_mut(j_carrier)
            .ok_or_else(|| err("carrier joint"))?;
        mb.forward_kinematics(&self.world.bodies, true);
        mb.damping_mut().fill(0.0);
        for (k, j) in self.joints.iter().enumerate() {
            self.links[k] = self
                .world
                .multibody_joints
                .get(*j)
                .map(|x| x.1)
                .unwrap_or(0);
        }
        let (mb, _) = self
            .world
            .multibody_joints
            .get_mut(j_carrier)
            .ok_or_else(|| err("carrier joint"))?;
        let ids: Vec<usize> = self
            .links
            .iter()
            .map(|&l| mb.link(l).map(|x| x.assembly_id()).unwrap_or(0))
            .collect();
        {
            let mut v = mb.generalized_velocity_mut();
            v[ids[0]] = w;
            v[ids[1]] = wi;
            v[ids[2]] = wp;
        }
        mb.forward_kinematics(&self.world.bodies, false);
        mb.update_rigid_bodies(&mut self.world.bodies, true);
        // the rigid bodies' own velocities (read by the drive joint) from the same joint speeds
        let z = DVec3::Z;
        let v3 = |p: [f64; 2]| DVec3::new(p[0], p[1], 0.0);
        let (c0, b0) = (v3(s0.c), v3(s0.b));
        for (h, centre, vc, wabs) in [
            (bodies.carrier, DVec3::ZERO, DVec3::ZERO, w),
            (bodies.intermediate, c0, (z * w).cross(c0), w + wi),
            (bodies.planet, b0, (z * w).cross(b0), w + wp),
            (bodies.arm, b0, (z * w).cross(b0), w + wp),
        ] {
            let rb = &mut self.world.bodies[h];
            let g = rb.center_of_mass();
            rb.set_angvel(z * wabs, true);
            rb.set_linvel(vc + (z * wabs).cross(g - centre), true);
        }
        Ok(())
    }
}
