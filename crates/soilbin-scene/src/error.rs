//! Scene errors for people: file, line, column, field path, what was expected and what was found,
//! shown rustc-style with the offending line.

use std::fmt;
use std::path::PathBuf;

/// A scene file that cannot be used.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    /// The file.
    pub file: PathBuf,
    /// 1-based line (0 when unknown, e.g. the file cannot be read).
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// Field path such as `interactions[1].restitution` (empty for syntax errors).
    pub path: String,
    /// What was wrong: expected … found …, or why the value is impossible.
    pub message: String,
    /// The source line, for the snippet.
    pub source_line: Option<String>,
}

impl SceneError {
    /// An error at `path`, located in `src` by [`locate`] (the file's start when not found).
    pub fn at(file: &std::path::Path, src: &str, path: &[Seg], message: impl Into<String>) -> Self {
        let (line, column) = locate(src, path).unwrap_or((1, 1));
        SceneError {
            file: file.to_path_buf(),
            line,
            column,
            path: path_string(path),
            message: message.into(),
            source_line: src.lines().nth(line.saturating_sub(1)).map(str::to_string),
        }
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.path.is_empty() {
            writeln!(f, "error: {}", self.message)?;
        } else {
            writeln!(f, "error: {}: {}", self.path, self.message)?;
        }
        if self.line == 0 {
            return write!(f, "  --> {}", self.file.display());
        }
        write!(
            f,
            "  --> {}:{}:{}",
            self.file.display(),
            self.line,
            self.column
        )?;
        if let Some(text) = &self.source_line {
            let num = self.line.to_string();
            let pad = " ".repeat(num.len());
            write!(
                f,
                "\n{pad} |\n{num} | {text}\n{pad} | {}^",
                " ".repeat(self.column.saturating_sub(1))
            )?;
        }
        Ok(())
    }
}

impl std::error::Error for SceneError {}

/// One step of a field path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Seg {
    /// A struct field or map key.
    Key(String),
    /// A sequence element.
    Index(usize),
}

/// `Key("a")` shorthand.
pub fn key(k: &str) -> Seg {
    Seg::Key(k.to_string())
}

/// `interactions[1].restitution`.
pub fn path_string(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

#[derive(Debug)]
struct Frame {
    close: char,
    seg: Option<Seg>,
}

/// Line and column (1-based) where the value at `path` is written in RON text `src`: the field name
/// for a struct field or map key, the element's first character for a sequence element. Falls back to
/// the longest prefix of the path that is found. A small scanner: strings, chars, comments and
/// nesting are understood; enum variant names are transparent.
pub fn locate(src: &str, path: &[Seg]) -> Option<(usize, usize)> {
    let chars: Vec<char> = src.chars().collect();
    let pos_of = positions(&chars);
    let mut stack: Vec<Frame> = Vec::new();
    let mut best: (usize, Option<(usize, usize)>) = (0, None);
    let mut pending_element = false;
    let current =
        |stack: &Vec<Frame>| -> Vec<Seg> { stack.iter().filter_map(|f| f.seg.clone()).collect() };
    let check = |p: Vec<Seg>, at: (usize, usize), best: &mut (usize, Option<(usize, usize)>)| {
        let common = p.iter().zip(path).take_while(|(a, b)| a == b).count();
        if common == p.len() && common > best.0 {
            *best = (common, Some(at));
        }
        common == path.len() && p.len() == path.len()
    };
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if let Some(after) = skip_comment(&chars, i) {
            i = after;
            continue;
        }
        if c.is_whitespace() {
            i += 1;
            continue;
        }
        if pending_element && !matches!(c, ']' | ',') {
            pending_element = false;
            if check(current(&stack), pos_of[i], &mut best) {
                return Some(pos_of[i]);
            }
        }
        match c {
            '"' => {
                let start = i;
                let text;
                (text, i) = quoted(&chars, i);
                // a map key: "name":
                let j = non_space(&chars, i);
                if chars.get(j) == Some(&':') {
                    if let Some(top) = stack.last_mut() {
                        if top.close == '}' {
                            top.seg = Some(Seg::Key(text));
                            if check(current(&stack), pos_of[start], &mut best) {
                                return Some(pos_of[start]);
                            }
                        }
                    }
                    i = j + 1;
                }
                continue;
            }
            '\'' => {
                i = quoted(&chars, i).1;
                continue;
            }
            '(' | '{' => stack.push(Frame {
                close: if c == '(' { ')' } else { '}' },
                seg: None,
            }),
            '[' => {
                stack.push(Frame {
                    close: ']',
                    seg: Some(Seg::Index(0)),
                });
                pending_element = true;
            }
            ')' | ']' | '}' => {
                stack.pop();
            }
            ',' => {
                if let Some(top) = stack.last_mut() {
                    match (&mut top.seg, top.close) {
                        (Some(Seg::Index(k)), ']') => {
                            *k += 1;
                            pending_element = true;
                        }
                        (_, ')') | (_, '}') => top.seg = None,
                        _ => {}
                    }
                }
            }
            _ if c.is_alphabetic() || c == '_' => {
                let start = i;
                let mut ident = String::new();
                while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                    ident.push(chars[i]);
                    i += 1;
                }
                let j = non_space(&chars, i);
                if chars.get(j) == Some(&':') && chars.get(j + 1) != Some(&':') {
                    if let Some(top) = stack.last_mut() {
                        if top.close == ')' {
                            top.seg = Some(Seg::Key(ident));
                            if check(current(&stack), pos_of[start], &mut best) {
                                return Some(pos_of[start]);
                            }
                        }
                    }
                    i = j + 1;
                }
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    best.1
}

/// (line, column), 1-based, of every character and of the end.
fn positions(chars: &[char]) -> Vec<(usize, usize)> {
    let mut pos_of = Vec::with_capacity(chars.len() + 1);
    let (mut line, mut col) = (1usize, 1usize);
    for &c in chars {
        pos_of.push((line, col));
        if c == '\n' {
            line += 1;
            col = 1;
        } else {
            col += 1;
        }
    }
    pos_of.push((line, col));
    pos_of
}

/// The index after the comment starting at `i` (`//` to the end of the line, or `/* … */`).
fn skip_comment(chars: &[char], mut i: usize) -> Option<usize> {
    if chars.get(i) != Some(&'/') {
        return None;
    }
    match chars.get(i + 1) {
        Some('/') => {
            while i < chars.len() && chars[i] != '\n' {
                i += 1;
            }
            Some(i)
        }
        Some('*') => {
            i += 2;
            while i + 1 < chars.len() && !(chars[i] == '*' && chars[i + 1] == '/') {
                i += 1;
            }
            Some(i + 2)
        }
        _ => None,
    }
}

/// The text of the string or character literal opening at `i` (escapes taken literally) and the
/// index after its closing quote.
fn quoted(chars: &[char], mut i: usize) -> (String, usize) {
    let quote = chars[i];
    i += 1;
    let mut text = String::new();
    while i < chars.len() && chars[i] != quote {
        if chars[i] == '\\' {
            i += 1;
        }
        if i < chars.len() {
            text.push(chars[i]);
        }
        i += 1;
    }
    (text, i + 1)
}

/// The first index at or after `j` that is not whitespace.
fn non_space(chars: &[char], mut j: usize) -> usize {
    while j < chars.len() && chars[j].is_whitespace() {
        j += 1;
    }
    j
}

#[cfg(test)]
mod tests {
    use super::*;

    const SRC: &str = r#"Scene(
    name: "x", // a comment with interactions: [
    materials: {
        "glass": Material(density: 2500.0, poisson: 0.2),
    },
    interactions: [
        Interaction(between: ("glass", "glass"), restitution: 1.0),
        Interaction(
            between: ("a", "b"),
            restitution: 1.5,
        ),
    ],
)"#;

    #[test]
    fn finds_fields_keys_and_elements() {
        let p = [key("interactions"), Seg::Index(1), key("restitution")];
        assert_eq!(locate(SRC, &p), Some((10, 13)));
        assert_eq!(
            locate(SRC, &[key("materials"), key("glass"), key("poisson")]),
            Some((4, 44))
        );
        assert_eq!(
            locate(SRC, &[key("interactions"), Seg::Index(1)]),
            Some((8, 9))
        );
        // a missing field falls back to its parent
        let p = [key("interactions"), Seg::Index(0), key("surface_energy")];
        assert_eq!(locate(SRC, &p), Some((7, 9)));
        assert_eq!(path_string(&p), "interactions[0].surface_energy");
    }
}
