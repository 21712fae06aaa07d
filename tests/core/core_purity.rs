//! The core stays pure and its layers point one way:
//! `terrain -> planning -> {request, export} -> {service, report, cli}`.
//!
//! - `src/terrain`, `src/planning`, `src/request` and `src/export` name no async
//!   runtime, web framework, database, file or network I/O, and nothing from the
//!   service.
//! - Each layer names nothing from a layer above it: terrain names neither planning
//!   nor export, planning does not name export, the request layer (missions read and
//!   checked once, below HTTP) does not name export, and none of them the report or
//!   CLI.
//! - Inside `src/planning` the floors point one way too (see [`FLOORS`]): every
//!   import names its floor (`crate::planning::space::...`, no short alias, no
//!   `super::` out of the floor), and no floor names one above it or beside it.

use std::path::Path;

use crate::repository_docs::files_under;

/// Words no file of the pure layers may contain (outside comments).
const IMPURE: &[&str] = &[
    "tokio",
    "axum",
    "tower",
    "hyper",
    "sqlx",
    "rusqlite",
    "reqwest",
    "std::fs",
    "std::net",
    "std::process",
    "File::",
    "crate::service",
    "crate::cli",
    "crate::report",
    "async fn",
    ".await",
];

/// Each pure layer with the layers above it, which it must not name.
const LAYERS: &[(&str, &[&str])] = &[
    ("terrain", &["crate::planning", "crate::request", "crate::export"]),
    ("planning", &["crate::request", "crate::export"]),
    ("request", &["crate::export"]),
    ("export", &["crate::request"]),
];

/// Every `file:line: word` under `root` that names one of `words` in code (a line's
/// text before any `//`).
fn offences_in(root: &Path, words: &[&str]) -> Vec<String> {
    let files = files_under(root, "rs");
    let mut found = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for (n, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for word in words {
                if code.contains(word) {
                    found.push(format!("{}:{}: {word}", f.display(), n + 1));
                }
            }
        }
    }
    found
}

/// [`offences_in`] over one layer's folder, which must hold its modules.
fn offences(layer: &str, words: &[&str]) -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src").join(layer);
    let files = files_under(&root, "rs");
    assert!(files.len() >= 5, "found only {} files under {}", files.len(), root.display());
    offences_in(&root, words)
}

#[test]
fn the_pure_layers_name_no_io_async_or_service() {
    let found: Vec<String> = LAYERS.iter().flat_map(|(layer, _)| offences(layer, IMPURE)).collect();
    assert!(found.is_empty(), "the core must stay pure:\n{}", found.join("\n"));
}

#[test]
fn no_layer_names_a_layer_above_it() {
    let found: Vec<String> = LAYERS.iter().flat_map(|(layer, above)| offences(layer, above)).collect();
    assert!(found.is_empty(), "dependencies must point one way (terrain -> planning -> export):\n{}", found.join("\n"));
}

#[test]
fn the_scan_finds_an_upward_import_in_code_and_not_in_comments() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("inner")).unwrap();
    std::fs::write(dir.path().join("a.rs"), "//! crate::export in a doc\nuse crate::grid;\n").unwrap();
    std::fs::write(dir.path().join("inner/b.rs"), "fn f() {}\nuse crate::export::geojson; // ok\n").unwrap();
    let found = offences_in(dir.path(), &["crate::export"]);
    assert_eq!(found.len(), 1, "{found:?}");
    assert!(found[0].ends_with("b.rs:2: crate::export"), "{found:?}");
}

/// The floors of `src/planning`, lowest first, with their level: a floor may name
/// only floors of a lower level (`space` and `coordination` share level 2 and do not
/// name each other).
const FLOORS: &[(&str, u8)] = &[
    ("model", 1),
    ("space", 2),
    ("coordination", 2),
    ("search", 3),
    ("planners", 4),
    ("flyable", 5),
    ("fleet", 6),
    ("plan", 7),
];

/// The module names that follow `crate::planning::` in a line of code.
fn planning_modules_named(code: &str) -> Vec<String> {
    code.match_indices("crate::planning::")
        .map(|(at, m)| {
            let rest = &code[at + m.len()..];
            rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_' || *c == '{').collect::<String>()
        })
        .collect()
}

/// The most `super::` in a row on a line of code.
fn supers_in_a_row(code: &str) -> usize {
    let mut most = 0;
    for (at, _) in code.match_indices("super::") {
        if at >= 7 && &code[at - 7..at] == "super::" {
            continue;
        }
        let n = code[at..].split("::").take_while(|s| *s == "super").count();
        most = most.max(n);
    }
    most
}

/// Every `file:line: why` of one floor that names a floor at or above its own, an
/// alias of the facade instead of a floor, or leaves its folder by `super::`.
fn floor_offences(root: &Path, floor: &str, level: u8) -> Vec<String> {
    let files = files_under(&root.join(floor), "rs");
    let mut found = Vec::new();
    for f in &files {
        let rel = f.strip_prefix(root.join(floor)).unwrap();
        // The file's module depth below `planning`: `floor/mod.rs` is 1, `floor/x.rs` 2.
        let depth = 1 + rel.components().count() - usize::from(rel.ends_with("mod.rs"));
        let text = std::fs::read_to_string(f).unwrap();
        let mut inline_module = false;
        for (n, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            let at = format!("{}:{}", f.display(), n + 1);
            // An inline `mod tests {` at column 0 is one module deeper, to its `}`.
            if code.ends_with('{')
                && code.trim_start_matches("pub(crate) ").trim_start_matches("pub ").starts_with("mod ")
            {
                inline_module = true;
            } else if code == "}" {
                inline_module = false;
            }
            let depth = depth + usize::from(inline_module);
            for name in planning_modules_named(code) {
                match FLOORS.iter().find(|(fl, _)| *fl == name) {
                    Some((other, l)) if *other != floor && *l >= level => {
                        found.push(format!("{at}: names {other}, not below {floor}"))
                    }
                    Some(_) => {}
                    None => found.push(format!("{at}: names crate::planning::{name}, not a floor")),
                }
            }
            if supers_in_a_row(code) >= depth {
                found.push(format!("{at}: super:: leaves the floor {floor}"));
            }
        }
    }
    found
}

#[test]
fn each_planning_floor_names_only_the_floors_below_it() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/planning");
    let mut folders: Vec<String> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    folders.sort();
    let mut floors: Vec<String> = FLOORS.iter().map(|(f, _)| f.to_string()).collect();
    floors.sort();
    assert_eq!(folders, floors, "every folder of src/planning is a floor");
    let found: Vec<String> = FLOORS.iter().flat_map(|(floor, level)| floor_offences(&root, floor, *level)).collect();
    assert!(found.is_empty(), "the planning floors must point down:\n{}", found.join("\n"));
}

#[test]
fn the_floor_scan_finds_upward_sideways_aliased_and_escaping_imports() {
    let dir = tempfile::tempdir().unwrap();
    for (floor, _) in FLOORS {
        std::fs::create_dir(dir.path().join(floor)).unwrap();
    }
    std::fs::create_dir(dir.path().join("space/inner")).unwrap();
    let write = |path: &str, text: &str| std::fs::write(dir.path().join(path), text).unwrap();
    write("space/mod.rs", "use crate::planning::model::mission::Mission;\nuse crate::planning::search::astar;\n");
    write("space/threat.rs", "use super::Surface; // fine\nuse crate::planning::coordination::Interval;\n");
    write("space/inner/deep.rs", "use super::super::x;\nuse super::super::super::plan::y;\n");
    write("space/tiles.rs", "mod tests {\n    use super::super::Surface;\n}\nuse super::super::plan;\n");
    write("plan/mod.rs", "use crate::planning::mission::Mission;\nuse super::fleet;\n// crate::planning::x\n");
    let mut space = floor_offences(dir.path(), "space", 2);
    space.sort();
    let ends = ["deep.rs:2: super:: leaves the floor space", "mod.rs:2: names search, not below space"];
    let ends = [
        &ends[..],
        &["threat.rs:2: names coordination, not below space", "tiles.rs:4: super:: leaves the floor space"],
    ];
    let ends: Vec<&str> = ends.concat();
    assert_eq!(space.len(), ends.len(), "{space:?}");
    for (got, want) in space.iter().zip(&ends) {
        assert!(got.ends_with(want), "{got} against {want}");
    }
    let plan = floor_offences(dir.path(), "plan", 7);
    assert_eq!(plan.len(), 2, "{plan:?}");
    assert!(plan[0].ends_with("mod.rs:1: names crate::planning::mission, not a floor"), "{plan:?}");
    assert!(plan[1].ends_with("mod.rs:2: super:: leaves the floor plan"), "{plan:?}");
}
