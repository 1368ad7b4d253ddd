//! The architecture holds (issue 13, `docs/architecture.md`): no crate imports one above it, the
//! CLI stays thin, no source file grows past a module and no function past a screenful or two, and
//! the docs name only files that exist.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The `soilbin-*` dependencies of a crate's `[dependencies]` (not dev-dependencies).
fn soilbin_deps(manifest: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(manifest).unwrap();
    let mut deps = Vec::new();
    let mut in_deps = false;
    for line in text.lines() {
        let l = line.trim();
        if l.starts_with('[') {
            in_deps = l == "[dependencies]";
            continue;
        }
        if in_deps {
            if let Some(name) = l.split('=').next().map(str::trim) {
                if name.starts_with("soilbin-") {
                    deps.push(name.to_string());
                }
            }
        }
    }
    deps
}

/// The layering of `docs/architecture.md`: what each crate may import.
#[test]
fn no_crate_imports_one_above_it() {
    let allowed: BTreeMap<&str, &[&str]> = [
        ("soilbin-dem", &[][..]),
        ("soilbin-mech", &[][..]),
        ("soilbin-log", &[][..]),
        ("soilbin-soil", &[][..]),
        ("soilbin-cosim", &["soilbin-dem", "soilbin-mech"][..]),
        (
            "soilbin-scene",
            &["soilbin-dem", "soilbin-mech", "soilbin-cosim"][..],
        ),
        (
            "soilbin-campaign",
            &[
                "soilbin-dem",
                "soilbin-mech",
                "soilbin-log",
                "soilbin-soil",
                "soilbin-cosim",
                "soilbin-scene",
            ][..],
        ),
        // the fuzz targets: a face over the readers, like the CLI (nothing imports it but tests)
        (
            "soilbin-fuzz",
            &[
                "soilbin-mech",
                "soilbin-log",
                "soilbin-cosim",
                "soilbin-scene",
                "soilbin-campaign",
            ][..],
        ),
    ]
    .into_iter()
    .collect();
    let crates: Vec<PathBuf> = std::fs::read_dir(root().join("crates"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("Cargo.toml").exists())
        .collect();
    assert_eq!(
        crates.len(),
        allowed.len(),
        "a crate without a layer: {crates:?}"
    );
    // the Python package: a face over the library, like the CLI
    let python: &[&str] = &[
        "soilbin-campaign",
        "soilbin-cosim",
        "soilbin-log",
        "soilbin-scene",
    ];
    for dep in soilbin_deps(&root().join("python/Cargo.toml")) {
        assert!(
            python.contains(&dep.as_str()),
            "the Python package imports {dep}: it builds on the run and campaign layer only"
        );
    }
    for dir in crates {
        let name = dir.file_name().unwrap().to_string_lossy().to_string();
        let may = allowed
            .get(name.as_str())
            .unwrap_or_else(|| panic!("{name} has no place in the layering"));
        for dep in soilbin_deps(&dir.join("Cargo.toml")) {
            assert!(
                may.contains(&dep.as_str()),
                "{name} imports {dep}, which is not below it"
            );
        }
    }
}

/// Every `.rs` file under `dir`.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

fn sources() -> Vec<PathBuf> {
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    rust_files(&root().join("crates"), &mut files);
    rust_files(&root().join("python/src"), &mut files);
    files
}

/// A module a concept: no source file over 600 lines; the CLI and the Python extension each under
/// 1,000 lines in all.
#[test]
fn files_stay_modules_and_the_cli_stays_thin() {
    let lines = |p: &Path| std::fs::read_to_string(p).unwrap().lines().count();
    for f in sources() {
        let n = lines(&f);
        assert!(n <= 600, "{} has {n} lines (at most 600)", f.display());
    }
    // the faces over the library: the CLI and the Python extension
    for face in ["src", "python/src"] {
        let mut files = Vec::new();
        rust_files(&root().join(face), &mut files);
        let total: usize = files.iter().map(|f| lines(f)).sum();
        assert!(
            total < 1000,
            "{face}/ holds {total} lines: logic belongs in the crates"
        );
    }
}

/// The lines of every function longer than `limit` in Rust source `text`: from its `fn` to the line
/// where its braces close (strings, characters and line comments skipped).
fn long_functions(text: &str, limit: usize) -> Vec<(usize, String, usize)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut found = Vec::new();
    for (start, line) in lines.iter().enumerate() {
        let t = line.trim_start();
        let Some(pos) = t.find("fn ") else { continue };
        let head = &t[..pos];
        let is_fn = head
            .split_whitespace()
            .all(|w| w.starts_with("pub") || ["const", "async", "unsafe", "extern"].contains(&w));
        if !is_fn {
            continue;
        }
        let name: String = t[pos + 3..]
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        let (mut depth, mut opened) = (0i64, false);
        for (k, l) in lines[start..].iter().enumerate() {
            let mut chars = l.chars().peekable();
            let (mut in_str, mut prev) = (false, ' ');
            while let Some(c) = chars.next() {
                if in_str {
                    if c == '"' && prev != '\\' {
                        in_str = false;
                    }
                    prev = if prev == '\\' && c == '\\' { ' ' } else { c };
                    continue;
                }
                match c {
                    '"' => in_str = true,
                    '/' if chars.peek() == Some(&'/') => break,
                    '\'' => {
                        // a character literal ('x', '\n') or a lifetime ('a)
                        let look: Vec<char> = chars.clone().take(3).collect();
                        if look.len() >= 2
                            && (look[1] == '\'' || (look[0] == '\\' && look.get(2) == Some(&'\'')))
                        {
                            let skip = if look[0] == '\\' { 3 } else { 2 };
                            for _ in 0..skip {
                                chars.next();
                            }
                        }
                    }
                    '{' => {
                        depth += 1;
                        opened = true;
                    }
                    '}' => depth -= 1,
                    _ => {}
                }
                prev = c;
            }
            if !opened && l.trim_end().ends_with(';') {
                break;
            }
            if opened && depth <= 0 {
                if k + 1 > limit {
                    found.push((start + 1, name.clone(), k + 1));
                }
                break;
            }
        }
    }
    found
}

/// No function longer than 120 lines outside tests.
#[test]
fn no_function_over_120_lines() {
    let mut long = Vec::new();
    for f in sources() {
        let text = std::fs::read_to_string(&f).unwrap();
        // unit tests at the end of a file are tests
        let code = text.split("#[cfg(test)]").next().unwrap_or("");
        for (line, name, n) in long_functions(code, 120) {
            long.push(format!("{}:{line}: fn {name} has {n} lines", f.display()));
        }
    }
    assert!(long.is_empty(), "{}", long.join("\n"));
    // the scanner itself finds a long function
    let body = "    let x = 1;\n".repeat(130);
    let text = format!("pub fn long() {{\n{body}}}\nfn short() {{}}\n");
    assert_eq!(long_functions(&text, 120), vec![(1, "long".into(), 132)]);
}

/// Paths the docs and the README name in backticks (`crates/…`, `src/…`, `tests/…`, …) exist.
#[test]
fn docs_name_only_files_that_exist() {
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    docs.push(root().join("README.md"));
    let tops = [
        "crates/",
        "src/",
        "tests/",
        "benches/",
        "scenes/",
        "calibration/",
        "docs/",
        "examples/",
    ];
    let mut missing = Vec::new();
    for d in docs {
        let text = std::fs::read_to_string(&d).unwrap();
        for (k, span) in text.split('`').enumerate() {
            if k % 2 == 0 || !tops.iter().any(|t| span.starts_with(t)) || span.contains(' ') {
                continue;
            }
            let path = span.trim_end_matches([':', ',', '.']);
            if !root().join(path).exists() {
                missing.push(format!("{}: `{path}`", d.display()));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "named but missing:\n{}",
        missing.join("\n")
    );
}

/// A crate's modules by path (`["build", "materials"]`) and the file that holds each.
fn modules(src: &Path) -> BTreeMap<Vec<String>, PathBuf> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    files
        .into_iter()
        .map(|f| {
            let rel = f.strip_prefix(src).unwrap();
            let mut segs: Vec<String> = rel
                .components()
                .map(|c| {
                    c.as_os_str()
                        .to_string_lossy()
                        .trim_end_matches(".rs")
                        .to_string()
                })
                .collect();
            if matches!(
                segs.last().map(String::as_str),
                Some("mod" | "lib" | "main")
            ) {
                segs.pop();
            }
            (segs, f)
        })
        .collect()
}

/// The modules a file's code names through `crate::…` or `super::…`, as module paths (the longest
/// prefix of the named path that is a module).
fn named_modules(
    text: &str,
    me: &[String],
    mods: &BTreeMap<Vec<String>, PathBuf>,
) -> Vec<Vec<String>> {
    let code = text.split("#[cfg(test)]").next().unwrap_or("");
    let mut out = Vec::new();
    for line in code.lines().map(|l| l.split("//").next().unwrap_or("")) {
        for (start, base) in [
            ("crate::", Vec::new()),
            ("super::", {
                let mut p = me.to_vec();
                p.pop();
                p
            }),
        ] {
            for (k, _) in line.match_indices(start) {
                let before = line[..k].chars().last();
                if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
                    continue;
                }
                let mut path = base.clone();
                let rest = &line[k + start.len()..];
                for seg in rest.split("::") {
                    let ident: String = seg
                        .chars()
                        .take_while(|c| c.is_alphanumeric() || *c == '_')
                        .collect();
                    if ident.is_empty() || ident.len() != seg.len() && !seg.starts_with(&ident) {
                        break;
                    }
                    path.push(ident.clone());
                    if ident.len() != seg.len() {
                        break;
                    }
                }
                while !path.is_empty() && !mods.contains_key(&path) {
                    path.pop();
                }
                out.push(path);
            }
        }
    }
    out
}

/// No two modules of a crate import each other, directly or round a loop (a module using its own
/// parent or children is its own business).
#[test]
fn no_import_circles_between_modules() {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root().join("crates"))
        .unwrap()
        .map(|e| e.unwrap().path().join("src"))
        .collect();
    dirs.push(root().join("src"));
    let mut circles = Vec::new();
    for src in dirs {
        let mods = modules(&src);
        let related = |a: &[String], b: &[String]| a.starts_with(b) || b.starts_with(a);
        let mut edges: BTreeMap<Vec<String>, Vec<Vec<String>>> = BTreeMap::new();
        for (me, file) in &mods {
            let text = std::fs::read_to_string(file).unwrap();
            let mut to: Vec<Vec<String>> = named_modules(&text, me, &mods)
                .into_iter()
                .filter(|m| !related(me, m))
                .collect();
            to.sort();
            to.dedup();
            edges.insert(me.clone(), to);
        }
        // a depth-first search from every module for a path back to it
        for start in edges.keys() {
            let mut stack = vec![(start.clone(), vec![start.join("::")])];
            let mut seen = std::collections::BTreeSet::new();
            while let Some((m, trail)) = stack.pop() {
                for next in edges.get(&m).into_iter().flatten() {
                    if next == start {
                        circles.push(format!(
                            "{}: {} → {}",
                            src.display(),
                            trail.join(" → "),
                            start.join("::")
                        ));
                    } else if seen.insert(next.clone()) {
                        let mut t = trail.clone();
                        t.push(next.join("::"));
                        stack.push((next.clone(), t));
                    }
                }
            }
        }
    }
    circles.sort();
    circles.dedup();
    assert!(
        circles.is_empty(),
        "import circles:\n{}",
        circles.join("\n")
    );
}
