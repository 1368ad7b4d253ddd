//! The scene's materials and interactions into the engine's [`MaterialSet`]. The rules of what is
//! physically possible live once, in the engine (`soilbin_dem::material`); here the engine's error is
//! placed at the field it names.

use crate::error::{key, SceneError, Seg};
use crate::load::LoadedScene;
use crate::values::{interaction, material};
use soilbin_dem::{MaterialId, MaterialSet};
use std::collections::BTreeMap;

/// The scene's materials (ids in name order) and interactions.
pub struct Materials {
    /// The engine's set.
    pub set: MaterialSet,
    ids: BTreeMap<String, MaterialId>,
}

impl Materials {
    /// Builds the set; errors point at the material or interaction and its field.
    pub fn of(ls: &LoadedScene) -> Result<Materials, SceneError> {
        let s = &ls.scene;
        let mut set = MaterialSet::new();
        let mut ids = BTreeMap::new();
        for (name, m) in &s.materials {
            let here = [key("materials"), key(name)];
            let material = material(m).map_err(|(field, msg)| {
                let mut p = here.to_vec();
                p.extend(field.map(key));
                ls.err(&p, msg)
            })?;
            let id = set
                .add(name, material)
                .map_err(|e| ls.err(&here, e.to_string()))?;
            ids.insert(name.clone(), id);
        }
        if ids.is_empty() {
            return Err(ls.err(&[key("materials")], "expected at least one material"));
        }
        let mut m = Materials { set, ids };
        m.interactions(ls)?;
        Ok(m)
    }

    fn interactions(&mut self, ls: &LoadedScene) -> Result<(), SceneError> {
        let mut seen = BTreeMap::new();
        for (k, it) in ls.scene.interactions.iter().enumerate() {
            let here = vec![key("interactions"), Seg::Index(k)];
            let field = |f: &str| {
                let mut p = here.clone();
                p.push(key(f));
                p
            };
            let a = self.id(ls, field("between"), &it.between.0)?;
            let b = self.id(ls, field("between"), &it.between.1)?;
            let pair = (a.0.min(b.0), a.0.max(b.0));
            if let Some(first) = seen.insert(pair, k) {
                return Err(ls.err(
                    &here,
                    format!(
                        "the pair (\"{}\", \"{}\") is already given by interactions[{first}]",
                        it.between.0, it.between.1
                    ),
                ));
            }
            let i = interaction(it).map_err(|(f, msg)| {
                let mut p = here.clone();
                p.extend(f.map(key));
                ls.err(&p, msg)
            })?;
            self.set
                .set_interaction(a, b, i)
                .map_err(|e| ls.err(&here, e.to_string()))?;
        }
        Ok(())
    }

    /// The id of material `name`, or an error at `path` listing the materials there are.
    pub fn id(
        &self,
        ls: &LoadedScene,
        path: Vec<Seg>,
        name: &str,
    ) -> Result<MaterialId, SceneError> {
        self.ids.get(name).copied().ok_or_else(|| {
            let known: Vec<&str> = self.ids.keys().map(String::as_str).collect();
            ls.err(
                &path,
                format!("expected one of the materials {known:?}, found \"{name}\""),
            )
        })
    }

    /// Material names by id.
    pub fn names(&self) -> Vec<String> {
        (0..self.set.len())
            .map(|i| {
                self.set
                    .name(MaterialId(i as u16))
                    .unwrap_or("?")
                    .to_string()
            })
            .collect()
    }
}
