//! The library's layout (issue 44, README "Layout"): `src/` holds rooms named after SPEC's
//! concepts, each a folder whose `mod.rs` opens by saying what it is for, and nothing loose
//! but `main.rs`, `lib.rs`, `error.rs` and `options.rs`; no source file is over 900 lines;
//! the rooms depend on each other one way, down the layers below (no cycle, no room
//! importing one above it); the library knows nothing of clap.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The rooms from the bottom layer up: a room may import only rooms before it.
const LAYERS: [&str; 12] = [
    "error",     // the library's one error type
    "base",      // files written whole, the seeded RNG, enums by name
    "gpu",       // the device layer of the GPU scorer and renderer
    "cloud",     // points in: formats, normals, hull, segmentation, scans
    "gripper",   // the jaw, box grippers, presets, MJCF/URDF import
    "poses",     // poses, sampling, the reach cone
    "views",     // what a camera did not see: depth images, completion
    "score",     // each pose scored: CPU twin, GPU, holding, robustness
    "map",       // the scored map: columns, tables, reading back, the pipeline
    "render",    // pictures, pages, glTF
    "workflows", // plan, calibrate, validate, compare, best, sweep, batch, bench
    "options",   // the one options table, for the CLI and Python
];

/// The files at `src/`'s root besides the rooms.
const ROOT_FILES: [&str; 4] = ["main.rs", "lib.rs", "error.rs", "options.rs"];

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn rust_files(dir: &Path, files: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, files);
        } else if path.extension().is_some_and(|e| e == "rs") {
            files.push(path);
        }
    }
}

/// Each room of the library (the CLI excluded) and the rooms its code names as `crate::…`,
/// outside its unit tests.
fn dependencies() -> BTreeMap<String, BTreeSet<String>> {
    let src = src();
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut deps: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for file in files {
        let rel = file.strip_prefix(&src).unwrap();
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let room = first.trim_end_matches(".rs").to_string();
        if ["main", "lib", "cli"].contains(&room.as_str()) {
            continue;
        }
        let text = std::fs::read_to_string(&file).unwrap();
        let code = text.split("#[cfg(test)]").next().unwrap();
        assert!(
            !code.contains("crate::{"),
            "{}: import each room by its path (crate::room::…), not crate::{{…}}",
            rel.display()
        );
        let entry = deps.entry(room.clone()).or_default();
        for (i, _) in code.match_indices("crate::") {
            let name: String = code[i + 7..]
                .chars()
                .take_while(|c| c.is_ascii_lowercase() || *c == '_')
                .collect();
            if !name.is_empty() && name != room {
                entry.insert(name);
            }
        }
    }
    deps
}

#[test]
fn the_rooms_import_only_the_layers_below_them() {
    let deps = dependencies();
    let rooms: BTreeSet<&str> = deps.keys().map(String::as_str).collect();
    let layered: BTreeSet<&str> = LAYERS.iter().copied().collect();
    assert_eq!(
        rooms, layered,
        "every room has its place in LAYERS, and only rooms"
    );
    let rank = |m: &str| LAYERS.iter().position(|l| *l == m);
    for (room, imports) in &deps {
        let own = rank(room).unwrap();
        for import in imports {
            let Some(other) = rank(import) else {
                panic!("{room} imports crate::{import}, which is no room (use the room's path)");
            };
            assert!(
                other < own,
                "{room} (layer {own}) imports {import} (layer {other}): imports run down the layers"
            );
        }
    }
    // The leaves stay leaves.
    assert!(deps["error"].is_empty(), "{:?}", deps["error"]);
    assert_eq!(deps["base"], BTreeSet::from(["error".to_string()]));
}

#[test]
fn the_root_holds_only_the_rooms_and_four_files() {
    for entry in std::fs::read_dir(src()).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if path.is_dir() {
            let mod_rs = path.join("mod.rs");
            let text = std::fs::read_to_string(&mod_rs)
                .unwrap_or_else(|_| panic!("src/{name}/ has no mod.rs"));
            assert!(
                text.starts_with("//! "),
                "src/{name}/mod.rs does not open by saying what the room is for"
            );
        } else {
            assert!(
                ROOT_FILES.contains(&name.as_str()),
                "src/{name} lies loose at the root: put it in the room of its concept"
            );
        }
    }
}

#[test]
fn no_source_file_is_over_900_lines() {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let long: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let lines = std::fs::read_to_string(f).unwrap().lines().count();
            (lines > 900).then(|| format!("{} ({lines})", f.display()))
        })
        .collect();
    assert!(long.is_empty(), "split by concept: {long:?}");
}

#[test]
fn the_library_knows_nothing_of_clap() {
    let src = src();
    let mut stack = vec![src.clone()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                if path.file_name().is_some_and(|n| n != "cli") {
                    stack.push(path);
                }
            } else if path.file_name().is_some_and(|n| n != "main.rs") {
                let text = std::fs::read_to_string(&path).unwrap();
                assert!(!text.contains("clap"), "{} uses clap", path.display());
            }
        }
    }
}

#[test]
fn the_integration_tests_run_the_binary_through_one_helper() {
    let tests = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests");
    let mut files = Vec::new();
    rust_files(&tests, &mut files);
    for file in files {
        if file.starts_with(tests.join("common")) {
            continue;
        }
        let text = std::fs::read_to_string(&file).unwrap();
        assert!(
            !text.contains(concat!("CARGO_BIN_", "EXE_graspmap")),
            "{} runs the binary itself: use common::cli",
            file.display()
        );
    }
}
