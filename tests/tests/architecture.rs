//! The crates' modules import each other in one direction only: no module
//! reaches, through `crate::` or `super::` paths outside its tests and
//! comments, a module that reaches it back (directly or through others).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The `.rs` files under `dir`, recursively.
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a source file (`tables::bake`; the crate root is
/// "crate").
fn module_of(src: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    let mut m = parts.join("::");
    if let Some(stripped) = m.strip_suffix("::mod") {
        m = stripped.to_string();
    }
    if m == "lib" || m == "main" {
        "crate".into()
    } else {
        m
    }
}

/// The code of a file without its tests and comments.
fn code(text: &str) -> String {
    let body = match text.find("#[cfg(test)]") {
        Some(i) => &text[..i],
        None => text,
    };
    body.lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The modules `module` names, by `crate::a::b` (taken as `a::b` when that
/// is a module, else `a`) and `super::a`.
fn references(module: &str, code: &str, modules: &BTreeSet<String>) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let parent = module.rsplit_once("::").map_or("", |(p, _)| p);
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_')
            .collect()
    };
    for (i, _) in code.match_indices("crate::") {
        let rest = &code[i + 7..];
        let a = ident(rest);
        let b = rest
            .strip_prefix(&a)
            .and_then(|r| r.strip_prefix("::"))
            .map(ident)
            .unwrap_or_default();
        let two = format!("{a}::{b}");
        if !b.is_empty() && modules.contains(&two) {
            out.insert(two);
        } else if modules.contains(&a) {
            out.insert(a);
        }
    }
    for (i, _) in code.match_indices("super::") {
        let a = ident(&code[i + 7..]);
        let m = if parent.is_empty() {
            a
        } else {
            format!("{parent}::{a}")
        };
        if modules.contains(&m) {
            out.insert(m);
        }
    }
    out.remove(module);
    out
}

/// Every cycle of the crate's import graph, each as the modules around it.
fn cycles(crate_src: &Path) -> Vec<Vec<String>> {
    let mut files = Vec::new();
    sources(crate_src, &mut files);
    let texts: Vec<(String, String)> = files
        .iter()
        .map(|f| {
            (
                module_of(crate_src, f),
                code(&std::fs::read_to_string(f).unwrap()),
            )
        })
        .collect();
    let modules: BTreeSet<String> = texts.iter().map(|(m, _)| m.clone()).collect();
    let graph: BTreeMap<String, BTreeSet<String>> = texts
        .iter()
        .map(|(m, c)| (m.clone(), references(m, c, &modules)))
        .collect();
    // A module is on a cycle when it reaches itself; report each once by
    // the path found from its smallest member.
    let mut found = Vec::new();
    let mut seen = BTreeSet::new();
    for start in graph.keys() {
        let mut stack = vec![(start.clone(), vec![start.clone()])];
        let mut visited = BTreeSet::new();
        while let Some((node, path)) = stack.pop() {
            for next in &graph[&node] {
                if next == start {
                    let mut key = path.clone();
                    key.sort();
                    if seen.insert(key) {
                        found.push(path.clone());
                    }
                } else if visited.insert(next.clone()) {
                    let mut p = path.clone();
                    p.push(next.clone());
                    stack.push((next.clone(), p));
                }
            }
        }
    }
    found
}

#[test]
fn no_module_imports_one_that_imports_it_back() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for krate in ["formats/src", "runtime/src", "bake/src"] {
        let c = cycles(&root.join(krate));
        assert!(
            c.is_empty(),
            "{krate}: import cycles {:?}",
            c.iter().map(|p| p.join(" -> ")).collect::<Vec<_>>()
        );
    }
}

#[test]
fn the_cycle_finder_finds_a_cycle() {
    let dir = std::env::temp_dir().join(format!("skytables-cycles-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("t")).unwrap();
    std::fs::write(dir.join("lib.rs"), "mod a; mod t;").unwrap();
    std::fs::write(
        dir.join("a.rs"),
        "use crate::t::b::X;\n// crate::c in a comment\n",
    )
    .unwrap();
    std::fs::write(dir.join("t/mod.rs"), "mod b;").unwrap();
    std::fs::write(dir.join("t/b.rs"), "pub struct X; fn f() { crate::a::g() }").unwrap();
    let c = cycles(&dir);
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(c.len(), 1, "{c:?}");
    assert_eq!(c[0].len(), 2);
}
