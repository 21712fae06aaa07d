//! No import circle anywhere in `src/`. At every folder, its children (a file, or a
//! sub-folder taken whole) may name one another one way only: if `a` names `b`,
//! nothing in `b` names `a`, directly or round a longer loop. A folder's own
//! `mod.rs` is its front door and is left out at its own level (it declares and
//! re-exports its children); test modules are left out too (a test may use a
//! helper that uses the code under test).
//!
//! A name counts when code (not a comment or a string) spells a path from `crate`,
//! `super` or `self`, or from a child module the file declares.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use crate::repository_docs::files_under;

/// A module's path below the crate root: `src/a/b.rs` and `src/a/b/mod.rs` are
/// `["a", "b"]`, `src/lib.rs` is `[]`.
type Module = Vec<String>;

fn module_files(src: &Path) -> BTreeMap<Module, PathBuf> {
    let mut found = BTreeMap::new();
    for path in files_under(src, "rs") {
        let rel = path.strip_prefix(src).unwrap().with_extension("");
        let mut module: Module = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
        if matches!(module.last().map(String::as_str), Some("mod" | "lib" | "main")) {
            module.pop();
        }
        found.insert(module, path);
    }
    found
}

/// `text` with comments, string and char literals blanked out.
fn code_only(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let (mut out, mut i) = (String::with_capacity(text.len()), 0);
    while i < chars.len() {
        let rest = |k: usize| chars.get(i + k).copied();
        match chars[i] {
            '/' if rest(1) == Some('/') => {
                while i < chars.len() && chars[i] != '\n' {
                    i += 1;
                }
            }
            '/' if rest(1) == Some('*') => {
                i += 2;
                while i + 1 < chars.len() && !(chars[i] == '*' && chars[i + 1] == '/') {
                    i += 1;
                }
                i += 2;
            }
            'r' if (rest(1) == Some('"') || rest(1) == Some('#'))
                && !ident_char(i.checked_sub(1).map(|p| chars[p])) =>
            {
                let hashes = chars[i + 1..].iter().take_while(|c| **c == '#').count();
                if rest(1 + hashes) != Some('"') {
                    out.push('r');
                    i += 1;
                    continue;
                }
                i += 2 + hashes;
                while i < chars.len() && !(chars[i] == '"' && chars[i + 1..].iter().take(hashes).all(|c| *c == '#')) {
                    i += 1;
                }
                i += 1 + hashes;
                out.push_str("\"\"");
            }
            '"' => {
                i += 1;
                while i < chars.len() && chars[i] != '"' {
                    i += if chars[i] == '\\' { 2 } else { 1 };
                }
                i += 1;
                out.push_str("\"\"");
            }
            // A char literal ('x', '\n', '\''), not a lifetime ('a).
            '\'' if rest(1) == Some('\\') || rest(2) == Some('\'') => {
                i +=
                    if rest(1) == Some('\\') { 4 + chars[i + 3..].iter().position(|c| *c == '\'').unwrap() } else { 3 };
                out.push_str("' '");
            }
            c => {
                out.push(c);
                i += 1;
            }
        }
    }
    out
}

fn ident_char(c: Option<char>) -> bool {
    c.is_some_and(|c| c.is_alphanumeric() || c == '_')
}

/// `code` without its `#[cfg(test)] mod name { ... }` blocks, and the names of the
/// test modules it declares in files of their own (`#[cfg(test)] mod name;`).
fn without_tests(code: &str) -> (String, Vec<String>) {
    let (mut kept, mut test_files, mut rest) = (String::new(), Vec::new(), code);
    while let Some(at) = rest.find("#[cfg(test)]") {
        kept.push_str(&rest[..at]);
        let after = rest[at + "#[cfg(test)]".len()..].trim_start();
        let item = after.strip_prefix("pub(crate) ").or_else(|| after.strip_prefix("pub ")).unwrap_or(after);
        let Some(decl) = item.strip_prefix("mod ") else {
            rest = &rest[at + 1..];
            kept.push('#');
            continue;
        };
        let name: String = decl.chars().take_while(|c| ident_char(Some(*c))).collect();
        let body = decl[name.len()..].trim_start();
        if let Some(after) = body.strip_prefix(';') {
            test_files.push(name);
            rest = after;
            continue;
        }
        let mut depth = 0usize;
        let end = body
            .char_indices()
            .find(|&(_, c)| {
                depth = match c {
                    '{' => depth + 1,
                    '}' => depth - 1,
                    _ => depth,
                };
                c == '}' && depth == 0
            })
            .map_or(body.len(), |(k, _)| k + 1);
        rest = &body[end..];
    }
    kept.push_str(rest);
    (kept, test_files)
}

/// Every path a `use` item spells (braces expanded), and every `crate::`, `super::`
/// or `self::` path written inline.
fn paths_in(code: &str) -> Vec<Vec<String>> {
    let mut paths = Vec::new();
    let mut rest = code;
    while let Some(at) = rest.find("use ") {
        let before = rest[..at].chars().next_back();
        rest = &rest[at + 4..];
        if ident_char(before) {
            continue;
        }
        let tree: String = rest[..rest.find(';').unwrap_or(rest.len())].split_whitespace().collect();
        paths.extend(expand_use_tree(&tree).into_iter().map(|p| segments(&p)));
    }
    let bytes: Vec<char> = code.chars().collect();
    let mut word = String::new();
    for (k, c) in bytes.iter().enumerate() {
        if ident_char(Some(*c))
            || (*c == ':' && bytes.get(k + 1) == Some(&':'))
            || (*c == ':' && k > 0 && bytes[k - 1] == ':')
        {
            word.push(*c);
            continue;
        }
        if ["crate::", "super::", "self::"].iter().any(|root| word.starts_with(root)) {
            paths.push(segments(&word));
        }
        word.clear();
    }
    paths
}

fn segments(path: &str) -> Vec<String> {
    path.split("::")
        .map(|s| s.split(" as ").next().unwrap().to_string())
        .filter(|s| !s.is_empty() && s != "*")
        .collect()
}

/// `a::{b, c::{d, e}}` as `a::b`, `a::c::d`, `a::c::e`.
fn expand_use_tree(tree: &str) -> Vec<String> {
    let Some(open) = tree.find('{') else { return vec![tree.to_string()] };
    let (prefix, inner) = (&tree[..open], &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())]);
    let (mut parts, mut depth, mut start) = (Vec::new(), 0usize, 0);
    for (k, c) in inner.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&inner[start..k]);
                start = k + 1;
            }
            _ => {}
        }
    }
    parts.push(&inner[start..]);
    parts.into_iter().filter(|p| !p.is_empty()).flat_map(expand_use_tree).map(|p| format!("{prefix}{p}")).collect()
}

/// The file module that `path`, written in `from`, names: its longest prefix that is
/// a module with a file of its own.
fn resolve(from: &Module, path: &[String], files: &BTreeMap<Module, PathBuf>) -> Option<Module> {
    let (mut base, mut rest) = (from.clone(), path);
    match path.first()?.as_str() {
        "crate" => (base, rest) = (Vec::new(), &path[1..]),
        "self" => rest = &path[1..],
        "super" => {
            while rest.first().is_some_and(|s| s == "super") {
                base.pop();
                rest = &rest[1..];
            }
        }
        child => {
            let mut candidate = from.clone();
            candidate.push(child.to_string());
            files.get(&candidate)?;
        }
    }
    let mut best = files.contains_key(&base).then(|| base.clone());
    for segment in rest {
        base.push(segment.clone());
        if !files.contains_key(&base) {
            break;
        }
        best = Some(base.clone());
    }
    best
}

/// The names between siblings: for each file's import of another file, the edge
/// between the two children of their deepest common folder.
fn sibling_edges(src: &Path) -> BTreeMap<Module, BTreeSet<Module>> {
    let files = module_files(src);
    let mut test_modules = BTreeSet::new();
    let mut codes = BTreeMap::new();
    for (module, path) in &files {
        let (code, tests) = without_tests(&code_only(&std::fs::read_to_string(path).unwrap()));
        test_modules.extend(tests.into_iter().map(|t| [module.clone(), vec![t]].concat()));
        codes.insert(module.clone(), code);
    }
    let mut edges: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
    for (from, code) in codes.iter().filter(|(m, _)| !test_modules.iter().any(|t| m.starts_with(t))) {
        for to in paths_in(code).iter().filter_map(|p| resolve(from, p, &files)) {
            let common = from.iter().zip(&to).take_while(|(a, b)| a == b).count();
            if from.len() > common && to.len() > common {
                edges.entry(from[..=common].to_vec()).or_default().insert(to[..=common].to_vec());
            }
        }
    }
    edges
}

/// One import circle, as the modules round it, if there is any.
fn a_circle(edges: &BTreeMap<Module, BTreeSet<Module>>) -> Option<Vec<Module>> {
    fn visit(
        at: &Module,
        edges: &BTreeMap<Module, BTreeSet<Module>>,
        done: &mut BTreeSet<Module>,
        trail: &mut Vec<Module>,
    ) -> Option<Vec<Module>> {
        if let Some(k) = trail.iter().position(|m| m == at) {
            return Some(trail[k..].to_vec());
        }
        if !done.insert(at.clone()) {
            return None;
        }
        trail.push(at.clone());
        for next in edges.get(at).into_iter().flatten() {
            if let Some(circle) = visit(next, edges, done, trail) {
                return Some(circle);
            }
        }
        trail.pop();
        None
    }
    let mut done = BTreeSet::new();
    edges.keys().find_map(|start| visit(start, edges, &mut done, &mut Vec::new()))
}

fn shown(circle: &[Module]) -> String {
    circle.iter().map(|m| m.join("/")).collect::<Vec<_>>().join(" -> ")
}

#[test]
fn no_module_of_src_is_on_an_import_circle() {
    let edges = sibling_edges(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"));
    assert!(
        edges.values().map(BTreeSet::len).sum::<usize>() > 100,
        "the scan found too few imports to be reading src/"
    );
    if let Some(circle) = a_circle(&edges) {
        panic!("import circle: {} -> back to the first", shown(&circle));
    }
}

#[test]
fn the_circle_scan_finds_circles_in_code_and_not_in_comments_strings_or_tests() {
    let dir = tempfile::tempdir().unwrap();
    let write = |path: &str, text: &str| {
        let path = dir.path().join(path);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    };
    write("lib.rs", "pub mod a;\npub mod b;\npub mod c;\n");
    write("a/mod.rs", "pub mod x;\npub mod y;\npub use x::X;\n");
    write("a/x.rs", "pub struct X;\n// use crate::b::B;\nconst S: &str = \"crate::b::B\";\n");
    write("a/y.rs", "use super::x::X;\n#[cfg(test)]\nmod tests { use crate::c::C; }\n");
    write("b.rs", "use crate::a::{x::X, y};\npub struct B(X);\n");
    write("c.rs", "pub struct C(crate::b::B);\nfn f<'a>(c: &'a char) -> char { '{' }\n");
    let edges = sibling_edges(dir.path());
    assert_eq!(edges.get(&vec!["b".to_string()]), Some(&BTreeSet::from([vec!["a".to_string()]])));
    assert!(a_circle(&edges).is_none(), "a false circle: {:?}", a_circle(&edges).map(|c| shown(&c)));

    // Inside a folder: y names x, and x, through a group, names y.
    write("a/x.rs", "use super::{y::helper};\npub struct X;\n");
    let circle = a_circle(&sibling_edges(dir.path())).expect("the circle x <-> y");
    assert_eq!(shown(&circle), "a/x -> a/y");

    // Between folders, round three: a -> c -> b -> a.
    write("a/x.rs", "pub struct X;\n");
    write("a/y.rs", "fn g() -> crate::c::C { todo!() }\n");
    let circle = a_circle(&sibling_edges(dir.path())).expect("the circle a -> c -> b");
    assert_eq!(shown(&circle), "a -> c -> b");
}
