//! The shipped data files, inside the binary: an installed `cservo` (`cargo install --path .`)
//! runs `cservo experiment --out x` from any folder, and every README command naming a shipped
//! file (`--scenario data/scenarios/toy_fig5.toml`) finds it there when no such file is at hand. ViSP reads the model from a file, so the
//! files are written once, as they are in `data/`, into a folder of the temporary directory named
//! by their content: two versions never share it, and a changed file is never used.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Every shipped file, by its path under `data/`.
const FILES: [(&str, &str); 15] = [
    ("scenarios/experiment_default.toml", include_str!("../../data/scenarios/experiment_default.toml")),
    ("scenarios/paper_world.toml", include_str!("../../data/scenarios/paper_world.toml")),
    ("scenarios/world_default.toml", include_str!("../../data/scenarios/world_default.toml")),
    ("scenarios/fig7_joint_limits.toml", include_str!("../../data/scenarios/fig7_joint_limits.toml")),
    (
        "scenarios/fig7_joint_limits_no_escape.toml",
        include_str!("../../data/scenarios/fig7_joint_limits_no_escape.toml"),
    ),
    ("scenarios/fig7_world.toml", include_str!("../../data/scenarios/fig7_world.toml")),
    ("scenarios/toy_fig5.toml", include_str!("../../data/scenarios/toy_fig5.toml")),
    ("scenarios/toy_fig6_weights.toml", include_str!("../../data/scenarios/toy_fig6_weights.toml")),
    ("scenarios/toy_fig8_local_minimum.toml", include_str!("../../data/scenarios/toy_fig8_local_minimum.toml")),
    ("scenarios/toy_fig9_corridor.toml", include_str!("../../data/scenarios/toy_fig9_corridor.toml")),
    ("models/hex_prism.cao", include_str!("../../data/models/hex_prism.cao")),
    ("models/hex_prism.xml", include_str!("../../data/models/hex_prism.xml")),
    ("targets/paper_landmark.toml", include_str!("../../data/targets/paper_landmark.toml")),
    ("cameras/eye_in_hand.xml", include_str!("../../data/cameras/eye_in_hand.xml")),
    ("cameras/eye_to_hand.xml", include_str!("../../data/cameras/eye_to_hand.xml")),
];

/// FNV-1a over every file: the folder's name.
fn content_hash() -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for (name, text) in FILES {
        for byte in name.bytes().chain([0]).chain(text.bytes()).chain([0]) {
            hash ^= u64::from(byte);
            hash = hash.wrapping_mul(0x0100_0000_01b3);
        }
    }
    hash
}

/// The folder holding the default files, written on first use.
pub fn data_dir() -> Result<&'static Path, String> {
    static DIR: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("constrained-servo-data-{:016x}", content_hash()));
        for (name, text) in FILES {
            let path = dir.join(name);
            if std::fs::read_to_string(&path).is_ok_and(|there| there == text) {
                continue;
            }
            let parent = path.parent().unwrap_or(&dir);
            std::fs::create_dir_all(parent).map_err(|e| format!("{}: {e}", parent.display()))?;
            // Written beside, then renamed: another cservo starting at the same time never
            // reads half a file.
            let partial = path.with_extension(format!("partial-{}", std::process::id()));
            std::fs::write(&partial, text).map_err(|e| format!("{}: {e}", partial.display()))?;
            std::fs::rename(&partial, &path).map_err(|e| format!("{}: {e}", path.display()))?;
        }
        Ok(dir)
    })
    .as_deref()
    .map_err(Clone::clone)
}

/// `path` itself when it is there; else, when it names a shipped file (`data/scenarios/X.toml`,
/// from any folder), the binary's own copy of it.
pub fn shipped(path: &Path) -> Result<PathBuf, String> {
    if path.exists() {
        return Ok(path.to_owned());
    }
    let text = path.to_string_lossy().replace('\\', "/");
    let shipped = FILES
        .iter()
        .map(|(name, _)| *name)
        .find(|name| text == format!("data/{name}") || text.ends_with(&format!("/data/{name}")) || text == *name);
    match shipped {
        Some(name) => Ok(data_dir()?.join(name)),
        None => Ok(path.to_owned()),
    }
}

/// The default experiment file (`data/scenarios/experiment_default.toml`, world
/// `paper_world.toml`).
pub fn experiment() -> Result<PathBuf, String> {
    Ok(data_dir()?.join("scenarios/experiment_default.toml"))
}

/// Fig. 7's experiment (`data/scenarios/fig7_joint_limits.toml`, world `fig7_world.toml`).
pub fn fig7_experiment() -> Result<PathBuf, String> {
    Ok(data_dir()?.join("scenarios/fig7_joint_limits.toml"))
}

/// The default target of `cservo landmark` (`data/targets/paper_landmark.toml`, the landmark
/// of `paper_world.toml`).
pub fn landmark_target() -> Result<PathBuf, String> {
    Ok(data_dir()?.join("targets/paper_landmark.toml"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shipped_file_is_found_from_any_folder() {
        let found = shipped(Path::new("/nowhere/data/scenarios/toy_fig5.toml")).expect("shipped");
        assert_eq!(found, data_dir().expect("dir").join("scenarios/toy_fig5.toml"));
        assert_eq!(shipped(Path::new("/nowhere/mine.toml")).expect("as is"), Path::new("/nowhere/mine.toml"));
    }

    #[test]
    fn the_defaults_are_the_repository_files() {
        let dir = data_dir().expect("written");
        for (name, _) in FILES {
            let repository = Path::new(env!("CARGO_MANIFEST_DIR")).join("data").join(name);
            let ours = std::fs::read(dir.join(name)).expect("default");
            assert_eq!(ours, std::fs::read(&repository).expect("repository file"), "{name}");
        }
    }
}
