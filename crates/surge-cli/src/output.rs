//! Output helpers: atomic files, JSON, broken pipes.

use anyhow::{Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The command ran, but a check it was asked to make failed (`[expect]`): exit code 1, not 2.
#[derive(Debug)]
pub struct CheckFailed(pub String);

impl std::fmt::Display for CheckFailed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for CheckFailed {}

/// Whether an error is a failed check (exit 1) rather than bad input or a failed run (exit 2).
pub fn is_check_failure(err: &anyhow::Error) -> bool {
    err.chain()
        .any(|e| e.downcast_ref::<CheckFailed>().is_some())
}

/// Whether an error is a closed stdout (`surge ... | head`), which ends quietly.
pub fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|e| {
        e.downcast_ref::<std::io::Error>()
            .map(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            .unwrap_or(false)
    })
}

/// Print to stdout; a broken pipe becomes an error that `main` ends quietly on.
pub fn print(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(escape_controls(text).as_bytes())?;
    out.flush()?;
    Ok(())
}

/// Control characters other than newline and tab written as `\u{..}`: text that came from a
/// file (a scenario's name, a path) cannot set the terminal's title or clear its screen.
///
/// ```
/// assert_eq!(surge_cli::output::escape_controls("a\u{1b}]0;x\u{7}b\n"), "a\\u{1b}]0;x\\u{7}b\n");
/// ```
pub fn escape_controls(text: &str) -> std::borrow::Cow<'_, str> {
    if !text
        .chars()
        .any(|c| c.is_control() && c != '\n' && c != '\t')
    {
        return std::borrow::Cow::Borrowed(text);
    }
    let mut s = String::with_capacity(text.len() + 16);
    for c in text.chars() {
        if c.is_control() && c != '\n' && c != '\t' {
            s.push_str(&format!("\\u{{{:x}}}", c as u32));
        } else {
            s.push(c);
        }
    }
    std::borrow::Cow::Owned(s)
}

/// Print a value as pretty JSON.
pub fn print_json<T: serde::Serialize>(value: &T) -> Result<()> {
    let mut s = serde_json::to_string_pretty(value)?;
    s.push('\n');
    print(&s)
}

/// Temporary files and directories being written: removed on SIGINT/SIGTERM (see
/// [`clean_up_on_signals`]) and when their writer is dropped unfinished.
static PENDING: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

fn pending() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    PENDING.lock().unwrap_or_else(|e| e.into_inner())
}

/// Note a temporary path that must not outlive the run (a file or a directory).
pub fn register_temp(path: &Path) {
    pending().push(path.to_path_buf());
}

/// Forget a temporary path (renamed into place or removed).
pub fn unregister_temp(path: &Path) {
    pending().retain(|p| p != path);
}

fn remove_path(p: &Path) {
    if p.is_dir() {
        let _ = std::fs::remove_dir_all(p);
    } else {
        let _ = std::fs::remove_file(p);
    }
}

/// On SIGINT or SIGTERM remove every temporary output being written, then end as the signal
/// would have (exit status 128 + signal). Called once by `main`.
pub fn clean_up_on_signals() {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else {
        return;
    };
    std::thread::spawn(move || {
        if let Some(sig) = signals.forever().next() {
            for p in pending().iter() {
                remove_path(p);
            }
            let _ = signal_hook::low_level::emulate_default_handler(sig);
            std::process::exit(128 + sig);
        }
    });
}

/// Where an output goes: a regular file (written to a temporary file beside it, then renamed
/// into place) or a special file (a device, a FIFO, `/dev/stdout`, a process substitution:
/// written in place, never replaced). Symbolic links are followed: the file they point to is
/// written, the link stays.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OutputTarget {
    /// A regular file, new or existing, at this (link-free) path.
    Regular(PathBuf),
    /// A special file, written in place.
    Special(PathBuf),
}

/// Decide where `path` writes, or say why it cannot be written (a directory, a missing
/// directory, no file name). Nothing is created.
///
/// ```
/// use surge_cli::output::{output_target, OutputTarget};
/// assert!(matches!(output_target("/dev/null".as_ref()).unwrap(), OutputTarget::Special(_)));
/// assert!(output_target("/no/such/dir/x.csv".as_ref()).is_err());
/// ```
pub fn output_target(path: &Path) -> Result<OutputTarget> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::metadata(&p) {
            Ok(m) if m.is_dir() => {
                anyhow::bail!("output file {} is a directory", path.display())
            }
            Ok(m) if m.is_file() => {
                let real = std::fs::canonicalize(&p).unwrap_or(p);
                return Ok(OutputTarget::Regular(real));
            }
            Ok(_) => return Ok(OutputTarget::Special(p)),
            Err(_) => {}
        }
        // Not there: a dangling link writes the file it names; otherwise a new file.
        match std::fs::read_link(&p) {
            Ok(to) => {
                p = match p.parent() {
                    Some(dir) if to.is_relative() => dir.join(to),
                    _ => to,
                };
            }
            Err(_) => {
                let dir = match p.parent() {
                    Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
                    _ => PathBuf::from("."),
                };
                if !dir.is_dir() {
                    anyhow::bail!(
                        "output {}: the directory {} does not exist",
                        path.display(),
                        dir.display()
                    );
                }
                if p.file_name().is_none() {
                    anyhow::bail!("output path {} has no file name", path.display());
                }
                return Ok(OutputTarget::Regular(p));
            }
        }
    }
    anyhow::bail!(
        "output {}: too many levels of symbolic links",
        path.display()
    )
}

/// Refuse an output that is one of the run's inputs (the scenario, its map, a step response):
/// writing it would destroy the input.
pub fn refuse_input(output: &Path, inputs: &[&Path]) -> Result<()> {
    use std::os::unix::fs::MetadataExt;
    let Ok(out) = std::fs::metadata(output) else {
        return Ok(());
    };
    if !out.is_file() {
        return Ok(());
    }
    for input in inputs {
        if let Ok(m) = std::fs::metadata(input) {
            if m.dev() == out.dev() && m.ino() == out.ino() {
                anyhow::bail!(
                    "output {} is the input {}: refusing to overwrite it",
                    output.display(),
                    input.display()
                );
            }
        }
    }
    Ok(())
}

/// An output being written: a temporary file renamed into place by [`OutputFile::commit`]
/// (removed if dropped unfinished or on a signal), or a special file written in place.
pub struct OutputFile {
    writer: std::io::BufWriter<std::fs::File>,
    tmp: Option<PathBuf>,
    target: PathBuf,
    shown: PathBuf,
}

impl OutputFile {
    /// Start writing `path` (see [`OutputTarget`] for what happens to links and special files).
    pub fn create(path: &Path) -> Result<OutputFile> {
        let (file, tmp, target) = match output_target(path)? {
            OutputTarget::Special(p) => {
                let f = std::fs::OpenOptions::new()
                    .write(true)
                    .open(&p)
                    .with_context(|| format!("cannot open {}", path.display()))?;
                (f, None, p)
            }
            OutputTarget::Regular(p) => {
                let dir = match p.parent() {
                    Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
                    _ => PathBuf::from("."),
                };
                let name = p.file_name().unwrap_or_default().to_string_lossy();
                let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
                register_temp(&tmp);
                let f = match std::fs::File::create(&tmp) {
                    Ok(f) => f,
                    Err(e) => {
                        unregister_temp(&tmp);
                        anyhow::bail!("cannot create {}: {e}", tmp.display());
                    }
                };
                (f, Some(tmp), p)
            }
        };
        Ok(OutputFile {
            writer: std::io::BufWriter::with_capacity(1 << 16, file),
            tmp,
            target,
            shown: path.to_path_buf(),
        })
    }

    /// Finish: flush, and rename a regular file's temporary file into place.
    pub fn commit(mut self) -> Result<()> {
        let shown = self.shown.clone();
        self.writer
            .flush()
            .with_context(|| format!("cannot write {}", shown.display()))?;
        if let Some(tmp) = self.tmp.take() {
            let r = self
                .writer
                .get_ref()
                .sync_all()
                .map_err(anyhow::Error::from)
                .and_then(|()| std::fs::rename(&tmp, &self.target).map_err(Into::into));
            if r.is_err() {
                let _ = std::fs::remove_file(&tmp);
            }
            unregister_temp(&tmp);
            r.with_context(|| format!("cannot write {}", shown.display()))?;
        }
        Ok(())
    }
}

impl Write for OutputFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.writer.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.writer.flush()
    }
}

impl Drop for OutputFile {
    fn drop(&mut self) {
        if let Some(tmp) = self.tmp.take() {
            let _ = std::fs::remove_file(&tmp);
            unregister_temp(&tmp);
        }
    }
}

/// Write `bytes` to `path`: a regular file atomically (a temporary file in the same directory,
/// then rename), a special file in place (see [`OutputTarget`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut f = OutputFile::create(path)?;
    f.write_all(bytes)
        .with_context(|| format!("cannot write {}", path.display()))?;
    f.commit()
}

/// Write rows of `(header, values)` as CSV, atomically. Refuses non-finite values.
pub fn write_csv(path: &Path, header: &[&str], rows: &[Vec<f64>]) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header)?;
    for (i, row) in rows.iter().enumerate() {
        if let Some(v) = row.iter().find(|v| !v.is_finite()) {
            anyhow::bail!(
                "refusing to write {}: row {} has a non-finite value {v}",
                path.display(),
                i + 1
            );
        }
        w.write_record(row.iter().map(|v| format!("{v}")))?;
    }
    let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("csv: {e}"))?;
    write_atomic(path, &bytes)
}

/// Format a number for tables: 6 significant digits.
pub fn num(v: f64) -> String {
    if v == 0.0 {
        "0".to_string()
    } else if v.abs() >= 1e-4 && v.abs() < 1e6 {
        let digits = 6i32 - 1 - v.abs().max(1e-300).log10().floor() as i32;
        format!("{:.*}", digits.clamp(0, 12) as usize, v)
    } else {
        format!("{v:.5e}")
    }
}
