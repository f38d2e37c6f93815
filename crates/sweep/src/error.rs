//! Errors of the sweep runner. Each names the argument, file, line or column at fault and, for
//! command-line arguments, what is allowed.

use std::path::PathBuf;

/// A malformed `--param KEY=...` or `--shard I/N` argument, or an inconsistent grid.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ParseError {
    /// No `=` between the key and the values.
    #[error("`{arg}`: missing `=`; allowed: KEY=START:STOP:N or KEY=V1,V2,...")]
    MissingEquals {
        /// The whole argument.
        arg: String,
    },
    /// The key is empty or contains a character that cannot stand in a CSV header.
    #[error(
        "`{arg}`: bad key `{key}`; allowed: a non-empty name without spaces, `,`, `\"`, `=` or `:`"
    )]
    BadKey {
        /// The whole argument.
        arg: String,
        /// The offending key.
        key: String,
    },
    /// A range with other than three `:`-separated parts.
    #[error("`{arg}`: `{part}` has {found} `:`-separated parts; allowed: START:STOP:N")]
    RangeShape {
        /// The whole argument.
        arg: String,
        /// The value part after `=`.
        part: String,
        /// How many parts were found.
        found: usize,
    },
    /// A value that is not a number.
    #[error("`{arg}`: `{part}` is not a number; allowed: a decimal such as 2e-8 or 0.5")]
    NotANumber {
        /// The whole argument.
        arg: String,
        /// The offending part.
        part: String,
    },
    /// A value that is NaN or infinite.
    #[error("`{arg}`: `{part}` is not finite; allowed: a finite number")]
    NotFinite {
        /// The whole argument.
        arg: String,
        /// The offending part.
        part: String,
    },
    /// A count that is not a non-negative integer.
    #[error("`{arg}`: `{part}` is not a whole number; allowed: an integer {allowed}")]
    NotAnInteger {
        /// The whole argument.
        arg: String,
        /// The offending part.
        part: String,
        /// The allowed range, e.g. `N >= 1`.
        allowed: String,
    },
    /// `N = 0` in `START:STOP:N`, or an empty list item.
    #[error("`{arg}`: `{part}` gives no values; allowed: N >= 1, or a list of numbers")]
    Empty {
        /// The whole argument.
        arg: String,
        /// The offending part.
        part: String,
    },
    /// The same key swept twice.
    #[error("parameter `{key}` is swept twice; allowed: each key once per sweep")]
    DuplicateKey {
        /// The repeated key.
        key: String,
    },
    /// The grid has more points than one run may hold
    /// ([`MAX_WORK_ITEMS`](crate::runner::MAX_WORK_ITEMS)).
    #[error(
        "the grid has {points} points (the product of the ranges' lengths); allowed: at most \
         {max} per sweep ({why}): use fewer values, or split the study into several sweeps",
        max = crate::runner::MAX_WORK_ITEMS,
        why = crate::runner::LIMIT_REASON
    )]
    TooLarge {
        /// The product of the ranges' lengths (saturating at `u128::MAX`).
        points: u128,
    },
    /// A shard argument that is not `I/N` with `0 <= I < N`.
    #[error(
        "shard `{arg}`: {problem}; allowed: I/N with 0 <= I < N (0-based, as $SLURM_ARRAY_TASK_ID)"
    )]
    Shard {
        /// The whole argument.
        arg: String,
        /// What is wrong with it.
        problem: String,
    },
}

/// Failures of running, resuming, reading or merging a sweep.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A malformed argument or grid.
    #[error(transparent)]
    Parse(#[from] ParseError),
    /// Output column names that are empty, repeated, or clash with a parameter key or with
    /// `index`/`status`.
    #[error("output column `{name}`: {problem}")]
    BadOutput {
        /// The offending column name.
        name: String,
        /// What is wrong with it.
        problem: String,
    },
    /// A file or directory could not be read or written.
    #[error("`{path}`: {source}")]
    Io {
        /// The path involved.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// `sweep.json` is not valid JSON of the expected shape.
    #[error("`{path}`: not a sweep description: {message}")]
    Spec {
        /// The path of `sweep.json`.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The existing output directory belongs to a different sweep.
    #[error("`{path}` holds a different sweep: {difference}; {hint}")]
    Mismatch {
        /// The directory that differs.
        path: PathBuf,
        /// What differs, with both values.
        difference: String,
        /// What to do about it.
        hint: &'static str,
    },
    /// A malformed `results.csv`.
    #[error("`{path}` line {line}{}: {message}", column.as_ref().map(|c| format!(", column `{c}`")).unwrap_or_default())]
    Csv {
        /// The path of the file.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// The column name, when one column is at fault.
        column: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// Two result rows for the same grid index that differ.
    #[error("index {index}: conflicting rows in `{first}` and `{second}`")]
    Conflict {
        /// The grid index.
        index: usize,
        /// The file holding the first row.
        first: PathBuf,
        /// The file holding the second row.
        second: PathBuf,
    },
    /// Another writer holds the output folder's lock.
    #[error(
        "`{dir}` is in use by {}: one writer per output folder; wait for it to finish, use \
         another folder, or delete `{lock}` if that process is gone",
        pid.map_or("another writer that is starting".to_string(), |p| format!("process {p}"))
    )]
    Locked {
        /// The output folder.
        dir: PathBuf,
        /// The pid recorded in the lock file (None while its owner is still writing it).
        pid: Option<u32>,
        /// The lock file.
        lock: PathBuf,
    },
    /// A work list longer than one run may hold.
    #[error(
        "{count} {what} requested; allowed: at most {limit} per run ({why}): split the work \
         into several runs",
        limit = crate::runner::MAX_WORK_ITEMS,
        why = crate::runner::LIMIT_REASON
    )]
    TooMany {
        /// What is counted, e.g. `work items`.
        what: &'static str,
        /// The requested count.
        count: u64,
    },
    /// An output folder holds another kind of output, or files nanopush did not write.
    #[error(
        "`{}` holds {holds}; refusing to write a `{kind}` output over it: use another --out, or \
         --force to write it anyway",
        .dir.display()
    )]
    Occupied {
        /// The folder.
        dir: PathBuf,
        /// The kind the caller wanted to write.
        kind: String,
        /// What the folder holds.
        holds: String,
    },
    /// `merge` was called without directories.
    #[error("merge: no sweep directories given")]
    NothingToMerge,
    /// The merge output is one of its inputs.
    #[error(
        "merge: the output `{}` is the input `{}`; write the merge into a new folder",
        .out.display(),
        .input.display()
    )]
    OutputIsInput {
        /// The output folder.
        out: PathBuf,
        /// The input it equals.
        input: PathBuf,
    },
    /// The merge output is a non-empty folder that is not a sweep's.
    #[error(
        "merge: the output `{}` is not empty and holds no sweep (no `sweep.json`); write the \
         merge into a new or empty folder",
        .out.display()
    )]
    OutputNotEmpty {
        /// The output folder.
        out: PathBuf,
    },
}

impl SweepError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        SweepError::Io {
            path: path.into(),
            source,
        }
    }
}
