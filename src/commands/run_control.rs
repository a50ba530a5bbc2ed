//! What every command shares about how a run starts and ends: its output folder (never two runs
//! mixed in one), SIGINT and SIGTERM (the run stops at the next iteration, keeps what it wrote
//! and says so), its warnings and errors (never a panic on a closed stderr), and the exit
//! status (0 completed, 130 interrupted by SIGINT, 143 by SIGTERM, 1 failed).

pub use crate::record::RunEnd;
use signal_hook::consts::{SIGINT, SIGTERM};
use std::io::Write;
use std::path::Path;
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

/// The file that marks a folder as one written by `cservo`: only such a folder is emptied by
/// `--force`, so a mistyped `--out` never deletes someone's data.
pub const MARKER: &str = ".cservo-run";

/// The signal that stopped the process, when one did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    Interrupt,
    Terminate,
}

impl Signal {
    pub fn name(&self) -> &'static str {
        match self {
            Signal::Interrupt => "SIGINT",
            Signal::Terminate => "SIGTERM",
        }
    }

    /// 128 + the signal number, as a shell reports it.
    pub fn exit_code(&self) -> u8 {
        match self {
            Signal::Interrupt => 130,
            Signal::Terminate => 143,
        }
    }
}

/// SIGINT and SIGTERM, caught once for the whole process: after either, [`interrupted`] is set
/// and the running loop stops at its next iteration.
fn caught() -> &'static Arc<AtomicUsize> {
    static CAUGHT: OnceLock<Arc<AtomicUsize>> = OnceLock::new();
    CAUGHT.get_or_init(|| {
        let flag = Arc::new(AtomicUsize::new(0));
        for (signal, value) in [(SIGINT, SIGINT as usize), (SIGTERM, SIGTERM as usize)] {
            // Without a handler the signal keeps its default action (the process ends at once):
            // nothing is gained by failing the run for that.
            let _ = signal_hook::flag::register_usize(signal, Arc::clone(&flag), value);
        }
        flag
    })
}

/// Installs the handlers (call before the work starts).
pub fn catch_signals() {
    caught();
}

/// The signal caught so far, if any.
pub fn interrupted() -> Option<Signal> {
    match caught().load(Ordering::Relaxed) {
        0 => None,
        v if v == SIGTERM as usize => Some(Signal::Terminate),
        _ => Some(Signal::Interrupt),
    }
}

/// The name of the signal caught so far, for a run's `interrupted` hook.
pub fn interrupted_by() -> Option<&'static str> {
    interrupted().map(|s| s.name())
}

/// `cservo: warning: …` on stderr; nothing when stderr is closed.
pub fn warn(message: &str) {
    let _ = writeln!(std::io::stderr(), "cservo: warning: {message}");
}

/// Readies `dir` for a new run: created when missing; refused when it holds anything unless
/// `force`, and then emptied only when it is a folder `cservo` wrote (it holds [`MARKER`]) and
/// none of the command's `inputs` (option, path) lies inside it.
/// The marker is written first, so an interrupted run's folder can be reused with `--force`.
pub fn prepare_out(dir: &Path, force: bool, inputs: &[(&str, &Path)]) -> Result<(), String> {
    let shown = dir.display();
    if dir.exists() && !dir.is_dir() {
        return Err(format!("--out {shown} is a file, not a folder"));
    }
    if dir.is_dir() {
        let mut entries = std::fs::read_dir(dir).map_err(|e| format!("--out {shown}: {e}"))?;
        if entries.next().is_some() {
            if !force {
                return Err(format!(
                    "--out {shown} is not empty: give an empty or new folder, or --force to replace an earlier run's output"
                ));
            }
            if !dir.join(MARKER).is_file() {
                return Err(format!(
                    "--out {shown} is not empty and was not written by cservo (no {MARKER}): --force replaces only cservo's own output folders"
                ));
            }
            if let Some((option, input)) = inputs.iter().find(|(_, input)| lies_inside(input, dir)) {
                return Err(format!(
                    "--out {shown} holds an input of this command ({option} {}): --force would delete it; give another --out",
                    input.display()
                ));
            }
            std::fs::remove_dir_all(dir).map_err(|e| format!("--out {shown}: cannot empty it: {e}"))?;
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| format!("--out {shown}: {e}"))?;
    std::fs::write(dir.join(MARKER), "written by cservo; `--force` may replace this folder\n")
        .map_err(|e| format!("--out {shown}: {e}"))
}

/// Whether `path` (or, when it does not exist, as for a printf pattern of images, its nearest
/// existing ancestor) is `dir` or lies inside it, links resolved.
fn lies_inside(path: &Path, dir: &Path) -> bool {
    let Ok(dir) = dir.canonicalize() else { return false };
    let existing = path.ancestors().filter(|p| !p.as_os_str().is_empty()).find(|p| p.exists());
    let existing = existing.map_or_else(|| Path::new(".").canonicalize(), Path::canonicalize);
    existing.is_ok_and(|p| p.starts_with(&dir))
}

/// The exit status of a command's result: 0 completed, 128 + signal when interrupted, 1 failed
/// (with the message on stderr).
pub fn exit_status(result: Result<(), String>) -> ExitCode {
    match (result, interrupted()) {
        (Err(message), _) => {
            let _ = writeln!(std::io::stderr(), "cservo: {message}");
            ExitCode::FAILURE
        }
        (Ok(()), Some(signal)) => {
            let _ =
                writeln!(std::io::stderr(), "cservo: interrupted by {}; the results so far are kept", signal.name());
            ExitCode::from(signal.exit_code())
        }
        (Ok(()), None) => ExitCode::SUCCESS,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_folders_are_never_mixed() {
        let base = std::env::temp_dir().join(format!("cservo-out-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        prepare_out(&base, false, &[]).expect("a new folder");
        std::fs::write(base.join("old.csv"), "old").expect("write");
        let refused = prepare_out(&base, false, &[]).expect_err("not empty");
        assert!(refused.contains("not empty") && refused.contains("--force"), "{refused}");
        let frames = base.join("frames");
        std::fs::create_dir_all(&frames).expect("dir");
        let pattern = frames.join("image%04d.pgm");
        for input in [base.join("old.csv"), pattern, base.join(".").join("frames")] {
            let refused = prepare_out(&base, true, &[("--images", &input)]).expect_err("an input inside");
            assert!(refused.contains("holds an input of this command (--images"), "{refused}");
            assert!(base.join("old.csv").is_file());
        }
        prepare_out(&base, true, &[("--images", &std::env::temp_dir())]).expect("ours: replaced");
        assert!(!base.join("old.csv").exists() && base.join(MARKER).is_file());
        let foreign = base.join("foreign");
        std::fs::create_dir_all(&foreign).expect("dir");
        std::fs::write(foreign.join("data.txt"), "keep").expect("write");
        let refused = prepare_out(&foreign, true, &[]).expect_err("not ours");
        assert!(refused.contains("not written by cservo"), "{refused}");
        assert!(foreign.join("data.txt").is_file());
        std::fs::remove_dir_all(&base).expect("clean");
    }
}
