//! The mechanism as a rapier3d (f64) reduced-coordinate multibody (spec `rust-stack.md`).
//!
//! Topology: a fixed root (frame + sun gear) → carrier (revolute about O) → intermediate gear and
//! planet gear (revolute on the carrier at C and B) → arm (fixed to the planet). rapier has no gear
//! joint; each non-circular mesh is a [`MultibodyDofCoupling`] `q = coeff·q_c + offset` between the
//! carrier's DoF and the gear's, re-linearised before every step with the **chord** slope of the
//! exact gear law g over the coming step, `coeff = (g(q_c + Δq) − g(q_c))/Δq`, `offset = g(q_c) −
//! coeff·q_c`, Δq = ω_c dt. The carrier is driven by a motor-only impulse joint (a velocity motor,
//! `MotorModel::ForceBased`, damping = the drive's torque/speed slope, torque limit), so a real drive
//! sags under load; its torque is read back as −impulse/dt. One solver iteration (the impulse is the
//! whole step's), the multibody's default joint damping zeroed, no sleeping.
//!
//! Loads: gravity (−y), the cam/push-rod spring as an internal torque pair (+T_c on the arm, −T_c
//! on the carrier; [`KinetoStatics::cam_torque`]) and an external load on the arm, reset and set
//! every step. Bodies carry mass properties only: no colliders (the arm's mesh lives in the DEM).
//!
//! Coordinates: the mechanism plane is x–y (y up), the carrier axis +z, O at the origin, as in
//! [`crate::train`]. Mass split of body 3: the planet gear (mass `planet_mass`, at B) and the arm
//! (the rest), chosen so that together they have exactly the kineto-static model's m3, centre of
//! mass and J3.

use crate::error::{bad, MechResult};
use crate::kinetostatics::KinetoStatics;
use crate::train::TrainState;
use glam::{DQuat, DVec3};
use rapier3d_f64::math::Pose;
use rapier3d_f64::prelude::FixedJointBuilder;
use rapier3d_f64::prelude::{
    GenericJointBuilder, ImpulseJointHandle, JointAxesMask, JointAxis, MassProperties, MotorModel,
    MultibodyDofCoupling, MultibodyJointHandle, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle,
};

/// The carrier drive: a velocity motor with a torque/speed slope and a torque limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    /// Commanded carrier speed ω (rad/s, positive counter-clockwise about +z).
    pub speed: f64,
    /// Torque/speed slope D (N·m·s/rad): the drive gives D (ω_target − ω), clamped.
    pub damping: f64,
    /// Torque limit (N·m).
    pub max_torque: f64,
}

/// How to build the multibody.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MultibodyOptions {
    /// Time step (s): the DEM step, or a whole multiple of it.
    pub dt: f64,
    /// Carrier angle φ at t = 0 (rad).
    pub start_angle: f64,
    /// The drive.
    pub drive: Drive,
    /// The planet gear's share of body 3 (kg), at B (spec §4: gear, shaft and hub 0.41 kg).
    pub planet_mass: f64,
    /// rapier's inner PGS iterations per solver iteration.
    pub pgs_iterations: usize,
}

impl MultibodyOptions {
    /// Options for a drive at `speed` (rad/s) starting at φ = `start_angle` with step `dt`; the
    /// drive's slope 1e4 N·m·s/rad and limit 200 N·m (spec `scene-format.md`), planet 0.41 kg.
    pub fn new(dt: f64, start_angle: f64, speed: f64) -> Self {
        MultibodyOptions {
            dt,
            start_angle,
            drive: Drive {
                speed,
                damping: 1.0e4,
                max_torque: 200.0,
            },
            planet_mass: 0.41,
            pgs_iterations: 4,
        }
    }
}

/// A load on the arm in the mechanism frame: a force through B and the whole moment about B.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ArmLoad {
    /// Force (N).
    pub force: DVec3,
    /// Moment about the planet centre B (N·m).
    pub torque_about_b: DVec3,
}

/// What the multibody reads back after a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MultibodyState {
    /// Simulated time (s).
    pub time: f64,
    /// Carrier angle φ (rad, unwrapped).
    pub carrier: f64,
    /// Carrier speed ω (rad/s).
    pub carrier_speed: f64,
    /// Drive torque on the carrier over the last step (N·m).
    pub drive_torque: f64,
    /// Intermediate angle relative to the carrier α2 (rad).
    pub intermediate_rel: f64,
    /// Planet (arm) angle relative to the carrier (rad).
    pub planet_rel: f64,
    /// Intermediate speed relative to the carrier (rad/s).
    pub intermediate_rel_speed: f64,
    /// Planet speed relative to the carrier (rad/s).
    pub planet_rel_speed: f64,
    /// Absolute arm angle Φ (rad), from the arm body's pose.
    pub arm_angle: f64,
    /// Planet centre B (m), from the arm body's pose.
    pub b: DVec3,
    /// Claw tip P = B + L (cos Φ, sin Φ) (m), from the arm body's pose.
    pub tip: DVec3,
    /// Velocity of B (m/s) and the arm's angular velocity (rad/s).
    pub arm_velocity: (DVec3, DVec3),
    /// Gear-law residuals |α2 − g12(φ)| and |q3 − g13(φ)| (rad).
    pub gear_residual: (f64, f64),
}

/// The mechanism as a rapier multibody with its drive.
pub struct MultibodyMechanism {
    world: PhysicsWorld,
    ks: KinetoStatics,
    opts: MultibodyOptions,
    carrier: RigidBodyHandle,
    arm: RigidBodyHandle,
    joints: [MultibodyJointHandle; 3],
    links: [usize; 3],
    drive: ImpulseJointHandle,
    g0: (f64, f64),
    time: f64,
    load: ArmLoad,
    drive_torque: f64,
    arm_com: DVec3,
}

/// Rotation taking a joint frame's x axis onto +z (rapier's revolute DoF is the frame's AngX).
fn x_to_z() -> DQuat {
    DQuat::from_rotation_y(-std::f64::consts::FRAC_PI_2)
}

fn planar_mass(mass: f64, com: DVec3, inertia_z: f64) -> MassProperties {
    // out-of-plane inertias are taken by the joints; any positive values that keep z principal do
    MassProperties::new(
        com,
        mass,
        DVec3::new(0.5 * inertia_z, 0.5 * inertia_z, inertia_z),
    )
}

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

    /// The kineto-static model the multibody was built from (its train and masses).
    pub fn model(&self) -> &KinetoStatics {
        &self.ks
    }

    /// The options.
    pub fn options(&self) -> &MultibodyOptions {
        &self.opts
    }

    /// Sets the load on the arm for the coming steps (replaced, not added, by the next call).
    pub fn set_arm_load(&mut self, load: ArmLoad) {
        self.load = load;
    }

    /// The gear laws relative to the start: (g12(φ) − g12(φ0), g13(φ) − g13(φ0)) at φ = φ0 + q_c.
    fn gear_law(&self, qc: f64) -> (f64, f64) {
        let t = self.ks.train();
        let phi = self.opts.start_angle + qc;
        (
            t.intermediate_rel(phi) - self.g0.0,
            t.planet_rel(phi) - self.g0.1,
        )
    }

    /// Joint coordinates and speeds of carrier, intermediate, planet.
    fn coords(&self) -> ([f64; 3], [f64; 3]) {
        let (mb, _) = self
            .world
            .multibody_joints
            .get(self.joints[0])
            .expect("invariant: the carrier joint lives as long as the mechanism");
        let mut q = [0.0; 3];
        let mut v = [0.0; 3];
        for k in 0..3 {
            let link = mb
                .link(self.links[k])
                .expect("invariant: the link ids were read from this multibody at build");
            q[k] = link.joint().coords()[3];
            v[k] = mb.joint_velocity(link)[0];
        }
        (q, v)
    }

    /// Advances one step and returns the new state.
    pub fn step(&mut self) -> MultibodyState {
        self.advance();
        self.state()
    }

    /// The arm body's motion after the last step, cheaply (no gear-law evaluation): B, the arm angle
    /// Φ, the velocity of B and the angular velocity, mechanism frame.
    pub fn arm_motion(&self) -> (DVec3, f64, DVec3, DVec3) {
        let rb = &self.world.bodies[self.arm];
        let pose = *rb.position();
        let x = pose.rotation * DVec3::X;
        let b = pose.translation;
        (b, x.y.atan2(x.x), rb.velocity_at_point(b), rb.angvel())
    }

    /// Advances one step: re-linearises the gear couplings, applies cam, soil and drive, steps rapier.
    pub fn advance(&mut self) {
        let dt = self.opts.dt;
        let (q, v) = self.coords();
        let qc = q[0];
        let dq = v[0] * dt;
        let (g_now, g_next, dq) = if dq.abs() > 1e-9 {
            (self.gear_law(qc), self.gear_law(qc + dq), dq)
        } else {
            let h = 1e-6;
            (self.gear_law(qc), self.gear_law(qc + h), h)
        };
        let ci = (g_next.0 - g_now.0) / dq;
        let cp = (g_next.1 - g_now.1) / dq;
        let phi = self.opts.start_angle + qc;
        let tc = self.ks.cam_torque(phi);
        let links = self.links;
        {
            let (mb, _) = self
                .world
                .multibody_joints
                .get_mut(self.joints[0])
                .expect("invariant: the carrier joint lives as long as the mechanism");
            mb.clear_dof_couplings();
            for (k, coeff, g) in [(1, ci, g_now.0), (2, cp, g_now.1)] {
                mb.add_dof_coupling(MultibodyDofCoupling {
                    link1: links[0],
                    dof1: 0,
                    axis1: 3,
                    link2: links[k],
                    dof2: 0,
                    axis2: 3,
                    coeff,
                    offset: g - coeff * qc,
                });
            }
        }
        // external loads: reset and set every step
        let arm_pose = *self.world.bodies[self.arm].position();
        let b = arm_pose.translation;
        let g = arm_pose.transform_point(self.arm_com);
        let l = self.load;
        {
            let rb = &mut self.world.bodies[self.arm];
            rb.reset_forces(true);
            rb.reset_torques(true);
            rb.add_force(l.force, true);
            rb.add_torque(
                l.torque_about_b + (b - g).cross(l.force) + DVec3::Z * tc,
                true,
            );
        }
        {
            let rb = &mut self.world.bodies[self.carrier];
            rb.reset_forces(true);
            rb.reset_torques(true);
            rb.add_torque(-DVec3::Z * tc, true);
        }
        self.world.step();
        self.time += dt;
        let impulse = self
            .world
            .impulse_joints
            .get(self.drive)
            .map(|j| j.data.motors[JointAxis::AngX as usize].impulse)
            .unwrap_or(0.0);
        self.drive_torque = -impulse / dt;
    }

    /// The state after the last step (at t = 0: the start state, drive torque 0).
    pub fn state(&self) -> MultibodyState {
        let (q, v) = self.coords();
        let (gi, gp) = self.gear_law(q[0]);
        let rb = &self.world.bodies[self.arm];
        let pose = *rb.position();
        let arm_angle = {
            let x = pose.rotation * DVec3::X;
            x.y.atan2(x.x)
        };
        let l = self.ks.train().params.arm_length;
        let b = pose.translation;
        let tip = b + pose.rotation * DVec3::new(l, 0.0, 0.0);
        let angvel = rb.angvel();
        let vb = rb.velocity_at_point(b);
        MultibodyState {
            time: self.time,
            carrier: self.opts.start_angle + q[0],
            carrier_speed: v[0],
            drive_torque: self.drive_torque,
            intermediate_rel: self.g0.0 + q[1],
            planet_rel: self.g0.1 + q[2],
            intermediate_rel_speed: v[1],
            planet_rel_speed: v[2],
            arm_angle,
            b,
            tip,
            arm_velocity: (vb, angvel),
            gear_residual: ((q[1] - gi).abs(), (q[2] - gp).abs()),
        }
    }
}
