//! The scenarios of the repository's `scenarios/` folder, compiled into the program so
//! that every command works from any folder once installed (`sedof validate`, `sedof
//! run quick-release`). A scenario is found by its name (`quick-release`,
//! `guenther2007/quickrelease-200`) or by its path in the repository
//! (`scenarios/quick-release.json`); see [`find`]. A test checks that [`ALL`] lists
//! exactly the files of `scenarios/`, so a new file cannot be forgotten.

/// One compiled-in scenario file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shipped {
    /// Its path below `scenarios/`, e.g. `guenther2007/quickrelease-200.json`.
    pub file: &'static str,
    /// The file's text, as in the repository.
    pub text: &'static str,
}

impl Shipped {
    /// Its name: the path below `scenarios/` without `.json` (`quick-release`,
    /// `guenther2007/quickrelease-200`).
    pub fn name(&self) -> &'static str {
        self.file.strip_suffix(".json").unwrap_or(self.file)
    }

    /// Its path in the repository, e.g. `scenarios/quick-release.json`.
    pub fn repo_path(&self) -> String {
        format!("scenarios/{}", self.file)
    }

    /// The scenario's `description` field (empty when it has none).
    pub fn description(&self) -> String {
        serde_json::from_str::<serde_json::Value>(self.text)
            .ok()
            .and_then(|v| v.get("description").and_then(|d| d.as_str()).map(str::to_string))
            .unwrap_or_default()
    }
}

macro_rules! shipped {
    ($file:literal) => {
        Shipped { file: $file, text: include_str!(concat!("../../../../scenarios/", $file)) }
    };
}

/// Every shipped scenario, top-level files first, then the sub-folders, each sorted.
pub const ALL: &[Shipped] = &[
    shipped!("eccentric-katz.json"),
    shipped!("eccentric-stretch.json"),
    shipped!("gearing-median-piglet.json"),
    shipped!("isometric-tetanus-first-order.json"),
    shipped!("isometric-tetanus-hatze.json"),
    shipped!("isometric-tetanus.json"),
    shipped!("isotonic-clamp.json"),
    shipped!("isovelocity-ramp.json"),
    shipped!("length-steps.json"),
    shipped!("passive-stretch-pee.json"),
    shipped!("quick-release-ringing.json"),
    shipped!("quick-release-serial-damping.json"),
    shipped!("quick-release.json"),
    shipped!("se-loading-unloading.json"),
    shipped!("guenther2007/concentric-100.json"),
    shipped!("guenther2007/concentric-1400.json"),
    shipped!("guenther2007/concentric-1800.json"),
    shipped!("guenther2007/concentric-200.json"),
    shipped!("guenther2007/concentric-400.json"),
    shipped!("guenther2007/concentric-600.json"),
    shipped!("guenther2007/concentric-800.json"),
    shipped!("guenther2007/isometric-085.json"),
    shipped!("guenther2007/isometric-088.json"),
    shipped!("guenther2007/isometric-091.json"),
    shipped!("guenther2007/isometric-094.json"),
    shipped!("guenther2007/isometric-100.json"),
    shipped!("guenther2007/isometric-103.json"),
    shipped!("guenther2007/isometric-108.json"),
    shipped!("guenther2007/isometric-110.json"),
    shipped!("guenther2007/quickrelease-1000.json"),
    shipped!("guenther2007/quickrelease-1500.json"),
    shipped!("guenther2007/quickrelease-200.json"),
    shipped!("guenther2007/quickrelease-400.json"),
    shipped!("guenther2007/quickrelease-600.json"),
    shipped!("guenther2007/quickrelease-800.json"),
];

/// The shipped scenario an argument names: `quick-release`, `quick-release.json`,
/// `scenarios/quick-release.json`, `./scenarios/quick-release.json`,
/// `guenther2007/quickrelease-200` (also without the folder when the name is unique).
pub fn find(arg: &str) -> Option<&'static Shipped> {
    let a = arg.trim_start_matches("./");
    let a = a.strip_prefix("scenarios/").unwrap_or(a);
    let a = a.strip_suffix(".json").unwrap_or(a);
    if let Some(s) = ALL.iter().find(|s| s.name() == a) {
        return Some(s);
    }
    let mut by_stem = ALL.iter().filter(|s| !a.contains('/') && s.name().rsplit('/').next() == Some(a));
    match (by_stem.next(), by_stem.next()) {
        (Some(s), None) => Some(s),
        _ => None,
    }
}

/// Whether an argument names a folder of shipped scenarios (`guenther2007`,
/// `scenarios/guenther2007`, `scenarios`), returned as its path below `scenarios/`
/// (empty for the top folder).
pub fn folder(arg: &str) -> Option<&'static str> {
    let a = arg.trim_start_matches("./").trim_end_matches('/');
    let a = if a == "scenarios" { "" } else { a.strip_prefix("scenarios/").unwrap_or(a) };
    ALL.iter().find_map(|s| {
        let (dir, _) = s.file.rsplit_once('/').unwrap_or(("", s.file));
        (dir == a).then_some(dir)
    })
}

/// The scenarios directly in a shipped folder (see [`folder`]).
pub fn in_folder(dir: &str) -> impl Iterator<Item = &'static Shipped> + '_ {
    ALL.iter().filter(move |s| s.file.rsplit_once('/').map_or("", |(d, _)| d) == dir)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// Every `*.json` below `scenarios/`, relative to it.
    fn files(root: &Path, dir: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                files(root, &p, out);
            } else if p.extension().is_some_and(|x| x == "json") {
                out.push(p.strip_prefix(root).unwrap().to_string_lossy().into_owned());
            }
        }
    }

    #[test]
    fn the_list_is_every_file_of_the_scenarios_folder_with_its_contents() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let mut on_disk = Vec::new();
        files(&root, &root, &mut on_disk);
        on_disk.sort();
        let mut listed: Vec<String> = ALL.iter().map(|s| s.file.to_string()).collect();
        listed.sort();
        assert_eq!(listed, on_disk, "crates/core/src/scenario/shipped.rs must list every file of scenarios/");
        for s in ALL {
            assert_eq!(s.text, std::fs::read_to_string(root.join(s.file)).unwrap(), "{}", s.file);
            let scenario = crate::scenario::Scenario::from_json(s.text).unwrap_or_else(|e| panic!("{}: {e}", s.file));
            assert!(!s.description().is_empty(), "{} has a description", s.file);
            assert_eq!(scenario.name(), s.name().rsplit('/').next().unwrap(), "{}: name matches the file", s.file);
        }
    }

    #[test]
    fn names_and_repository_paths_find_the_same_scenario() {
        let qr = find("quick-release").unwrap();
        assert_eq!(qr.file, "quick-release.json");
        for arg in ["quick-release.json", "scenarios/quick-release.json", "./scenarios/quick-release.json"] {
            assert_eq!(find(arg), Some(qr), "{arg}");
        }
        let g = find("scenarios/guenther2007/quickrelease-200.json").unwrap();
        assert_eq!(g.name(), "guenther2007/quickrelease-200");
        assert_eq!(find("quickrelease-200"), Some(g));
        assert_eq!(find("guenther2007/quickrelease-200"), Some(g));
        assert_eq!(find("quick-releas"), None);
        assert_eq!(find("other/quick-release.json"), None);
        assert_eq!(folder("scenarios/guenther2007/"), Some("guenther2007"));
        assert_eq!(folder("guenther2007"), Some("guenther2007"));
        assert_eq!(folder("scenarios"), Some(""));
        assert_eq!(folder("nowhere"), None);
        assert!(in_folder("guenther2007").all(|s| s.file.starts_with("guenther2007/")));
        assert_eq!(in_folder("").count() + in_folder("guenther2007").count(), ALL.len());
    }
}
