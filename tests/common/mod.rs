//! Helpers shared by the integration tests that run `cservo track` on ViSP's cube sequence.

use std::path::Path;

/// ViSP's model-based tracking data (Debian's `visp-images-data`).
pub const MBT: &str = "/usr/share/visp-images-data/ViSP-images/mbt";

/// The first 20 cube frames, copied into a folder of their own; the pattern.
pub fn cube_frames(dir: &Path) -> String {
    let frames = dir.join("frames");
    std::fs::create_dir_all(&frames).expect("frames dir");
    for i in 0..20 {
        let name = format!("image{i:04}.pgm");
        std::fs::copy(Path::new(MBT).join("cube").join(&name), frames.join(&name)).expect("copy frame");
    }
    frames.join("image%04d.pgm").to_string_lossy().into_owned()
}
