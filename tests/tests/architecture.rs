//! ARCHITECTURE.md's crate diagram against the workspace's manifests: every arrow drawn is a
//! normal dependency between workspace crates, and every such dependency is drawn, so the
//! diagram cannot drift from the code. The layers' table lists every crate.

use std::collections::BTreeSet;
use std::process::Command;

const ARCHITECTURE: &str = include_str!("../../ARCHITECTURE.md");
/// The cross-crate test crate depends on everything and is not drawn.
const NOT_DRAWN: &str = "haptic-tests";

/// `(from, to)` for every `A --> B` line of the document's mermaid block.
fn drawn() -> BTreeSet<(String, String)> {
    let block = ARCHITECTURE
        .split("```mermaid\n")
        .nth(1)
        .and_then(|rest| rest.split("```").next())
        .expect("ARCHITECTURE.md has a ```mermaid block");
    block
        .lines()
        .filter_map(|line| line.trim().split_once(" --> "))
        .map(|(from, to)| (from.trim().to_owned(), to.trim().to_owned()))
        .collect()
}

/// The workspace's crates and their normal (and build) dependencies on each other.
fn manifests() -> (BTreeSet<String>, BTreeSet<(String, String)>) {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let manifest = concat!(env!("CARGO_MANIFEST_DIR"), "/../Cargo.toml");
    let out = Command::new(cargo)
        .args(["metadata", "--format-version", "1", "--no-deps", "--offline", "--manifest-path", manifest])
        .output()
        .expect("cargo metadata runs");
    assert!(out.status.success(), "cargo metadata: {}", String::from_utf8_lossy(&out.stderr));
    let metadata: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let packages = metadata["packages"].as_array().unwrap();
    let members: BTreeSet<String> = packages.iter().map(|p| p["name"].as_str().unwrap().to_owned()).collect();
    let mut edges = BTreeSet::new();
    for package in packages {
        let from = package["name"].as_str().unwrap();
        for dep in package["dependencies"].as_array().unwrap() {
            let to = dep["name"].as_str().unwrap();
            let normal = dep["kind"].is_null() || dep["kind"] == "build";
            if normal && members.contains(to) && from != NOT_DRAWN {
                edges.insert((from.to_owned(), to.to_owned()));
            }
        }
    }
    (members, edges)
}

#[test]
fn the_crate_diagram_is_the_manifests_dependencies() {
    let (_, actual) = manifests();
    let drawn = drawn();
    let missing: Vec<_> = actual.difference(&drawn).collect();
    let extra: Vec<_> = drawn.difference(&actual).collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "ARCHITECTURE.md's diagram is out of date:\n  not drawn: {missing:?}\n  drawn but not a dependency: {extra:?}"
    );
}

#[test]
fn the_layers_table_lists_every_crate() {
    let (members, _) = manifests();
    for member in members.iter().filter(|m| *m != NOT_DRAWN) {
        let row = format!("| `{member}` |");
        assert!(ARCHITECTURE.contains(&row), "ARCHITECTURE.md's table has no row for {member}");
    }
}

#[test]
fn the_diagram_parser_sees_the_arrows() {
    // guards the two tests above against a parser that finds nothing
    let drawn = drawn();
    assert!(drawn.contains(&("haptic-driver".to_owned(), "haptic-hal".to_owned())));
    assert!(drawn.len() > 20, "{drawn:?}");
}
