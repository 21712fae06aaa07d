//! The repository's documents hold together: every relative link of README.md and
//! docs/ reaches a file (and a heading, when it names one), and every citation of
//! the specification in the code (`docs/spec.md §n`) names a section it has.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every file under `dir` whose extension is `ext` (the import-circle scan walks
/// `src/` with it too).
pub(crate) fn files_under(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == ext) {
                out.push(path);
            }
        }
    }
    out
}

/// The markdown files of the repository's documentation.
fn documents() -> Vec<PathBuf> {
    let mut out = vec![root().join("README.md")];
    out.extend(files_under(&root().join("docs"), "md"));
    out
}

/// GitHub's anchor of a heading: lower case, spaces to `-`, other punctuation dropped.
fn anchor_of(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

/// The anchors of a markdown text's headings (outside code blocks).
fn anchors(text: &str) -> BTreeSet<String> {
    let mut fenced = false;
    let mut out = BTreeSet::new();
    for line in text.lines() {
        if line.starts_with("```") {
            fenced = !fenced;
        } else if !fenced && line.starts_with('#') {
            out.insert(anchor_of(line.trim_start_matches('#')));
        }
    }
    out
}

/// The targets of the inline links `[text](target)` of a markdown text, outside code.
fn link_targets(text: &str) -> Vec<String> {
    let mut fenced = false;
    let mut out = Vec::new();
    for line in text.lines() {
        if line.starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        let mut rest = line;
        while let Some(at) = rest.find("](") {
            let after = &rest[at + 2..];
            let Some(end) = after.find(')') else { break };
            out.push(after[..end].to_string());
            rest = &after[end..];
        }
    }
    out
}

/// Every broken relative link of `doc`, as `doc: target (why)`.
fn broken_links(doc: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(doc).unwrap();
    let mut broken = Vec::new();
    for target in link_targets(&text) {
        if target.contains("://") || target.starts_with("mailto:") {
            continue;
        }
        let (file, anchor) = target.split_once('#').unwrap_or((&target, ""));
        let path = if file.is_empty() { doc.to_path_buf() } else { doc.parent().unwrap().join(file) };
        let why = if !path.exists() {
            Some("no such file")
        } else if !anchor.is_empty() && path.extension().is_some_and(|e| e == "md") {
            let headings = anchors(&std::fs::read_to_string(&path).unwrap());
            (!headings.contains(anchor)).then_some("no such heading")
        } else {
            None
        };
        if let Some(why) = why {
            broken.push(format!("{}: {target} ({why})", doc.display()));
        }
    }
    broken
}

#[test]
fn every_relative_link_of_the_docs_reaches_its_file_and_heading() {
    let docs = documents();
    assert!(docs.len() >= 8, "found only {} documents", docs.len());
    let broken: Vec<String> = docs.iter().flat_map(|d| broken_links(d)).collect();
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn the_link_check_finds_a_missing_file_and_a_missing_heading() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("b.md"), "# The `b` file: its title\n## Two\n").unwrap();
    let a = dir.path().join("a.md");
    let text = "[ok](b.md) [ok](b.md#the-b-file-its-title) [ok](#here) [web](https://example.org/x)\n\
                # Here\n[gone](c.md) [bad](b.md#three)\n```\n[code](d.md)\n```\n";
    std::fs::write(&a, text).unwrap();
    let broken = broken_links(&a);
    assert_eq!(broken.len(), 2, "{broken:?}");
    assert!(broken[0].ends_with("c.md (no such file)"), "{broken:?}");
    assert!(broken[1].ends_with("b.md#three (no such heading)"), "{broken:?}");
}

/// The section numbers `docs/spec.md` has (`## n. Title`).
fn spec_sections() -> BTreeSet<u32> {
    let spec = std::fs::read_to_string(root().join("docs/spec.md")).unwrap();
    spec.lines()
        .filter_map(|l| l.strip_prefix("## "))
        .filter_map(|l| l.split_once('.').and_then(|(n, _)| n.parse().ok()))
        .collect()
}

/// The sections cited as `docs/spec.md §n` or `§n-m` in a text.
fn cited_sections(text: &str) -> Vec<u32> {
    let mut out = Vec::new();
    for (at, m) in text.match_indices("docs/spec.md §") {
        let digits: String = text[at + m.len()..].chars().take_while(|c| c.is_ascii_digit() || *c == '-').collect();
        let mut ends = digits.split('-').filter_map(|d| d.parse::<u32>().ok());
        if let Some(first) = ends.next() {
            out.extend(first..=ends.next().unwrap_or(first));
        }
    }
    out
}

#[test]
fn every_citation_of_the_spec_in_the_code_names_one_of_its_sections() {
    let sections = spec_sections();
    assert_eq!(sections, (1..=11).collect(), "docs/spec.md keeps the sections 1 to 11");
    let files: Vec<PathBuf> =
        ["src", "tests", "benches", "examples"].iter().flat_map(|dir| files_under(&root().join(dir), "rs")).collect();
    let mut cited = 0;
    let mut wrong = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let needle = ["SP", "EC "].concat();
        let old_style = text
            .match_indices(&needle)
            .any(|(at, m)| text[at + m.len()..].starts_with(|c: char| c.is_ascii_digit() || c == 's'));
        assert!(!old_style, "{} cites the spec the old way (name docs/spec.md §n)", f.display());
        for n in cited_sections(&text) {
            cited += 1;
            if !sections.contains(&n) {
                wrong.push(format!("{}: §{n}", f.display()));
            }
        }
    }
    assert!(cited >= 30, "found only {cited} citations");
    assert!(wrong.is_empty(), "citations of sections docs/spec.md does not have:\n{}", wrong.join("\n"));
    assert_eq!(cited_sections("see docs/spec.md §2-4 and docs/spec.md §9."), vec![2, 3, 4, 9]);
}
