//! The funnel trial's scene: the generator that turns a campaign's trial into a complete,
//! self-contained scene for one (surface energy, seed).
//!
//! The generated trial (all lengths from the campaign, z up, plate top at z = 0):
//! - `funnel`: a cone frustum from the outlet (diameter `outlet_diameter`, `outlet_height` above the
//!   plate) up to `top_diameter` at the wall half-angle, with a cylindrical `collar` above it that
//!   holds the fill (the spec's funnel holds ~2,000 spheres of 2.5 mm; the collar makes room for more);
//! - `gate`: a disc closing the outlet, which drops away at 2 m/s when the fill has settled
//!   (`settle_time`) and stops 0.4 m lower — out of the particles' way, which is what "removed" means;
//! - `plate`: a disc of `plate_diameter` at z = 0 (soil–wall interaction);
//! - `tray`: a floor 0.5 m below that catches what rolls off the plate, so every particle can come to
//!   rest for the stopping rule;
//! - the fill: `count` spheres of the campaign's radii inserted at t = 0 without overlap in the
//!   collar, settling into the closed funnel.

use super::file::{LoadedCampaign, TrialDef};
use super::radii::{max_radius, mean_cube};
use soilbin_scene::schema::{
    FactoryDef, GeometryDef, MotionDef, Output, RegionDef, Scene, ShapeDef, Time, UntilDef,
};

/// Random centres tried per sphere of the fill (the factory's default is 2,000).
pub const FILL_ATTEMPTS: u32 = 200_000;

/// The heights of the trial's parts (m): (outlet, funnel top, collar top).
pub fn trial_heights(t: &TrialDef) -> (f64, f64, f64) {
    let f = &t.funnel;
    let cone = 0.5 * (f.top_diameter - f.outlet_diameter) / f.half_angle_deg.to_radians().tan();
    let z0 = f.outlet_height;
    let r_max = max_radius(&t.radius);
    let collar = f.collar_height.unwrap_or_else(|| {
        let solid = t.count as f64 * 4.0 / 3.0 * std::f64::consts::PI * mean_cube(&t.radius);
        let r_fill = 0.5 * f.top_diameter - 1.5 * r_max;
        (solid / 0.25 / (std::f64::consts::PI * r_fill * r_fill) + 2.0 * r_max).max(0.05)
    });
    (z0, z0 + cone, z0 + cone + collar)
}

/// The scene of one trial: surface energy `gamma` (J/m²) on the soil's self-interaction, `seed`,
/// logging to `mcap`.
pub fn trial_scene(c: &LoadedCampaign, gamma: f64, seed: u64, mcap: &str) -> Scene {
    let t = &c.def.trial;
    let (_, z_top, z_collar) = trial_heights(t);
    let r_top = 0.5 * t.funnel.top_diameter;
    let r_max = max_radius(&t.radius);
    let interactions = c
        .interactions
        .iter()
        .map(|i| {
            let mut i = i.clone();
            if i.between.0 == t.soil && i.between.1 == t.soil {
                i.surface_energy = gamma;
            }
            i
        })
        .collect();
    let geometries = trial_geometries(t);
    let fill = FactoryDef {
        name: "fill".into(),
        material: t.soil.clone(),
        region: RegionDef::Cylinder {
            base: (0.0, 0.0, z_top + r_max),
            axis: (0.0, 0.0, 1.0),
            radius: r_top - 1.5 * r_max,
            height: z_collar - z_top - 2.0 * r_max,
        },
        radius: t.radius.clone(),
        count: Some(t.count),
        mass: None,
        start: 0.0,
        rate: None,
        mass_rate: None,
        velocity: (0.0, 0.0, 0.0),
        // the collar holds the fill at a solid fraction of 0.25, near random insertion's limit for
        // a ± 20 % spread: more tries than the default (2,000) for the last spheres, which moves no
        // fill that fitted with fewer (each sphere keeps the first free centre of its stream)
        attempts: Some(FILL_ATTEMPTS),
    };
    Scene {
        name: format!("{}-gamma{gamma:.4}-seed{seed}", c.def.name),
        seed,
        gravity: (0.0, 0.0, -9.81),
        time: Time {
            step: t.step,
            end: t.max_time,
            until: Some(rest_rule(t)),
        },
        materials: c.materials.clone(),
        interactions,
        particles: vec![],
        particle_files: vec![],
        factories: vec![fill],
        geometries,
        mechanism: None,
        start_from: None,
        includes: vec![],
        contact_model: t.contact_model,
        output: Output {
            mcap: mcap.into(),
            frame_every: t.frame_every,
            probe_every: Some(0.01),
            probes: vec![],
            checkpoint_every: None,
        },
    }
}

/// The spec's stopping rule as the trial's scene gives it: checked from 0.2 s after the gate opens,
/// the heap measured on the plate as the campaign's `measure` says.
pub fn rest_rule(t: &TrialDef) -> UntilDef {
    UntilDef::HeapAtRest {
        after: t.settle_time + 0.2,
        speed: t.stop.speed,
        angle_change_deg: t.stop.angle_change_deg,
        window: t.stop.window,
        check_every: t.stop.check_every,
        plate_z: 0.0,
        plate_radius: Some(0.5 * t.funnel.plate_diameter),
        bin_diameters: t.measure.bin_diameters,
        min_bins: t.measure.min_bins,
        min_r2: t.measure.min_r2,
        sectors: t.measure.sectors,
    }
}

/// The trial's walls: funnel, collar, the gate that drops away, the plate and the tray below.
fn trial_geometries(t: &TrialDef) -> Vec<GeometryDef> {
    let f = &t.funnel;
    let (z_out, z_top, z_collar) = trial_heights(t);
    let (r_out, r_top) = (0.5 * f.outlet_diameter, 0.5 * f.top_diameter);
    let r_max = max_radius(&t.radius);
    let wall = |name: &str, shape: ShapeDef, motion: MotionDef| GeometryDef {
        name: name.into(),
        material: t.wall_material.clone(),
        shape,
        motion,
        torque_point: None,
        per_triangle_forces: false,
    };
    let open_speed = 2.0;
    vec![
        wall(
            "funnel",
            ShapeDef::Cone {
                outlet_center: (0.0, 0.0, z_out),
                axis: (0.0, 0.0, 1.0),
                outlet_radius: r_out,
                top_radius: r_top,
                height: z_top - z_out,
            },
            MotionDef::Fixed,
        ),
        wall(
            "collar",
            ShapeDef::Cylinder {
                base: (0.0, 0.0, z_top),
                axis: (0.0, 0.0, 1.0),
                radius: r_top,
                height: z_collar - z_top,
                inside: true,
            },
            MotionDef::Fixed,
        ),
        wall(
            "gate",
            ShapeDef::Disc {
                center: (0.0, 0.0, z_out),
                normal: (0.0, 0.0, 1.0),
                radius: r_out + 4.0 * r_max,
                inner_radius: 0.0,
            },
            MotionDef::Prescribed {
                rotation_axis: None,
                rotation_center: (0.0, 0.0, 0.0),
                speed_rpm: 0.0,
                translation_velocity: (0.0, 0.0, -open_speed),
                start: t.settle_time,
                stop: Some(t.settle_time + 0.4 / open_speed),
            },
        ),
        wall(
            "plate",
            ShapeDef::Disc {
                center: (0.0, 0.0, 0.0),
                normal: (0.0, 0.0, 1.0),
                radius: 0.5 * f.plate_diameter,
                inner_radius: 0.0,
            },
            MotionDef::Fixed,
        ),
        wall(
            "tray",
            ShapeDef::Plane {
                point: (0.0, 0.0, -0.5),
                normal: (0.0, 0.0, 1.0),
            },
            MotionDef::Fixed,
        ),
    ]
}
