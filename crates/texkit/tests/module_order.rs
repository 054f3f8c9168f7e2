//! The library's modules form a DAG in data-path order
//! (docs/ARCHITECTURE.md, "Module order"). This test reads every
//! `crate::` path in `src/` and fails on an edge that runs against the
//! order, so the order stays true as the code changes. The children of
//! `texture/` and `render/` keep the order that section writes out for
//! them, read from the document itself.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Top-level modules by layer: a module may use modules of its own layer
/// only where listed in `SAME_LAYER`, and modules of lower layers freely.
const LAYERS: &[&[&str]] = &[
    &["error"],
    &["limits", "names", "cpu", "color", "progress"],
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
    ("cpu", "error"),
    ("color", "cpu"),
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

/// The parents whose children keep an order of their own.
const PARENTS: &[&str] = &["texture", "render"];

/// Each parent's children in the order docs/ARCHITECTURE.md writes them
/// ("Module order", the fenced lines `parent/  layer: a b c` and the
/// indented `layer: d e` lines after them), lowest first.
fn written_order(doc: &str, parent: &str) -> Vec<String> {
    let section = doc
        .split("\n## Module order\n")
        .nth(1)
        .and_then(|s| s.split("\n## ").next())
        .expect("docs/ARCHITECTURE.md has a \"Module order\" section");
    let mut order = Vec::new();
    let mut current: Option<&str> = None;
    for line in section.lines() {
        let mut rest = line.trim_start();
        if let Some((head, tail)) = rest.split_once("/ ") {
            if !head.contains(' ') && !head.is_empty() {
                current = Some(head);
                rest = tail.trim_start();
            }
        } else if !line.starts_with(' ') {
            current = None;
        }
        let Some((layer, names)) = rest.split_once(':') else {
            continue;
        };
        if current == Some(parent) && !layer.contains(' ') {
            order.extend(names.split_whitespace().map(str::to_string));
        }
    }
    order
}

/// A child of `parent`: its files (a folder's included), tests left out.
struct Child {
    name: String,
    files: Vec<PathBuf>,
}

fn children(parent: &Path) -> Vec<Child> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(parent).unwrap() {
        let p = entry.unwrap().path();
        let name = p.file_stem().unwrap().to_string_lossy().to_string();
        if name == "mod" {
            continue;
        }
        let mut files = Vec::new();
        if p.is_dir() {
            rust_files(&p, &mut files);
        } else {
            files.push(p);
        }
        files.retain(|f| {
            let n = f.file_stem().unwrap().to_string_lossy();
            n != "tests" && !n.ends_with("_tests")
        });
        files.sort();
        out.push(Child { name, files });
    }
    out.sort_by(|a, b| a.name.cmp(&b.name));
    out
}

/// The path heads after each `prefix` in `code` (`prefix{a, b::c}` gives
/// a and b), where `prefix` is not the tail of a longer path.
fn heads_after(code: &str, prefix: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for (i, _) in code.match_indices(prefix) {
        let before = code[..i].chars().next_back();
        if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == ':') {
            continue;
        }
        let rest = &code[i + prefix.len()..];
        if let Some(group) = rest.strip_prefix('{') {
            out.extend(group_heads(group).into_iter().map(str::to_string));
        } else if !matches!(ident(rest), "super" | "self") {
            out.insert(ident(rest).to_string());
        }
    }
    out
}

/// The names a parent's mod.rs re-exports (`pub use a::{B, c}`): a child
/// that used them would hide its real edge.
fn re_exports(mod_rs: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in code(mod_rs).lines() {
        let line = line.trim();
        let Some(path) = ["pub use ", "pub(crate) use ", "use "]
            .iter()
            .find_map(|p| line.strip_prefix(p))
        else {
            continue;
        };
        let path = path.trim_end_matches(';');
        let names = match path.find('{') {
            Some(i) => path[i + 1..].trim_end_matches('}').to_string(),
            None => path.rsplit("::").next().unwrap_or("").to_string(),
        };
        for n in names.split(',') {
            let n = n.split(" as ").last().unwrap_or("").trim();
            if !n.is_empty() && n != "self" {
                out.insert(n.to_string());
            }
        }
    }
    out
}

/// The children of `parent` that `child`'s files name (`super::x` and
/// `crate::parent::x` paths), and the parent's re-exports they use.
fn child_uses(
    root: &Path,
    parent: &str,
    child: &Child,
    names: &BTreeSet<&str>,
) -> (BTreeSet<String>, BTreeSet<String>) {
    let exported = re_exports(&std::fs::read_to_string(root.join("mod.rs")).unwrap());
    let (mut uses, mut through) = (BTreeSet::new(), BTreeSet::new());
    for f in &child.files {
        let text = code(&std::fs::read_to_string(f).unwrap());
        // How many `super::` reach the parent from this file.
        let depth = f.strip_prefix(root).unwrap().components().count() - 1;
        let own = f.file_stem().is_some_and(|s| s != "mod");
        let up = "super::".repeat(depth + usize::from(own));
        let mut heads = heads_after(&text, &format!("crate::{parent}::"));
        heads.extend(heads_after(&text, &up));
        for h in heads {
            if h == child.name || h == "*" || h.is_empty() {
                continue;
            }
            if !names.contains(h.as_str()) && exported.contains(&h) {
                through.insert(format!("{}: `{h}`", f.display()));
            } else {
                uses.insert(h);
            }
        }
    }
    (uses, through)
}

#[test]
fn the_children_of_texture_and_render_follow_the_written_order() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let doc_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/ARCHITECTURE.md");
    let doc = std::fs::read_to_string(doc_path).unwrap();
    let mut wrong = Vec::new();
    for parent in PARENTS {
        let order = written_order(&doc, parent);
        let root = src.join(parent);
        let kids = children(&root);
        let names: BTreeSet<&str> = kids.iter().map(|c| c.name.as_str()).collect();
        for n in &order {
            if !names.contains(n.as_str()) {
                wrong.push(format!(
                    "{parent}/: the order names `{n}`, which is not a child"
                ));
            }
            if order.iter().filter(|m| *m == n).count() > 1 {
                wrong.push(format!("{parent}/: the order names `{n}` twice"));
            }
        }
        for kid in &kids {
            let Some(at) = order.iter().position(|n| *n == kid.name) else {
                wrong.push(format!("{parent}/{}: not in the written order", kid.name));
                continue;
            };
            let (uses, through) = child_uses(&root, parent, kid, &names);
            for to in uses.iter().filter(|u| names.contains(u.as_str())) {
                if order.iter().position(|n| n == to).is_none_or(|t| t >= at) {
                    wrong.push(format!(
                        "{parent}/: {} -> {to}, against the order",
                        kid.name
                    ));
                }
            }
            for t in through {
                wrong.push(format!(
                    "{t} is a re-export of {parent}/mod.rs; name its module path"
                ));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "children against the order of docs/ARCHITECTURE.md:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn the_child_order_parser_reads_the_layers_and_both_path_forms() {
    let doc = "x\n## Module order\n```\ntexture/  ground: a b\n          kernels: c\nrender/   all: d\n```\n## Next\ntexture/  late: e\n";
    assert_eq!(written_order(doc, "texture"), ["a", "b", "c"]);
    assert_eq!(written_order(doc, "render"), ["d"]);
    let code = "use super::{a::B, c};\nuse crate::texture::d::E;\nlet f = super::super::g::h();\nx_super::i;";
    let heads: Vec<String> = heads_after(code, "super::").into_iter().collect();
    assert_eq!(heads, ["a", "c"]);
    assert_eq!(
        heads_after(code, "crate::texture::")
            .into_iter()
            .collect::<Vec<_>>(),
        ["d"]
    );
    let exported = re_exports("pub mod a;\npub use a::{B, C as D};\npub use e::F;\n");
    assert_eq!(exported.into_iter().collect::<Vec<_>>(), ["B", "D", "F"]);
}
