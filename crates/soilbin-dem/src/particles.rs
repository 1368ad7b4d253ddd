//! Particle storage, structure of arrays. Spheres: mass m = (4/3)πR³ρ, inertia I = (2/5) m R².
//!
//! The engine reorders these arrays spatially at neighbour rebuilds; `id` is the stable identity a
//! particle keeps for life (scene order), and every output is keyed by it.

use crate::error::{DemError, DemResult};
use crate::material::{MaterialId, MaterialSet};
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// A particle to add to a model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ParticleSpec {
    /// Material handle.
    pub material: MaterialId,
    /// Radius R (m).
    pub radius: f64,
    /// Centre position (m).
    pub position: DVec3,
    /// Velocity (m/s).
    pub velocity: DVec3,
    /// Angular velocity (rad/s).
    pub angular_velocity: DVec3,
}

impl ParticleSpec {
    /// A particle at rest.
    pub fn at_rest(material: MaterialId, radius: f64, position: DVec3) -> Self {
        ParticleSpec {
            material,
            radius,
            position,
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
        }
    }
}

/// The buffers [`Particles::permute`] reorders through: one of each element type, reused for every
/// array of that type.
#[derive(Debug, Clone, Default)]
pub(crate) struct PermuteScratch {
    vectors: Vec<DVec3>,
    scalars: Vec<f64>,
    ids: Vec<u32>,
    materials: Vec<u16>,
}

impl PermuteScratch {
    /// Bytes held, from the capacities.
    pub(crate) fn bytes(&self) -> usize {
        use std::mem::size_of;
        self.vectors.capacity() * size_of::<DVec3>()
            + self.scalars.capacity() * size_of::<f64>()
            + self.ids.capacity() * size_of::<u32>()
            + self.materials.capacity() * size_of::<u16>()
    }
}

/// All particles, one array per quantity.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Particles {
    /// Stable id (insertion order).
    pub id: Vec<u32>,
    /// Centre positions x (m).
    pub position: Vec<DVec3>,
    /// Velocities v (m/s); between the two half kicks of a step these are v^{n+½}.
    pub velocity: Vec<DVec3>,
    /// Angular velocities ω (rad/s).
    pub angular_velocity: Vec<DVec3>,
    /// Radii R (m).
    pub radius: Vec<f64>,
    /// 1/m (1/kg).
    pub inv_mass: Vec<f64>,
    /// 1/I (1/(kg·m²)).
    pub inv_inertia: Vec<f64>,
    /// Material index.
    pub material: Vec<u16>,
    /// Total force of the last evaluation (N).
    pub force: Vec<DVec3>,
    /// Total torque of the last evaluation (N·m).
    pub torque: Vec<DVec3>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Appends a validated particle; its id is the current count.
    pub fn push(&mut self, spec: &ParticleSpec, materials: &MaterialSet) -> DemResult<u32> {
        let mat = materials.get(spec.material).ok_or(DemError::UnknownIndex {
            what: "material",
            index: spec.material.0 as usize,
            len: materials.len(),
        })?;
        let id = self.len() as u32;
        let bad = |field: &str, value: f64, reason: &str| DemError::InvalidParameter {
            what: format!("particle {id} {field}"),
            value,
            reason: reason.into(),
        };
        if !(spec.radius > 0.0 && spec.radius.is_finite()) {
            return Err(bad(
                "radius",
                spec.radius,
                "radius must be positive and finite (m)",
            ));
        }
        if !mat.density.is_finite() {
            return Err(bad(
                "density",
                mat.density,
                "a particle cannot be made of a rigid (infinite-density) material",
            ));
        }
        for (name, v) in [
            ("position", spec.position),
            ("velocity", spec.velocity),
            ("angular_velocity", spec.angular_velocity),
        ] {
            if !v.is_finite() {
                return Err(bad(name, f64::NAN, "must be finite"));
            }
        }
        let mass = 4.0 / 3.0 * std::f64::consts::PI * spec.radius.powi(3) * mat.density;
        self.id.push(id);
        self.position.push(spec.position);
        self.velocity.push(spec.velocity);
        self.angular_velocity.push(spec.angular_velocity);
        self.radius.push(spec.radius);
        self.inv_mass.push(1.0 / mass);
        self.inv_inertia
            .push(1.0 / (0.4 * mass * spec.radius * spec.radius));
        self.material.push(spec.material.0);
        self.force.push(DVec3::ZERO);
        self.torque.push(DVec3::ZERO);
        Ok(id)
    }

    /// Mass of particle at index `i` (kg).
    pub fn mass(&self, i: usize) -> f64 {
        1.0 / self.inv_mass[i]
    }

    /// Moment of inertia of particle at index `i` (kg·m²).
    pub fn inertia(&self, i: usize) -> f64 {
        1.0 / self.inv_inertia[i]
    }

    /// Array index of the particle with stable id `id` (O(N); use [`Particles::index_map`] for many).
    pub fn index_of(&self, id: u32) -> Option<usize> {
        self.id.iter().position(|&x| x == id)
    }

    /// Map id → array index.
    pub fn index_map(&self) -> Vec<u32> {
        let mut map = vec![u32::MAX; self.len()];
        for (k, &id) in self.id.iter().enumerate() {
            if (id as usize) < map.len() {
                map[id as usize] = k as u32;
            }
        }
        map
    }

    /// Reorders every array so that new index k holds old index `perm[k]`; `scratch` is reused
    /// (one buffer a type, not a second copy of every array).
    pub(crate) fn permute(&mut self, perm: &[u32], scratch: &mut PermuteScratch) {
        fn apply<T: Copy>(src: &mut Vec<T>, dst: &mut Vec<T>, perm: &[u32]) {
            dst.clear();
            dst.extend(perm.iter().map(|&p| src[p as usize]));
            std::mem::swap(src, dst);
        }
        let v = &mut scratch.vectors;
        apply(&mut self.position, v, perm);
        apply(&mut self.velocity, v, perm);
        apply(&mut self.angular_velocity, v, perm);
        apply(&mut self.force, v, perm);
        apply(&mut self.torque, v, perm);
        let s = &mut scratch.scalars;
        apply(&mut self.radius, s, perm);
        apply(&mut self.inv_mass, s, perm);
        apply(&mut self.inv_inertia, s, perm);
        apply(&mut self.id, &mut scratch.ids, perm);
        apply(&mut self.material, &mut scratch.materials, perm);
    }

    /// Gives back what the arrays hold beyond their length (after a state is decoded).
    pub fn shrink_to_fit(&mut self) {
        self.id.shrink_to_fit();
        for v in [
            &mut self.position,
            &mut self.velocity,
            &mut self.angular_velocity,
            &mut self.force,
            &mut self.torque,
        ] {
            v.shrink_to_fit();
        }
        for v in [&mut self.radius, &mut self.inv_mass, &mut self.inv_inertia] {
            v.shrink_to_fit();
        }
        self.material.shrink_to_fit();
    }

    /// Bytes held per particle by these arrays.
    pub fn bytes_per_particle() -> usize {
        4 + 3 * 24 + 3 * 8 + 2 + 2 * 24
    }
}
