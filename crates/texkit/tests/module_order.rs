//! The library's modules form a DAG in data-path order
//! (docs/ARCHITECTURE.md, "Module order"). This test reads every
//! `crate::` path in `src/` and fails on an edge that runs against the
//! order, so the order stays true as the code changes.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Top-level modules by layer: a module may use modules of its own layer
/// only where listed in `SAME_LAYER`, and modules of lower layers freely.
const LAYERS: &[&[&str]] = &[
    &["error"],
    &["limits", "names", "color"],
    &["image", "metrics"],
    &["texture"],
    &["table", "procedural", "envmap"],
    &["geometry"],
    &["raster"],
    &["surface"],
    &["material"],
    &["scene"],
    &["render"],
    &["compare"],
    &["fuzz"],
];

/// Edges inside one layer, written out so that they cannot form a cycle.
const SAME_LAYER: &[(&str, &str)] = &[
    ("limits", "error"),
    ("names", "error"),
    ("color", "error"),
    ("image", "color"),
    ("image", "limits"),
    ("image", "error"),
    ("metrics", "image"),
    ("table", "texture"),
    ("procedural", "texture"),
    ("envmap", "texture"),
];

fn layer(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The text without `//` comments (doc links are not dependencies) and
/// without its unit tests (`#[cfg(test)] mod` to the end of the file), which
/// may build their inputs with any module.
fn code(text: &str) -> String {
    let text = text.split("#[cfg(test)]\nmod ").next().unwrap_or("");
    text.lines()
        .map(|l| match l.find("//") {
            Some(i) if !l[..i].contains('"') => &l[..i],
            _ => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn ident(s: &str) -> &str {
    let end = s
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .unwrap_or(s.len());
    &s[..end]
}

/// The first segments of the paths in `crate::{a::b, c, d::{e, f}}`
/// (`s` starts after the opening brace).
fn group_heads(s: &str) -> Vec<&str> {
    let mut heads = Vec::new();
    let mut depth = 0;
    let mut start = true;
    for (i, c) in s.char_indices() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => break,
            '}' => depth -= 1,
            ',' if depth == 0 => start = true,
            c if start && !c.is_whitespace() => {
                heads.push(ident(&s[i..]));
                start = false;
            }
            _ => {}
        }
    }
    heads
}

/// The top-level modules a file's code names through `crate::`.
fn uses(text: &str) -> BTreeSet<String> {
    let code = code(text);
    let mut out = BTreeSet::new();
    for (i, _) in code.match_indices("crate::") {
        let before = code[..i].chars().next_back();
        if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == '$') {
            continue;
        }
        let rest = &code[i + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            out.extend(group_heads(group).into_iter().map(str::to_string));
        } else {
            out.insert(ident(rest).to_string());
        }
    }
    out
}

#[test]
fn modules_follow_the_data_path() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    let mut wrong = Vec::new();
    for f in &files {
        let rel = f.strip_prefix(&src).unwrap();
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let from = first.trim_end_matches(".rs").to_string();
        if from == "lib" {
            continue;
        }
        let Some(lf) = layer(&from) else {
            wrong.push(format!(
                "{}: module `{from}` is not in LAYERS",
                rel.display()
            ));
            continue;
        };
        for to in uses(&std::fs::read_to_string(f).unwrap()) {
            if to == from || to == "glam" {
                continue;
            }
            let Some(lt) = layer(&to) else {
                wrong.push(format!(
                    "{}: `crate::{to}` is not a module (name the module path, not a root re-export)",
                    rel.display()
                ));
                continue;
            };
            let ok = lt < lf || (lt == lf && SAME_LAYER.contains(&(from.as_str(), to.as_str())));
            if !ok {
                wrong.push(format!("{}: {from} -> {to}", rel.display()));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "edges against the module order:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn the_parser_reads_groups_and_skips_comments() {
    let text =
        "use crate::{a::B, c, d::{e, f}};\n// crate::g\nlet x = crate::h::i();\nmy_crate::j;\n#[cfg(test)]\nmod tests {\nuse crate::k;\n}";
    let got: Vec<String> = uses(text).into_iter().collect();
    assert_eq!(got, ["a", "c", "d", "h"]);
}

#[test]
fn every_layer_is_a_module() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    for m in LAYERS.iter().flat_map(|l| l.iter()) {
        assert!(
            src.join(format!("{m}.rs")).exists() || src.join(m).join("mod.rs").exists(),
            "LAYERS names `{m}`, which is not a module"
        );
    }
}
