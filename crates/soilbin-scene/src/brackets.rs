//! Bracket balance of RON text: tells a file that was cut short (an editor crash, a partial copy, a
//! full disk) from one with a wrong field, so the error names the end of the file rather than
//! whatever token the parser happened to stop on.

/// A bracket that is still open where the text ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Unclosed {
    /// The bracket: `(`, `[` or `{`.
    pub bracket: char,
    /// 1-based line where it opened.
    pub line: usize,
    /// 1-based column (in characters) where it opened.
    pub column: usize,
    /// How many brackets are open at the end, this one the innermost.
    pub depth: usize,
}

/// What is left open at the end of `text`: the innermost open bracket, or an unterminated string or
/// block comment (reported as `"` or `/`). `None` when everything closes. Brackets inside strings,
/// character literals and comments do not count; a closing bracket with nothing open is left to
/// the parser (it reports it where it stands).
pub fn unclosed_at_end(text: &str) -> Option<Unclosed> {
    let mut stack: Vec<(char, usize, usize)> = Vec::new();
    let mut chars = text.chars().peekable();
    let (mut line, mut column) = (1usize, 0usize);
    let advance = |c: char, line: &mut usize, column: &mut usize| {
        if c == '\n' {
            *line += 1;
            *column = 0;
        } else {
            *column += 1;
        }
    };
    while let Some(c) = chars.next() {
        advance(c, &mut line, &mut column);
        match c {
            '(' | '[' | '{' => stack.push((c, line, column)),
            ')' | ']' | '}' => {
                stack.pop();
            }
            '"' => {
                let (l0, c0) = (line, column);
                let mut closed = false;
                while let Some(s) = chars.next() {
                    advance(s, &mut line, &mut column);
                    if s == '\\' {
                        if let Some(e) = chars.next() {
                            advance(e, &mut line, &mut column);
                        }
                    } else if s == '"' {
                        closed = true;
                        break;
                    }
                }
                if !closed {
                    return Some(open('"', l0, c0, stack.len() + 1));
                }
            }
            '/' if chars.peek() == Some(&'/') => {
                for s in chars.by_ref() {
                    advance(s, &mut line, &mut column);
                    if s == '\n' {
                        break;
                    }
                }
            }
            '/' if chars.peek() == Some(&'*') => {
                let (l0, c0) = (line, column);
                let mut previous = ' ';
                let mut closed = false;
                for s in chars.by_ref() {
                    advance(s, &mut line, &mut column);
                    if previous == '*' && s == '/' {
                        closed = true;
                        break;
                    }
                    previous = s;
                }
                if !closed {
                    return Some(open('/', l0, c0, stack.len() + 1));
                }
            }
            _ => {}
        }
    }
    let depth = stack.len();
    stack.last().map(|&(b, l, c)| open(b, l, c, depth))
}

fn open(bracket: char, line: usize, column: usize, depth: usize) -> Unclosed {
    Unclosed {
        bracket,
        line,
        column,
        depth,
    }
}

/// Line and column (1-based) just past the last character of `text`, for an error at its end.
pub fn end_of(text: &str) -> (usize, usize) {
    let trimmed = text.trim_end();
    let line = trimmed.lines().count().max(1);
    let column = trimmed.lines().last().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn balanced_text_has_nothing_open() {
        assert_eq!(unclosed_at_end("A(b: [1, 2], c: \"(\") // ("), None);
        assert_eq!(unclosed_at_end("/* [ */ X()"), None);
    }

    #[test]
    fn the_innermost_open_bracket_is_named() {
        let u = unclosed_at_end("A(\n  b: [1,\n   2").unwrap();
        assert_eq!((u.bracket, u.line, u.column, u.depth), ('[', 2, 6, 2));
    }

    #[test]
    fn unterminated_strings_and_comments() {
        assert_eq!(unclosed_at_end("A(b: \"abc").unwrap().bracket, '"');
        assert_eq!(unclosed_at_end("A() /* x").unwrap().bracket, '/');
        assert_eq!(unclosed_at_end("A(b: \"a\\\"\")"), None);
    }

    #[test]
    fn end_position() {
        assert_eq!(end_of("ab\ncd\n\n"), (2, 3));
        assert_eq!(end_of(""), (1, 1));
    }
}
