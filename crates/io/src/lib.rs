//! # nanopush-io
//!
//! File formats for tables of numbers: force traces from the simulator, sweep results for
//! analysis, height maps. An edge crate: it reads and writes files; of the nanopush crates it
//! depends only on the pure `nanopush-image` (for [`nanopush_image::HeightMap`]).
//!
//! - [`Table`] is plain data: named columns of `f64` values ([`ColumnData::F64`]) or categorical
//!   labels stored as `u8` codes ([`ColumnData::Label`], e.g. the simulator's `mode` with labels
//!   `free, stick, sliding, rolling, spinning, lost`). Each column carries its unit and a
//!   description. Values are stored as given; by project convention they are SI (s, m, N, ...),
//!   and CSV header names carry the unit as a suffix (`t_s`, `stage_x_m`, `force_measured_n`).
//! - CSV: [`write_csv`] writes every float with the shortest text that parses back to the same
//!   bits; [`read_csv`] / [`read_csv_reader`] read generic delimited text ([`CsvSpec`]) and name
//!   the 1-based line and column of anything they reject.
//! - NPY: [`write_npy`] writes one 2-D little-endian float64 array plus a JSON sidecar
//!   (`trace.npy.json`) describing the columns; [`write_columns_json`] writes the same sidecar
//!   beside a CSV file.
//! - Push traces ([`trace`]): the `trace.csv` / `trace.npy` schema (names, units, order, the
//!   mode labels) and [`PushTrace`], its plain-data form with the writer and the reader.
//! - Force traces ([`force_trace`]): [`ForceTrace`] (position, force, time in SI) read from a
//!   `trace.csv` or from any delimited text by the `POS,FORCE[,TIME]` column rule.
//! - JSON: [`write_json`] for any `Serialize` value (pretty, trailing newline), [`read_json`]
//!   for any `Deserialize` one (the error names the file, line and column).
//! - Gwyddion images ([`gwy`]): native `.gwy` files ([`read_gwy`] reads the new `GWYP` and old
//!   `GWYO` formats, [`write_gwy`] writes `GWYP`) and Simple Field `.gsf` files ([`read_gsf`],
//!   [`write_gsf`]); [`gwy::read_path`] and [`gwy::write_path`] choose by extension.
//! - Height maps in Gwyddion files: `DataField::try_from(&HeightMap)`,
//!   `HeightMap::from(&DataField)`, [`write_height_maps`] and [`read_height_maps`];
//!   [`height_channels`] picks the channel to detect in by title (the height channel, as a
//!   trace/retrace pair when the file has both scan directions).
//!
//! Every writer to a path is atomic: it writes `<path>.tmp`, flushes it to disk and renames it over
//! `<path>`, so an interrupted run never leaves a half-written file under the final name.

mod atomic;
mod channels;
mod delimited;
mod error;
pub mod force_trace;
pub mod gwy;
mod height_map;
mod json;
mod npy;
mod table;
pub mod trace;

pub use channels::{ChannelError, HeightChannels, height_channels};
pub use delimited::{CsvSpec, read_csv, read_csv_header, read_csv_reader, write_csv};
pub use error::{ColumnProblem, CsvProblem, IoError, Location};
pub use force_trace::{ForceTrace, ForceTraceError};
pub use gwy::{Channel, DataField, GwyError, GwyFile, read_gsf, read_gwy, write_gsf, write_gwy};
pub use height_map::{read_height_maps, write_height_maps};
pub use json::{ColumnDoc, ColumnsDoc, read_json, write_columns_json, write_json};
pub use npy::{sidecar_path, write_npy};
pub use table::{Column, ColumnData, MAX_LABELS, Table, check_monotonic};
pub use trace::PushTrace;
