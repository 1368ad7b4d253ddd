//! Materials, interactions and the mixing rules of moduli and restitution; the per-pair contact
//! parameters they mix into are `contact::params`.
//!
//! Mixing (contact-model.md §1.1, EDEM "Hertz-Mindlin (no slip)", LIGGGHTS `global_properties.cpp`):
//! - 1/E* = (1−ν_i²)/E_i + (1−ν_j²)/E_j
//! - 1/G* = 2(2−ν_i)(1+ν_i)/E_i + 2(2−ν_j)(1+ν_j)/E_j
//! - β = ln e / √(ln² e + π²)
//!
//! Walls mix exactly like particles: a wall has its own material (a rigid wall has E = ∞).
//! Radius and mass mixing (R*, m*) depend on the pair and are done in the contact kernel.

use crate::error::{DemError, DemResult, ParameterError};
use serde::{Deserialize, Serialize};

/// An elastic solid: density, Young's modulus and Poisson ratio (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Density ρ (kg/m³).
    pub density: f64,
    /// Young's modulus E (Pa); `f64::INFINITY` for a rigid wall.
    pub youngs_modulus: f64,
    /// Poisson ratio ν (−1 < ν < 0.5).
    pub poisson: f64,
}

impl Material {
    /// A material from density, Young's modulus and Poisson ratio, validated.
    pub fn new(density: f64, youngs_modulus: f64, poisson: f64) -> DemResult<Self> {
        let m = Material {
            density,
            youngs_modulus,
            poisson,
        };
        m.validate("material")?;
        Ok(m)
    }

    /// A material from density, shear modulus G and Poisson ratio (EDEM's inputs): E = 2G(1+ν).
    pub fn from_shear(density: f64, shear_modulus: f64, poisson: f64) -> DemResult<Self> {
        if shear_modulus.is_nan() || shear_modulus <= 0.0 {
            return Err(parameter(
                "material",
                "shear_modulus",
                shear_modulus,
                "a positive shear modulus (Pa)",
            ));
        }
        Self::new(density, 2.0 * shear_modulus * (1.0 + poisson), poisson)
    }

    /// A rigid material (E = ∞) for walls: the wall side contributes nothing to 1/E*, 1/G*.
    pub fn rigid(poisson: f64) -> Self {
        Material {
            density: f64::INFINITY,
            youngs_modulus: f64::INFINITY,
            poisson,
        }
    }

    /// Shear modulus G = E / (2(1+ν)).
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson))
    }

    /// Checks that the values are physically possible; `owner` names the material in the message.
    /// Density and Young's modulus positive (∞ for a rigid wall, [`Material::rigid`]), a Poisson's
    /// ratio inside the range of a stable isotropic solid.
    pub fn validate(&self, owner: &str) -> DemResult<()> {
        if self.density.is_nan() || self.density <= 0.0 {
            return Err(parameter(
                owner,
                "density",
                self.density,
                "a positive density (kg/m³)",
            ));
        }
        if self.youngs_modulus.is_nan() || self.youngs_modulus <= 0.0 {
            return Err(parameter(
                owner,
                "youngs_modulus",
                self.youngs_modulus,
                "a positive Young's modulus (Pa)",
            ));
        }
        if !(self.poisson > -1.0 && self.poisson < 0.5) {
            return Err(parameter(
                owner,
                "poisson",
                self.poisson,
                "a Poisson's ratio in (−1, 0.5) (a stable isotropic solid)",
            ));
        }
        Ok(())
    }
}

fn parameter(owner: &str, field: &'static str, value: f64, expected: &'static str) -> DemError {
    DemError::Parameter(ParameterError {
        owner: owner.to_string(),
        field,
        value,
        expected,
    })
}

/// Contact properties of a pair of materials (EDEM's "interaction" inputs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interaction {
    /// Coefficient of restitution e, 0 < e ≤ 1.
    pub restitution: f64,
    /// Coefficient of static (sliding) friction μ_s ≥ 0.
    pub static_friction: f64,
    /// Coefficient of rolling friction μ_r ≥ 0 (EDEM convention: lever = distance centre–contact).
    pub rolling_friction: f64,
    /// JKR surface energy γ (J/m²) per surface, EDEM / LAMMPS convention (work of adhesion w = 2γ);
    /// 0 = plain Hertz–Mindlin.
    pub surface_energy: f64,
}

impl Interaction {
    /// A frictionless, elastic, non-cohesive interaction.
    pub fn elastic() -> Self {
        Interaction {
            restitution: 1.0,
            static_friction: 0.0,
            rolling_friction: 0.0,
            surface_energy: 0.0,
        }
    }

    /// Checks that the values are physically possible: a restitution of 0 would need infinite
    /// damping and one above 1 creates energy; friction and surface energy are finite and ≥ 0.
    pub fn validate(&self, owner: &str) -> DemResult<()> {
        if !(self.restitution > 0.0 && self.restitution <= 1.0) {
            return Err(parameter(
                owner,
                "restitution",
                self.restitution,
                "a coefficient of restitution in (0, 1]",
            ));
        }
        for (field, value, expected) in [
            (
                "static_friction",
                self.static_friction,
                "a finite friction coefficient ≥ 0",
            ),
            (
                "rolling_friction",
                self.rolling_friction,
                "a finite rolling friction coefficient ≥ 0",
            ),
            (
                "surface_energy",
                self.surface_energy,
                "a finite surface energy ≥ 0 (J/m²)",
            ),
        ] {
            if !(value >= 0.0 && value.is_finite()) {
                return Err(parameter(owner, field, value, expected));
            }
        }
        Ok(())
    }
}

/// Effective Young's modulus E* of two materials (contact-model.md §1.1).
pub fn effective_youngs(a: &Material, b: &Material) -> f64 {
    1.0 / ((1.0 - a.poisson * a.poisson) / a.youngs_modulus
        + (1.0 - b.poisson * b.poisson) / b.youngs_modulus)
}

/// Effective shear modulus G* of two materials (contact-model.md §1.1).
pub fn effective_shear(a: &Material, b: &Material) -> f64 {
    let term = |m: &Material| 2.0 * (2.0 - m.poisson) * (1.0 + m.poisson) / m.youngs_modulus;
    1.0 / (term(a) + term(b))
}

/// β = ln e / √(ln² e + π²), negative for e < 1, zero for e = 1.
pub fn restitution_beta(restitution: f64) -> f64 {
    let ln_e = restitution.ln();
    ln_e / (ln_e * ln_e + std::f64::consts::PI * std::f64::consts::PI).sqrt()
}

/// Effective radius R* = R_i R_j / (R_i + R_j); for a wall pass `f64::INFINITY` as `r_j` to get R_i.
pub fn effective_radius(r_i: f64, r_j: f64) -> f64 {
    1.0 / (1.0 / r_i + 1.0 / r_j)
}

/// Effective mass m* from inverse masses (a wall has inverse mass 0).
pub fn effective_mass(inv_m_i: f64, inv_m_j: f64) -> f64 {
    1.0 / (inv_m_i + inv_m_j)
}

/// Handle of a material in a [`MaterialSet`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct MaterialId(pub u16);

/// The materials of a model and the interactions between them.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct MaterialSet {
    pub(crate) materials: Vec<Material>,
    names: Vec<String>,
    /// Full n × n storage of interactions (symmetric), `None` where not defined.
    pub(crate) interactions: Vec<Option<Interaction>>,
}

impl MaterialSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a material and returns its handle.
    pub fn add(&mut self, name: &str, material: Material) -> DemResult<MaterialId> {
        material.validate(&format!("material \"{name}\""))?;
        if self.materials.len() >= u16::MAX as usize {
            return Err(DemError::InvalidParameter {
                what: "material count".into(),
                value: self.materials.len() as f64,
                reason: "at most 65535 materials".into(),
            });
        }
        let n_old = self.materials.len();
        self.materials.push(material);
        self.names.push(name.to_string());
        let n = n_old + 1;
        let mut table = vec![None; n * n];
        for a in 0..n_old {
            for b in 0..n_old {
                table[a * n + b] = self.interactions[a * n_old + b];
            }
        }
        self.interactions = table;
        Ok(MaterialId(n_old as u16))
    }

    /// Defines (or replaces) the interaction between two materials (unordered).
    pub fn set_interaction(
        &mut self,
        a: MaterialId,
        b: MaterialId,
        inter: Interaction,
    ) -> DemResult<()> {
        let n = self.materials.len();
        for id in [a, b] {
            if id.0 as usize >= n {
                return Err(DemError::UnknownIndex {
                    what: "material",
                    index: id.0 as usize,
                    len: n,
                });
            }
        }
        inter.validate(&format!(
            "interaction (\"{}\", \"{}\")",
            self.names[a.0 as usize], self.names[b.0 as usize]
        ))?;
        self.interactions[a.0 as usize * n + b.0 as usize] = Some(inter);
        self.interactions[b.0 as usize * n + a.0 as usize] = Some(inter);
        Ok(())
    }

    /// Number of materials.
    pub fn len(&self) -> usize {
        self.materials.len()
    }

    /// True when no material is defined.
    pub fn is_empty(&self) -> bool {
        self.materials.is_empty()
    }

    /// The material behind a handle.
    pub fn get(&self, id: MaterialId) -> Option<&Material> {
        self.materials.get(id.0 as usize)
    }

    /// The name a material was added with.
    pub fn name(&self, id: MaterialId) -> Option<&str> {
        self.names.get(id.0 as usize).map(|s| s.as_str())
    }

    /// The interaction between two materials, if defined.
    pub fn interaction(&self, a: MaterialId, b: MaterialId) -> Option<Interaction> {
        let n = self.materials.len();
        self.interactions
            .get(a.0 as usize * n + b.0 as usize)
            .copied()
            .flatten()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shear_and_youngs_are_consistent() {
        let m = Material::from_shear(2650.0, 1.0e7, 0.3).unwrap();
        assert!((m.youngs_modulus - 2.6e7).abs() < 1e-6);
        assert!((m.shear_modulus() - 1.0e7).abs() < 1e-6);
    }

    #[test]
    fn mixing_of_equal_materials_matches_the_peers_table() {
        // peers/README.md: E = 2.6e7, ν = 0.3 ⇒ E* = 1.4286e7 Pa, G* = 2.941e6 Pa for equal spheres.
        let m = Material::new(2650.0, 2.6e7, 0.3).unwrap();
        assert!((effective_youngs(&m, &m) / 1.428_571_4e7 - 1.0).abs() < 1e-6);
        assert!((effective_shear(&m, &m) / 2.941_176_5e6 - 1.0).abs() < 1e-6);
    }

    #[test]
    fn rigid_wall_gives_e_over_one_minus_nu_squared() {
        let m = Material::new(2699.0, 7.0e10, 0.33).unwrap();
        let w = Material::rigid(0.25);
        assert!((effective_youngs(&m, &w) - 7.0e10 / (1.0 - 0.33 * 0.33)).abs() < 1.0);
    }

    #[test]
    fn beta_is_zero_for_elastic_and_negative_below() {
        assert_eq!(restitution_beta(1.0), 0.0);
        let b = restitution_beta(0.5);
        assert!(b < 0.0);
        // α = √5 |β| = 0.4818 at e = 0.5 (peers/README.md §1).
        assert!(((5.0f64).sqrt() * b.abs() - 0.4818).abs() < 1e-4);
    }

    #[test]
    fn impossible_values_are_refused_with_reason() {
        let e = Material::new(2650.0, 2.6e7, 0.5).unwrap_err();
        assert!(e.to_string().contains("Poisson"), "{e}");
        let mut set = MaterialSet::new();
        let a = set
            .add("soil", Material::new(2650.0, 2.6e7, 0.3).unwrap())
            .unwrap();
        let bad = Interaction {
            restitution: 0.0,
            ..Interaction::elastic()
        };
        let e = set.set_interaction(a, a, bad).unwrap_err();
        assert!(e.to_string().contains("restitution"), "{e}");
    }

    #[test]
    fn missing_interaction_is_an_error() {
        let mut set = MaterialSet::new();
        let a = set
            .add("a", Material::new(1000.0, 1e7, 0.3).unwrap())
            .unwrap();
        let b = set
            .add("b", Material::new(1000.0, 1e7, 0.3).unwrap())
            .unwrap();
        set.set_interaction(a, a, Interaction::elastic()).unwrap();
        assert!(matches!(
            set.mix(&[true, true]),
            Err(DemError::MissingInteraction { a: 0, b: 1 })
        ));
        set.set_interaction(a, b, Interaction::elastic()).unwrap();
        set.set_interaction(b, b, Interaction::elastic()).unwrap();
        assert!(set.mix(&[true, true]).is_ok());
    }
}
