//! RON text into the schema, with spans and field paths in every error: the only place a scene,
//! material or campaign file is parsed.

use crate::error::SceneError;
use crate::schema::Scene;
use std::path::Path;

/// Parses scene text; `path` names it in errors.
pub fn parse(path: &Path, text: &str) -> Result<Scene, SceneError> {
    parse_as(path, text)
}

/// Parses RON text into any schema type, with spans and field paths in errors.
pub fn parse_as<T: serde::de::DeserializeOwned>(path: &Path, text: &str) -> Result<T, SceneError> {
    let options = ron::Options::default().with_default_extension(
        // implicit_some only: unwrap_variant_newtypes would read the spec's `Some(Mechanism(...))`
        // as a struct with a field named Mechanism
        ron::extensions::Extensions::IMPLICIT_SOME,
    );
    let spanned = |e: ron::error::SpannedError, field: String| SceneError {
        file: path.to_path_buf(),
        line: e.span.start.line,
        column: e.span.start.col,
        path: field,
        message: e.code.to_string(),
        source_line: text
            .lines()
            .nth(e.span.start.line.saturating_sub(1))
            .map(str::to_string),
    };
    let mut de = ron::Deserializer::from_str_with_options(text, &options)
        .map_err(|e| spanned(e, "".into()))?;
    let scene: T = match serde_path_to_error::deserialize(&mut de) {
        Ok(s) => s,
        Err(e) => {
            let field = e.path().to_string();
            let field = if field == "." { String::new() } else { field };
            let inner = e.into_inner();
            return Err(spanned(de.span_error(inner), field));
        }
    };
    de.end().map_err(|e| spanned(de.span_error(e), "".into()))?;
    Ok(scene)
}
