//! RON text into the schema, with spans and field paths in every error: the only place a scene,
//! material or campaign file is parsed.

use crate::brackets::{end_of, unclosed_at_end};
use crate::error::SceneError;
use crate::schema::Scene;
use std::path::Path;

/// Parses scene text; `path` names it in errors.
pub fn parse(path: &Path, text: &str) -> Result<Scene, SceneError> {
    parse_as(path, text)
}

/// Parses RON text into any schema type, with spans and field paths in errors.
pub fn parse_as<T: serde::de::DeserializeOwned>(path: &Path, text: &str) -> Result<T, SceneError> {
    parse_spanned(path, text).map_err(|e| cut_short(e, text).unwrap_or_else(|e| e))
}

/// A parse error in a file whose brackets, strings or comments are still open at its end is
/// reported at the end, as a file cut short, with the parser's own complaint after it.
fn cut_short(e: SceneError, text: &str) -> Result<SceneError, SceneError> {
    let Some(open) = unclosed_at_end(text) else {
        return Err(e);
    };
    let what = match open.bracket {
        '"' => "a string".to_string(),
        '/' => "a /* comment".to_string(),
        b => format!("`{b}`"),
    };
    let (line, column) = end_of(text);
    Ok(SceneError {
        line,
        column,
        path: String::new(),
        message: format!(
            "the file ends with {what} still open (opened at line {}, column {}; {} open in all): \
             the file looks cut short, or a closing bracket is missing (the parser stopped at \
             line {}, column {}{}: {})",
            open.line,
            open.column,
            open.depth,
            e.line,
            e.column,
            if e.path.is_empty() {
                String::new()
            } else {
                format!(", in {}", e.path)
            },
            e.message
        ),
        source_line: text.lines().nth(line.saturating_sub(1)).map(str::to_string),
        file: e.file,
    })
}

fn parse_spanned<T: serde::de::DeserializeOwned>(path: &Path, text: &str) -> Result<T, SceneError> {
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
            // serde_path_to_error writes `?` for a place it cannot name
            let field = field
                .trim_end_matches('?')
                .trim_end_matches('.')
                .to_string();
            let field = if field == "." { String::new() } else { field };
            let inner = e.into_inner();
            return Err(spanned(de.span_error(inner), field));
        }
    };
    de.end().map_err(|e| spanned(de.span_error(e), "".into()))?;
    Ok(scene)
}
