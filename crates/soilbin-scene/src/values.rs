//! The schema's material and interaction values as the engine takes them. The rules of what is
//! physically possible live in the engine (`soilbin_dem::material`); an engine refusal comes back as
//! the field it names and the message to show there.

use crate::schema::{InteractionDef, MaterialDef};
use soilbin_dem::{DemError, Interaction, Material};

/// An engine refusal as (the field it names, the message to show there).
fn placed(e: DemError) -> (Option<&'static str>, String) {
    match e {
        DemError::Parameter(p) => (Some(p.field), p.expectation()),
        other => (None, other.to_string()),
    }
}

/// One material as the engine takes it; an error names the field (None: the whole entry).
pub fn material(m: &MaterialDef) -> Result<Material, (Option<&'static str>, String)> {
    match (m.youngs_modulus, m.shear_modulus) {
        (Some(e), None) => Material::new(m.density, e, m.poisson),
        (None, Some(g)) => Material::from_shear(m.density, g, m.poisson),
        _ => {
            return Err((
                None,
                "expected exactly one of youngs_modulus and shear_modulus".into(),
            ))
        }
    }
    .map_err(placed)
}

/// One interaction as the engine takes it, checked; an error names the field.
pub fn interaction(it: &InteractionDef) -> Result<Interaction, (Option<&'static str>, String)> {
    let i = Interaction {
        restitution: it.restitution,
        static_friction: it.static_friction,
        rolling_friction: it.rolling_friction,
        surface_energy: it.surface_energy,
    };
    i.validate("interaction").map_err(placed)?;
    Ok(i)
}
