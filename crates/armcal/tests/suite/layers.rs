//! The library's modules import only downwards, checked on two levels from the sources
//! (so a new upward import fails here):
//! - files: the graph of `crate::…` and `super::…` references between the files of
//!   `src/` (each file is the module it declares) has no cycle;
//! - layers: the top-level folders import only the layers the import table of
//!   docs/architecture.md allows (read from it);
//! - files: docs/architecture.md's file table lists every file of `src/`, and nothing
//!   else.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

type Graph = BTreeMap<String, BTreeSet<String>>;

/// Every module path of `src/` (`model::planar::arm`, `estimate`, …) with its file's text.
fn modules() -> BTreeMap<String, String> {
    fn walk(dir: &Path, prefix: &str, out: &mut BTreeMap<String, String>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            let stem = path.file_stem().unwrap().to_string_lossy().to_string();
            let join = |s: &str| {
                if prefix.is_empty() {
                    s.to_string()
                } else {
                    format!("{prefix}::{s}")
                }
            };
            if path.is_dir() {
                walk(&path, &join(&stem), out);
            } else if stem == "mod" {
                out.insert(prefix.to_string(), std::fs::read_to_string(&path).unwrap());
            } else if !(stem == "lib" && prefix.is_empty()) {
                out.insert(join(&stem), std::fs::read_to_string(&path).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"), "", &mut out);
    out
}

/// The longest module path that `path` (a `::`-separated reference) starts with.
fn resolve(path: &[String], known: &BTreeMap<String, String>) -> Option<String> {
    (1..=path.len())
        .rev()
        .map(|k| path[..k].join("::"))
        .find(|p| known.contains_key(p))
}

/// module → the modules its code references (doc comments excepted: a doc link names a
/// module without importing it).
fn file_graph() -> Graph {
    let mods = modules();
    let mut graph = Graph::new();
    for (module, text) in &mods {
        let deps = graph.entry(module.clone()).or_default();
        // `use super::*` is a unit-test module's view of its own file.
        let code = text
            .lines()
            .filter(|l| !l.trim_start().starts_with("//") && l.trim() != "use super::*;");
        for line in code {
            for (kw, base) in [
                ("crate::", Vec::<String>::new()),
                ("super::", {
                    let mut b: Vec<String> = module.split("::").map(String::from).collect();
                    b.pop();
                    b
                }),
            ] {
                for (i, _) in line.match_indices(kw) {
                    if kw == "super::" && line[..i].ends_with("::") {
                        continue;
                    }
                    let rest: String = line[i + kw.len()..]
                        .chars()
                        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == ':')
                        .collect();
                    let mut path = base.clone();
                    path.extend(rest.split("::").filter(|s| !s.is_empty()).map(String::from));
                    if let Some(target) = resolve(&path, &mods).filter(|t| t != module) {
                        deps.insert(target);
                    }
                }
            }
            // A folder's mod.rs names its children by relative paths (`pub use
            // exchange::…`): those are edges too, so a child that imports its parent
            // back closes a cycle.
            for child in mods.keys().filter(|k| is_child(k, module)) {
                let name = child.rsplit("::").next().unwrap_or("");
                let pat = format!("{name}::");
                for (i, _) in line.match_indices(&pat) {
                    let before = line[..i].chars().last();
                    let relative = before.is_none_or(|c| !(c.is_ascii_alphanumeric() || c == '_' || c == ':'))
                        || line[..i].ends_with("self::");
                    if relative {
                        deps.insert(child.clone());
                    }
                }
            }
        }
    }
    graph
}

/// True when `child` is a direct child module of `parent` ("" is the crate root).
fn is_child(child: &str, parent: &str) -> bool {
    let rest = if parent.is_empty() {
        Some(child)
    } else {
        child.strip_prefix(parent).and_then(|r| r.strip_prefix("::"))
    };
    rest.is_some_and(|r| !r.is_empty() && !r.contains("::"))
}

/// The layer (top-level folder or file) of a module path.
fn layer(module: &str) -> String {
    module.split("::").next().unwrap_or("").to_string()
}

/// A cycle of the graph, if it has one (depth-first search with colours).
fn find_cycle(graph: &Graph) -> Option<Vec<String>> {
    fn dfs(g: &Graph, v: &str, state: &mut BTreeMap<String, u8>, stack: &mut Vec<String>) -> Option<Vec<String>> {
        state.insert(v.to_string(), 1);
        stack.push(v.to_string());
        for w in g.get(v).into_iter().flatten() {
            match state.get(w.as_str()).copied().unwrap_or(0) {
                1 => {
                    let at = stack.iter().position(|s| s == w).unwrap_or(0);
                    let mut c = stack[at..].to_vec();
                    c.push(w.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = dfs(g, w, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(v.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for v in graph.keys() {
        if state.get(v.as_str()).copied().unwrap_or(0) == 0 {
            if let Some(c) = dfs(graph, v, &mut state, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

/// docs/architecture.md.
fn architecture() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/architecture.md")).unwrap()
}

/// The rows of the Markdown table whose header row starts with `| {first} |`: each
/// row's first cell and the text of its second.
fn table(doc: &str, first: &str) -> Vec<(String, String)> {
    let header = format!("| {first} |");
    let mut rows = vec![];
    let mut inside = false;
    for line in doc.lines() {
        if line.starts_with(&header) {
            inside = true;
            continue;
        }
        if !inside {
            continue;
        }
        if !line.starts_with('|') {
            break;
        }
        let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        if cells.len() >= 2 && !cells[0].starts_with("---") {
            rows.push((cells[0].to_string(), cells[1].to_string()));
        }
    }
    rows
}

/// The names in backquotes of a cell: `` `a`, `b.rs` (c) `` → a, b.rs.
fn quoted(cell: &str) -> Vec<String> {
    cell.split('`').skip(1).step_by(2).map(str::to_string).collect()
}

/// Which layers each layer may import: the import table of docs/architecture.md.
fn allowed() -> BTreeMap<String, Vec<String>> {
    let rows = table(&architecture(), "layer");
    assert!(rows.len() >= 12, "the import table of docs/architecture.md: {rows:?}");
    rows.into_iter()
        .map(|(layer, deps)| (quoted(&layer).concat(), quoted(&deps)))
        .collect()
}

/// The files of `src/` relative to it.
fn source_files() -> BTreeSet<String> {
    fn walk(dir: &Path, prefix: &str, out: &mut BTreeSet<String>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().to_string();
            if path.is_dir() {
                walk(&path, &format!("{prefix}{name}/"), out);
            } else if name.ends_with(".rs") {
                out.insert(format!("{prefix}{name}"));
            }
        }
    }
    let mut out = BTreeSet::new();
    walk(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"), "", &mut out);
    out
}

#[test]
fn the_file_table_lists_every_source_file() {
    let mut listed = BTreeSet::new();
    for (folder, files) in table(&architecture(), "folder") {
        let prefix = match quoted(&folder).first() {
            Some(f) => f.clone(),
            None => String::new(),
        };
        for f in quoted(&files).into_iter().filter(|f| f.ends_with(".rs")) {
            assert!(listed.insert(format!("{prefix}{f}")), "{prefix}{f} is listed twice");
        }
    }
    let actual = source_files();
    let missing: Vec<_> = actual.difference(&listed).collect();
    let stale: Vec<_> = listed.difference(&actual).collect();
    assert!(
        missing.is_empty() && stale.is_empty(),
        "docs/architecture.md's file table: not listed {missing:?}, listed but absent {stale:?}"
    );
}

#[test]
fn files_import_without_cycles() {
    let graph = file_graph();
    assert!(graph.len() > 40, "the sources were read: {:?}", graph.keys());
    assert!(
        graph["estimate::planar::exact"].contains("estimate::identification"),
        "{:?}",
        graph["estimate::planar::exact"]
    );
    if let Some(c) = find_cycle(&graph) {
        panic!("import cycle: {}", c.join(" -> "));
    }
}

#[test]
fn layers_import_only_the_layers_below() {
    let allowed = allowed();
    let mut layers = Graph::new();
    for (module, deps) in file_graph() {
        for d in deps {
            let (a, b) = (layer(&module), layer(&d));
            if a != b {
                layers.entry(a).or_default().insert(b);
            }
        }
    }
    for (a, deps) in &layers {
        let ok = allowed
            .get(a.as_str())
            .unwrap_or_else(|| panic!("layer {a} is not in the table of docs/architecture.md"));
        for b in deps {
            assert!(
                ok.contains(b),
                "{a} imports {b}, which its row of docs/architecture.md does not name"
            );
        }
    }
    assert!(find_cycle(&layers).is_none());
    // The errors import nothing but their own payloads.
    assert!(!layers.contains_key("error"), "error imports {:?}", layers.get("error"));
}

#[test]
#[ignore = "prints the graphs"]
fn print_graphs() {
    for (m, d) in file_graph() {
        println!("{m} -> {d:?}");
    }
}

#[test]
fn the_cycle_finder_finds_a_cycle() {
    let mut g = Graph::new();
    g.entry("a".into()).or_default().insert("b".into());
    g.entry("b".into()).or_default().insert("c".into());
    g.entry("c".into()).or_default().insert("a".into());
    assert_eq!(find_cycle(&g).unwrap(), ["a", "b", "c", "a"]);
    g.get_mut("c").unwrap().clear();
    assert!(find_cycle(&g).is_none());
}

#[test]
fn references_resolve_to_the_longest_module() {
    let mods: BTreeMap<String, String> = [
        ("model".to_string(), String::new()),
        ("model::planar::arm".to_string(), String::new()),
    ]
    .into();
    let p = |s: &str| s.split("::").map(String::from).collect::<Vec<_>>();
    assert_eq!(
        resolve(&p("model::planar::arm::PlanarArm"), &mods).as_deref(),
        Some("model::planar::arm")
    );
    assert_eq!(resolve(&p("model::Plan"), &mods).as_deref(), Some("model"));
    assert_eq!(resolve(&p("nothing"), &mods), None);
}
