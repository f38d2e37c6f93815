//! Merging the output directories of sharded runs into one.

use crate::error::SweepError;
use crate::store::{self, RESULTS_FILE, SweepSpec};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// How many missing indices a [`MergeReport`] lists.
pub const MISSING_LISTED: usize = 10;

/// What a [`merge`] produced.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MergeReport {
    /// Points in the full grid.
    pub total: usize,
    /// Distinct rows written to the merged `results.csv`.
    pub rows: usize,
    /// Rows seen more than once with identical content (kept once).
    pub duplicates: usize,
    /// Grid points with no row in any input.
    pub missing: usize,
    /// The first (at most [`MISSING_LISTED`]) missing indices, ascending.
    pub first_missing: Vec<usize>,
}

/// Merges sweep output directories (typically the shards `0/N` … `N-1/N` of one sweep) into
/// `out_dir`.
///
/// Every input's `sweep.json` must agree with the first one in grid, outputs and fingerprint
/// (shards may differ). Rows are united by grid index; a row present in several inputs must be
/// identical text, else the merge fails naming the index. Writes `out_dir/results.csv` sorted by
/// index (same header and cell text as the inputs) and `out_dir/sweep.json` without a shard.
/// `out_dir` may be one of the inputs. Missing points are reported, not an error: rerun the
/// shard concerned (it resumes) and merge again.
pub fn merge(dirs: &[PathBuf], out_dir: &Path) -> Result<MergeReport, SweepError> {
    let first_dir = dirs.first().ok_or(SweepError::NothingToMerge)?;
    // the output must be none of the inputs (their rows would be overwritten while read), and
    // an existing output folder must be empty or hold the same sweep (an earlier merge)
    let same = |a: &Path, b: &Path| match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    };
    if let Some(input) = dirs.iter().find(|d| same(d, out_dir)) {
        return Err(SweepError::OutputIsInput {
            out: out_dir.to_path_buf(),
            input: input.clone(),
        });
    }
    let occupied = std::fs::read_dir(out_dir).is_ok_and(|entries| {
        entries.filter_map(Result::ok).any(|e| {
            let name = e.file_name();
            name != crate::KIND_FILE && name != crate::LOCK_FILE
        })
    });
    if occupied && !out_dir.join(crate::SPEC_FILE).exists() {
        return Err(SweepError::OutputNotEmpty {
            out: out_dir.to_path_buf(),
        });
    }
    let base = SweepSpec {
        shard: None,
        ..store::read_spec(first_dir)?
    };
    if occupied {
        let there = format!("in `{}`", out_dir.display());
        if let Some(difference) = store::read_spec(out_dir)?.difference_labelled(
            &base,
            &there,
            &format!("in `{}`", first_dir.display()),
        ) {
            return Err(SweepError::Mismatch {
                path: out_dir.to_path_buf(),
                difference,
                hint: "the output folder holds another sweep: write the merge into a new folder",
            });
        }
    }
    let mut rows: BTreeMap<usize, (csv::StringRecord, &Path)> = BTreeMap::new();
    let mut duplicates = 0;
    for dir in dirs {
        let spec = store::read_spec(dir)?;
        let (here, there) = (
            format!("in `{}`", dir.display()),
            format!("in `{}`", first_dir.display()),
        );
        if let Some(difference) = spec.difference_labelled(&base, &here, &there) {
            return Err(SweepError::Mismatch {
                path: dir.clone(),
                difference,
                hint: "merge only the shards of one sweep",
            });
        }
        for raw in store::read_raw(&dir.join(RESULTS_FILE), &base)? {
            match rows.get(&raw.row.index) {
                Some((record, _)) if *record == raw.record => duplicates += 1,
                Some((_, from)) => {
                    return Err(SweepError::Conflict {
                        index: raw.row.index,
                        first: from.join(RESULTS_FILE),
                        second: dir.join(RESULTS_FILE),
                    });
                }
                None => {
                    rows.insert(raw.row.index, (raw.record, dir.as_path()));
                }
            }
        }
    }
    let total = base.grid.len();
    let missing: Vec<usize> = (0..total).filter(|i| !rows.contains_key(i)).collect();
    std::fs::create_dir_all(out_dir).map_err(|e| SweepError::io(out_dir, e))?;
    let _lock = crate::DirLock::acquire(out_dir)?;
    let count = rows.len();
    store::write_results(
        &out_dir.join(RESULTS_FILE),
        &base,
        rows.into_values().map(|(record, _)| record),
    )?;
    store::write_spec(out_dir, &base)?;
    Ok(MergeReport {
        total,
        rows: count,
        duplicates,
        missing: missing.len(),
        first_missing: missing.into_iter().take(MISSING_LISTED).collect(),
    })
}
