//! Reading a scene file: its text, the parsed scene and the material files it includes, merged and
//! checked in their own files.

use crate::error::{key, SceneError, Seg};
use crate::parse::{parse, parse_as};
use crate::schema::{MadeBy, MaterialsFile, Scene};
use crate::values::{interaction, material};
use std::path::{Path, PathBuf};

/// A scene as read from its file.
#[derive(Debug, Clone)]
pub struct LoadedScene {
    /// The file.
    pub path: PathBuf,
    /// Its text, as read.
    pub text: String,
    /// The parsed scene, with its includes merged in.
    pub scene: Scene,
    /// The scene text followed by every included file (what the log's metadata records).
    pub expanded: String,
}

impl LoadedScene {
    /// The folder relative paths in the scene are taken from.
    pub fn dir(&self) -> PathBuf {
        self.path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default()
    }
    /// A path written in the scene, resolved against the scene's folder.
    pub fn resolve(&self, p: &str) -> PathBuf {
        let p = Path::new(p);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.dir().join(p)
        }
    }
    /// An error at the field `path` of this scene's file.
    pub fn err(&self, path: &[Seg], msg: impl Into<String>) -> SceneError {
        SceneError::at(&self.path, &self.text, path, msg)
    }
}

/// Reads and parses a scene file.
pub fn load(path: &Path) -> Result<LoadedScene, SceneError> {
    let text = crate::files::read_text(path).map_err(|e| SceneError {
        file: path.to_path_buf(),
        line: 0,
        column: 0,
        path: String::new(),
        message: format!("cannot read the scene file: {e}"),
        source_line: None,
    })?;
    let mut scene = parse(path, &text)?;
    let mut expanded = text.clone();
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    for (k, inc) in scene.includes.clone().iter().enumerate() {
        let here = [key("includes"), Seg::Index(k)];
        let file = if Path::new(inc).is_absolute() {
            PathBuf::from(inc)
        } else {
            dir.join(inc)
        };
        let inc_text = crate::files::read_text(&file).map_err(|e| {
            SceneError::at(
                path,
                &text,
                &here,
                format!("cannot read the included file {}: {e}", file.display()),
            )
        })?;
        let mf: MaterialsFile = parse_as(&file, &inc_text)?;
        for (name, m) in &mf.materials {
            if let Err((field, msg)) = material(m) {
                let mut p = vec![key("materials"), key(name)];
                p.extend(field.map(key));
                return Err(SceneError::at(&file, &inc_text, &p, msg));
            }
            if scene.materials.contains_key(name) {
                return Err(SceneError::at(
                    path,
                    &text,
                    &here,
                    format!(
                        "material \"{name}\" is defined both here and in {}",
                        file.display()
                    ),
                ));
            }
            scene.materials.insert(name.clone(), m.clone());
        }
        for (j, it) in mf.interactions.iter().enumerate() {
            if let Err((field, msg)) = interaction(it) {
                let mut p = vec![key("interactions"), Seg::Index(j)];
                p.extend(field.map(key));
                return Err(SceneError::at(&file, &inc_text, &p, msg));
            }
            scene.interactions.push(it.clone());
        }
        expanded.push_str(&format!("{INCLUDED_FROM}{} ----\n", file.display()));
        expanded.push_str(&inc_text);
    }
    Ok(LoadedScene {
        path: path.to_path_buf(),
        text,
        scene,
        expanded,
    })
}

/// What separates a scene's text from each included file's in [`LoadedScene::expanded`] (followed by
/// the file's path and ` ----`).
const INCLUDED_FROM: &str = "\n// ---- included from ";

/// The scene a log records: its [`LoadedScene::expanded`] text — the scene's own, then each included
/// material file's after a marker line — parsed back into one scene, the included materials and
/// interactions merged into it as [`load`] merges them (no file is read). `path` names the log in
/// errors.
pub fn parse_expanded(path: &Path, expanded: &str) -> Result<Scene, SceneError> {
    let mut parts = expanded.split(INCLUDED_FROM);
    let mut scene: Scene = parse(path, parts.next().unwrap_or_default())?;
    for part in parts {
        // the marker's line ends with the file's path and " ----"
        let body = part.split_once('\n').map_or("", |(_, rest)| rest);
        let mf: MaterialsFile = parse_as(path, body)?;
        for (name, m) in mf.materials {
            scene.materials.entry(name).or_insert(m);
        }
        scene.interactions.extend(mf.interactions);
    }
    Ok(scene)
}

/// The warning for a calibrated file made under other physics than this build's: another physics
/// revision where the file records one (`soilbin_dem::PHYSICS_REVISION`), else, for files that do
/// not, another version or commit.
fn provenance_warning(file: &Path, m: &MadeBy) -> Option<String> {
    let here = env!("CARGO_PKG_VERSION");
    let commit = crate::GIT_COMMIT;
    let made = format!(
        "soilbin {}{}",
        m.version,
        m.git_commit
            .as_ref()
            .map(|c| format!(" ({c})"))
            .unwrap_or_default()
    );
    let this = format!(
        "soilbin {here}{}",
        commit.map(|c| format!(" ({c})")).unwrap_or_default()
    );
    let revision = soilbin_dem::PHYSICS_REVISION;
    match m.physics_revision {
        Some(r) if r == revision => None,
        Some(r) => Some(format!(
            "{} was calibrated under physics revision {r} ({made}) and this build computes revision \
             {revision} ({this}): the calibrated values may not hold",
            file.display()
        )),
        None if m.version != here
            || (commit.is_some() && m.git_commit.is_some() && m.git_commit.as_deref() != commit) =>
        {
            Some(format!(
                "{} was calibrated with {made} and this is {this}, and the file records no physics \
                 revision to tell whether their physics agree: the calibrated values may not hold",
                file.display()
            ))
        }
        None => None,
    }
}

/// Warnings for the scene's included material files made by a calibration with another engine
/// version or other contact-law options than this scene runs with.
pub fn include_warnings(ls: &LoadedScene) -> Vec<String> {
    let mut out = Vec::new();
    for inc in &ls.scene.includes {
        let file = ls.resolve(inc);
        let Ok(text) = crate::files::read_text(&file) else {
            continue;
        };
        let Ok(mf) = parse_as::<MaterialsFile>(&file, &text) else {
            continue;
        };
        let Some(m) = mf.made_by else { continue };
        if let Some(w) = provenance_warning(&file, &m) {
            out.push(w);
        }
        if m.contact_model != ls.scene.contact_model {
            out.push(format!(
                "{} was calibrated with contact-law options {:?} and this scene runs with {:?}: the calibrated values may not hold",
                file.display(),
                m.contact_model,
                ls.scene.contact_model
            ));
        }
    }
    out
}
