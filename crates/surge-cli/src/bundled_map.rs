//! The vendor map the shipped map scenarios read (`examples/maps/bigfanc.map`, GSPy, Apache-2.0;
//! its notice is `examples/maps/NOTICE.md`), built into the binary for the benchmarks and the
//! report: written into a scratch folder laid out as `examples/` is, so that a scenario's
//! `../maps/bigfanc.map` resolves from its `scenarios/` folder. The folder goes when dropped.

use anyhow::Result;
use std::path::PathBuf;

/// A scratch folder holding `maps/bigfanc.map` beside an empty `scenarios/`.
pub struct BundledMap {
    dir: PathBuf,
}

impl BundledMap {
    /// Write the map into a fresh folder named after `tag` and the process.
    pub fn new(tag: &str) -> Result<BundledMap> {
        let dir = std::env::temp_dir().join(format!("surge-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("scenarios"))?;
        std::fs::create_dir_all(dir.join("maps"))?;
        std::fs::write(
            dir.join("maps/bigfanc.map"),
            include_bytes!("../../../examples/maps/bigfanc.map"),
        )?;
        Ok(BundledMap { dir })
    }

    /// The folder a shipped scenario is read from (its files resolve as in `examples/`).
    pub fn scenarios(&self) -> PathBuf {
        self.dir.join("scenarios")
    }
}

impl Drop for BundledMap {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}
