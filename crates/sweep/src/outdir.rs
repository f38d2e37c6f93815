//! What kind of nanopush output a folder holds, so that one command never silently writes over
//! another's results.
//!
//! Every command that writes a folder records its kind (`simulate`, `push`, `push-trials`,
//! `sweep`, `dataset`, ...) in [`KIND_FILE`]. A folder that is absent, empty, or of the same
//! kind may be written (a re-run refreshes or resumes it); a non-empty folder of another kind,
//! or one nanopush did not write, is refused unless the caller forces it.

use crate::error::SweepError;
use std::path::Path;

/// The file inside an output folder that names its kind.
pub const KIND_FILE: &str = "nanopush.kind";

/// Makes `dir` an output folder of `kind`: creates it when absent and records the kind.
///
/// Errors with [`SweepError::Occupied`] when `dir` is not empty and holds another kind of output
/// (or files nanopush did not write), unless `force`; [`SweepError::Io`] on file errors.
pub fn claim_output(dir: &Path, kind: &str, force: bool) -> Result<(), SweepError> {
    let io = |e| SweepError::Io {
        path: dir.to_path_buf(),
        source: e,
    };
    if dir.exists() && !dir.is_dir() {
        return Err(SweepError::Occupied {
            dir: dir.to_path_buf(),
            kind: kind.to_string(),
            holds: "a file, not a folder".to_string(),
        });
    }
    std::fs::create_dir_all(dir).map_err(io)?;
    let marker = dir.join(KIND_FILE);
    let recorded = std::fs::read_to_string(&marker).ok();
    let holds = match recorded.as_deref().map(str::trim) {
        Some(k) if k == kind => return Ok(()),
        Some(other) => Some(format!("a `{other}` output ({KIND_FILE})")),
        None => std::fs::read_dir(dir)
            .map_err(io)?
            .filter_map(Result::ok)
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .find(|name| name != crate::LOCK_FILE)
            .map(|name| format!("`{name}`, which nanopush did not write")),
    };
    if let Some(holds) = holds
        && !force
    {
        return Err(SweepError::Occupied {
            dir: dir.to_path_buf(),
            kind: kind.to_string(),
            holds,
        });
    }
    std::fs::write(&marker, format!("{kind}\n")).map_err(|e| SweepError::Io {
        path: marker,
        source: e,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_folder_takes_one_kind_unless_forced() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("run");
        claim_output(&dir, "simulate", false).unwrap();
        // the same kind again: a re-run
        claim_output(&dir, "simulate", false).unwrap();
        let err = claim_output(&dir, "sweep", false).unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("`simulate` output") && text.contains("--force"),
            "{text}"
        );
        claim_output(&dir, "sweep", true).unwrap();
        assert_eq!(
            std::fs::read_to_string(dir.join(KIND_FILE)).unwrap(),
            "sweep\n"
        );
    }

    #[test]
    fn foreign_files_and_plain_files_are_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let mine = tmp.path().join("mine");
        std::fs::create_dir_all(&mine).unwrap();
        std::fs::write(mine.join("thesis.tex"), "x").unwrap();
        let text = claim_output(&mine, "push", false).unwrap_err().to_string();
        assert!(text.contains("thesis.tex"), "{text}");
        assert_eq!(
            std::fs::read_to_string(mine.join("thesis.tex")).unwrap(),
            "x"
        );
        let file = tmp.path().join("file");
        std::fs::write(&file, "x").unwrap();
        assert!(claim_output(&file, "push", true).is_err());
        // an empty folder is free
        let empty = tmp.path().join("empty");
        std::fs::create_dir_all(&empty).unwrap();
        claim_output(&empty, "push", false).unwrap();
    }
}
