//! The planning core stays pure: no async runtime, web framework, database, file
//! or network I/O, and nothing from the service (dependencies point one way).

use std::path::Path;

const FORBIDDEN: &[&str] = &[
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
    "async fn",
    ".await",
];

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn planning_names_no_io_async_or_service() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/planning");
    let mut files = Vec::new();
    rust_files(&root, &mut files);
    assert!(files.len() > 10, "found only {} files under {}", files.len(), root.display());
    let mut offences = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for (n, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for word in FORBIDDEN {
                if code.contains(word) {
                    offences.push(format!("{}:{}: {word}", f.display(), n + 1));
                }
            }
        }
    }
    assert!(offences.is_empty(), "the core must stay pure:\n{}", offences.join("\n"));
}
