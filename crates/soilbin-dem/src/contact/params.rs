//! The per-pair contact parameters: two materials and their interaction mixed once at load into a
//! materials × materials table (contact-model.md §1.1), with the normal sub-model chosen here — JKR
//! with its constants where the surface energy is positive, Hertz otherwise.

use super::jkr::JkrConstants;
use super::NormalModel;
use crate::error::{DemError, DemResult};
use crate::material::{
    effective_shear, effective_youngs, restitution_beta, Interaction, Material, MaterialSet,
};
use serde::{Deserialize, Serialize};

/// √(5/6), the factor of the EDEM / LIGGGHTS damping coefficient.
const SQRT_5_6: f64 = 0.912_870_929_175_276_9;

/// Mixed, immutable contact parameters of one pair of materials, computed once at load.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairParams {
    /// Effective Young's modulus E* (Pa).
    pub e_star: f64,
    /// Effective shear modulus G* (Pa).
    pub g_star: f64,
    /// Damping factor c = −2√(5/6) β ≥ 0, so that η = c √(S m*).
    pub damping: f64,
    /// Static friction μ_s.
    pub friction: f64,
    /// Rolling friction μ_r.
    pub rolling_friction: f64,
    /// The restitution the damping was made from.
    pub restitution: f64,
    /// Derived: c √(2E*), so that the normal dashpot is η_n = c √(S_n m*) = this × √(a m*).
    pub normal_damping_per_root: f64,
    /// Derived: c √(8G*), so that the tangential dashpot is η_t = c √(S_t m*) = this × √(a m*).
    pub tangential_damping_per_root: f64,
    /// The normal elastic sub-model, chosen here once: JKR (with its constants) where the
    /// interaction has a surface energy, Hertz otherwise.
    pub normal: NormalModel,
}

impl PairParams {
    /// Mixes two materials with their interaction (and derives the per-contact constants once).
    pub fn mix(a: &Material, b: &Material, inter: &Interaction) -> Self {
        let e_star = effective_youngs(a, b);
        let g_star = effective_shear(a, b);
        let damping = -2.0 * SQRT_5_6 * restitution_beta(inter.restitution);
        let normal = if inter.surface_energy > 0.0 {
            NormalModel::Jkr(JkrConstants::new(inter.surface_energy, e_star))
        } else {
            NormalModel::Hertz
        };
        PairParams {
            e_star,
            g_star,
            damping,
            friction: inter.static_friction,
            rolling_friction: inter.rolling_friction,
            restitution: inter.restitution,
            normal_damping_per_root: damping * (2.0 * e_star).sqrt(),
            tangential_damping_per_root: damping * (8.0 * g_star).sqrt(),
            normal,
        }
    }

    /// Surface energy γ of the pair (J/m², per surface); 0 for Hertz.
    pub fn surface_energy(&self) -> f64 {
        match self.normal {
            NormalModel::Hertz => 0.0,
            NormalModel::Jkr(j) => j.surface_energy,
        }
    }
}

impl MaterialSet {
    /// Mixes every pair into a table; `used[k]` says whether material k is in use, and every pair of
    /// used materials must have an interaction.
    pub fn mix(&self, used: &[bool]) -> DemResult<PairTable> {
        self.mix_for(used, &[])
    }

    /// Mixes every pair into a table; a pair needs an interaction when it can touch: both materials in
    /// use and at least one of them a particle material (`particle[k]`); two materials used only by
    /// walls (`wall[k]`) never meet.
    pub fn mix_for(&self, particle: &[bool], wall: &[bool]) -> DemResult<PairTable> {
        let is = |v: &[bool], k: usize| v.get(k).copied().unwrap_or(false);
        let n = self.materials.len();
        let mut params = vec![None; n * n];
        for a in 0..n {
            for b in 0..n {
                match self.interactions[a * n + b] {
                    Some(inter) => {
                        params[a * n + b] = Some(PairParams::mix(
                            &self.materials[a],
                            &self.materials[b],
                            &inter,
                        ))
                    }
                    None if (is(particle, a) || is(wall, a))
                        && (is(particle, b) || is(wall, b))
                        && (is(particle, a) || is(particle, b)) =>
                    {
                        return Err(DemError::MissingInteraction {
                            a: a.min(b),
                            b: a.max(b),
                        })
                    }
                    None => {}
                }
            }
        }
        let filled = params
            .into_iter()
            .map(|p| {
                p.unwrap_or(PairParams::mix(
                    &Material::rigid(0.0),
                    &Material::rigid(0.0),
                    &Interaction::elastic(),
                ))
            })
            .collect();
        Ok(PairTable { n, params: filled })
    }
}

/// Materials × materials table of mixed [`PairParams`], built once at load.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PairTable {
    n: usize,
    params: Vec<PairParams>,
}

impl PairTable {
    /// Parameters of the pair (a, b).
    #[inline(always)]
    pub fn get(&self, a: u16, b: u16) -> &PairParams {
        &self.params[a as usize * self.n + b as usize]
    }

    /// Number of materials.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True when the table is empty.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Iterates over every defined entry.
    pub fn iter(&self) -> impl Iterator<Item = &PairParams> {
        self.params.iter()
    }
}
