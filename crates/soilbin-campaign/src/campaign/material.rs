//! The calibrated material file: the first trial's materials and interactions with the calibrated
//! values set, and who made it (version, commit, contact-law options), for scenes to include.

use super::file::CampaignFile;
use crate::error::PlanError;
use soilbin_scene::schema::{MadeBy, MaterialsFile};
use std::path::Path;

/// The first trial's materials and interactions with the calibrated values set, as a material file
/// that scenes include, with who made it.
pub fn material_file(
    c: &CampaignFile,
    values: &[f64],
    first_scene: &Path,
) -> Result<String, PlanError> {
    let mut scene = soilbin_scene::load(first_scene)
        .map_err(|e| PlanError::Trial("0000".into(), Box::new(e)))?
        .scene;
    for (q, v) in c.parameters.iter().zip(values) {
        soilbin_scene::paths::set(&mut scene, &q.path, *v)
            .map_err(|e| PlanError::Log(e.to_string()))?;
    }
    let file = MaterialsFile {
        materials: scene.materials.clone(),
        interactions: scene.interactions.clone(),
        made_by: Some(MadeBy {
            version: env!("CARGO_PKG_VERSION").into(),
            git_commit: soilbin_scene::GIT_COMMIT.map(str::to_string),
            physics_revision: Some(soilbin_dem::PHYSICS_REVISION),
            contact_model: scene.contact_model,
            by: format!("soilbin campaign analyse ({})", c.name),
        }),
    };
    let pretty = ron::ser::PrettyConfig::default().struct_names(true);
    let body =
        ron::ser::to_string_pretty(&file, pretty).map_err(|e| PlanError::Log(e.to_string()))?;
    let values: Vec<String> = c
        .parameters
        .iter()
        .zip(values)
        .map(|(q, v)| format!("{} = {v}", q.label()))
        .collect();
    Ok(format!(
        "// Calibrated by campaign {}: {}.\n{body}\n",
        c.name,
        values.join(", ")
    ))
}
