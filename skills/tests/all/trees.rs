//! Every shipped tree loads; the embedded list matches `trees/`.

use cablebt_skills::{NodeLibrary, PRIMITIVES, TreeLibrary, refresh_tree_models};

use crate::harness::trees_dir;

#[test]
fn every_file_in_trees_loads() {
    let nodes = NodeLibrary::standard();
    let lib = TreeLibrary::load_dir(&trees_dir(), &nodes).unwrap_or_else(|e| panic!("{e}"));
    for id in lib.tree_ids() {
        let def = lib.tree_def(&id).unwrap();
        assert!(def.len() > 1, "tree {id} is empty");
    }
    for p in PRIMITIVES {
        assert!(
            lib.tree_ids().iter().any(|t| t == p),
            "primitive {p} missing"
        );
    }
}

#[test]
fn builtin_list_matches_trees_dir() {
    let nodes = NodeLibrary::standard();
    let builtin = TreeLibrary::builtin(&nodes).unwrap();
    let mut embedded: Vec<String> = builtin
        .sources()
        .iter()
        .map(|(f, _)| f.trim_start_matches("trees/").to_string())
        .collect();
    let mut on_disk: Vec<String> = std::fs::read_dir(trees_dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".xml"))
        .collect();
    embedded.sort();
    on_disk.sort();
    assert_eq!(embedded, on_disk, "add new tree files to BUILTIN_TREES");
    for (file, text) in builtin.sources() {
        let disk =
            std::fs::read_to_string(trees_dir().join(file.trim_start_matches("trees/"))).unwrap();
        assert_eq!(&disk, text, "{file} differs from its embedded copy");
    }
}

#[test]
fn builtin_baseline_list_matches_its_dir() {
    let nodes = NodeLibrary::standard();
    let builtin = TreeLibrary::builtin_baseline(&nodes).unwrap();
    let dir = trees_dir().join("baseline");
    let mut embedded: Vec<String> = builtin
        .sources()
        .iter()
        .map(|(f, _)| f.trim_start_matches("trees/baseline/").to_string())
        .collect();
    let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".xml"))
        .collect();
    embedded.sort();
    on_disk.sort();
    assert_eq!(
        embedded, on_disk,
        "add new tree files to BUILTIN_BASELINE_TREES"
    );
    for (file, text) in builtin.sources() {
        let disk =
            std::fs::read_to_string(dir.join(file.trim_start_matches("trees/baseline/"))).unwrap();
        assert_eq!(&disk, text, "{file} differs from its embedded copy");
    }
    for p in PRIMITIVES {
        assert!(
            builtin.tree_ids().iter().any(|t| t == p),
            "baseline {p} missing"
        );
    }
}

#[test]
fn tree_models_are_current() {
    let nodes = NodeLibrary::standard();
    let tactile = TreeLibrary::builtin(&nodes).unwrap();
    let baseline = TreeLibrary::builtin_baseline(&nodes).unwrap();
    for (file, text) in tactile.sources().iter().chain(baseline.sources()) {
        let fresh = refresh_tree_models(file, text, &nodes).unwrap();
        assert!(
            fresh == *text,
            "{file}: <TreeNodesModel> is stale; run `cargo test -p cablebt-skills -- --ignored regenerate_tree_models`"
        );
    }
}

/// Rewrites the models of `trees/*.xml` and `trees/baseline/*.xml` from the node library.
#[test]
#[ignore = "rewrites trees/*.xml; run after changing a leaf's ports"]
fn regenerate_tree_models() {
    let nodes = NodeLibrary::standard();
    let entries = std::fs::read_dir(trees_dir())
        .unwrap()
        .chain(std::fs::read_dir(trees_dir().join("baseline")).unwrap());
    for entry in entries {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "xml") {
            let text = std::fs::read_to_string(&path).unwrap();
            let fresh = refresh_tree_models(&path.display().to_string(), &text, &nodes).unwrap();
            std::fs::write(&path, fresh).unwrap();
        }
    }
}

#[test]
fn readme_lists_every_node_type() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    for spec in NodeLibrary::standard().specs() {
        assert!(
            readme.contains(&format!("`{}`", spec.name)),
            "README's node tables lack `{}`",
            spec.name
        );
    }
}
