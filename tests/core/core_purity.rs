//! The core stays pure and its layers point one way:
//! `terrain -> planning -> export -> {service, report}`.
//!
//! - `src/terrain`, `src/planning` and `src/export` name no async runtime, web
//!   framework, database, file or network I/O, and nothing from the service.
//! - Each layer names nothing from a layer above it: terrain names neither planning
//!   nor export, planning does not name export, and none of them the report or CLI.

use std::path::{Path, PathBuf};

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
const LAYERS: &[(&str, &[&str])] =
    &[("terrain", &["crate::planning", "crate::export"]), ("planning", &["crate::export"]), ("export", &[])];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Every `file:line: word` under `root` that names one of `words` in code (a line's
/// text before any `//`).
fn offences_in(root: &Path, words: &[&str]) -> Vec<String> {
    let mut files = Vec::new();
    rust_files(root, &mut files);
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
    let mut files = Vec::new();
    rust_files(&root, &mut files);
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
