//! The real volumes of `tools/fetch_volumes.sh`, for tests and benchmarks that need them.

use std::path::{Path, PathBuf};

/// `data/volumes/<name>` under the repository `root`, fetched by `tools/fetch_volumes.sh`
/// if it is not there yet. A test of a real file must fail, not skip, when the file cannot
/// be had: the error says why (no pip, no network, a hash mismatch).
pub fn fetched(root: &Path, name: &str) -> Result<PathBuf, String> {
    let path = root.join("data/volumes").join(name);
    if path.exists() {
        return Ok(path);
    }
    let out = std::process::Command::new("bash")
        .arg("tools/fetch_volumes.sh")
        .current_dir(root)
        .output()
        .map_err(|e| format!("{name} is missing and `bash tools/fetch_volumes.sh` could not start: {e}"))?;
    if out.status.success() && path.exists() {
        return Ok(path);
    }
    Err(format!(
        "{name} is missing and `bash tools/fetch_volumes.sh` failed ({}):\n{}{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    ))
}

/// Fetches every real volume a scene file under `root` names (`"../data/volumes/..."`
/// sources), so a test that loads every bundled scene has them.
pub fn fetch_for_scene(root: &Path, scene_text: &str) -> Result<(), String> {
    for name in ["example4d.nii.gz", "frog_tissues.vti", "globe.vtk", "2k_earth_daymap.jpg"] {
        if scene_text.contains(&format!("data/volumes/{name}")) {
            fetched(root, name)?;
        }
    }
    Ok(())
}
