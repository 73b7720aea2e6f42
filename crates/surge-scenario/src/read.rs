//! Reading scenario and sweep text: size-capped, UTF-8, regular files or stdin only.

use super::MAX_FILE_BYTES;
use anyhow::{Context, Result, anyhow, bail};
use std::path::Path;

/// Read a UTF-8 text file of at most [`MAX_FILE_BYTES`], with errors naming it. The cap holds for
/// anything that reads like a file (`/dev/zero`, a pipe): at most one byte more than the limit is
/// read.
pub fn read_text(path: &Path) -> Result<String> {
    read_text_capped(path, MAX_FILE_BYTES, "scenario and sweep files")
}

/// Read a regular file of at most `cap` bytes as UTF-8 text; `what` names the limit in the
/// error. A FIFO, a device or a socket is refused (it could block or never end): give `-` for
/// stdin where a command reads it.
pub fn read_text_capped(path: &Path, cap: u64, what: &str) -> Result<String> {
    let meta =
        std::fs::metadata(path).with_context(|| format!("cannot read {}", path.display()))?;
    if meta.is_dir() {
        bail!("{} is a directory, not a file", path.display());
    }
    if !meta.is_file() {
        bail!(
            "{} is not a regular file (a FIFO, a device or a socket): inputs are read from regular files",
            path.display()
        );
    }
    let f = std::fs::File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
    capped_text_of(f, &path.display().to_string(), cap, what)
}

/// Read a scenario from stdin (`surge run -`), capped like a file.
pub fn read_stdin() -> Result<String> {
    capped_text(std::io::stdin().lock(), "<stdin>")
}

fn capped_text(r: impl std::io::Read, name: &str) -> Result<String> {
    capped_text_of(r, name, MAX_FILE_BYTES, "scenario and sweep files")
}

fn capped_text_of(r: impl std::io::Read, name: &str, cap: u64, what: &str) -> Result<String> {
    use std::io::Read;
    let mut bytes = Vec::new();
    r.take(cap + 1)
        .read_to_end(&mut bytes)
        .with_context(|| format!("cannot read {name}"))?;
    if bytes.len() as u64 > cap {
        bail!("{name} is larger than {cap} bytes, the limit for {what}");
    }
    String::from_utf8(bytes).map_err(|e| {
        anyhow!(
            "{name} is not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        )
    })
}
