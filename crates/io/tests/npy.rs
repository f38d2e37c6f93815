//! NPY output: read back with ndarray-npy, the header checked byte by byte, and NumPy itself
//! when it is importable.

use nanopush_io::{ColumnsDoc, Table, sidecar_path, write_npy};
use ndarray::Array2;
use ndarray_npy::ReadNpyExt;
use std::path::Path;
use std::process::Command;

const FORCE: [f64; 3] = [0.1, -2.5e-9, 1e-300];

fn trace() -> Table {
    let mut t = Table::new();
    t.push_f64("t_s", "s", "time", vec![0.0, 1e-6, 2e-6])
        .push_f64("stage_x_m", "m", "stage x position", vec![1e-9, 2e-9, 3e-9])
        .push_f64(
            "force_measured_n",
            "N",
            "measured lateral force",
            FORCE.to_vec(),
        )
        .push_label(
            "mode",
            "contact mode",
            vec![0, 2, 1],
            ["free", "stick", "sliding"],
        );
    t
}

fn written(dir: &Path) -> std::path::PathBuf {
    let path = dir.join("trace.npy");
    write_npy(&trace(), &path).expect("write npy");
    path
}

#[test]
fn npy_reads_back_with_ndarray_npy() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = written(dir.path());
    let file = std::fs::File::open(&path).expect("open");
    let a = Array2::<f64>::read_npy(file).expect("read npy");
    assert_eq!(a.shape(), [3, 4]);
    assert_eq!(a.column(0).to_vec(), [0.0, 1e-6, 2e-6]);
    assert_eq!(a.column(2).to_vec(), FORCE);
    assert_eq!(a.column(3).to_vec(), [0.0, 2.0, 1.0]);
    assert_eq!(a.row(1).to_vec(), [1e-6, 2e-9, -2.5e-9, 2.0]);
    assert!(!dir.path().join("trace.npy.tmp").exists());
}

#[test]
fn sidecar_describes_the_columns() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = written(dir.path());
    let sidecar = sidecar_path(&path);
    assert_eq!(
        sidecar.file_name().and_then(|n| n.to_str()),
        Some("trace.npy.json")
    );
    let text = std::fs::read_to_string(&sidecar).expect("sidecar");
    assert!(text.ends_with("}\n"));
    let json: serde_json::Value = serde_json::from_str(&text).expect("json");
    let columns = json["columns"].as_array().expect("columns array");
    assert_eq!(columns.len(), 4);
    assert_eq!(columns[2]["name"], "force_measured_n");
    assert_eq!(columns[2]["unit"], "N");
    assert_eq!(columns[2]["description"], "measured lateral force");
    assert!(columns[2].get("labels").is_none());
    assert_eq!(
        columns[3]["labels"],
        serde_json::json!(["free", "stick", "sliding"])
    );
    let doc: ColumnsDoc = serde_json::from_str(&text).expect("typed");
    assert_eq!(doc, ColumnsDoc::of(&trace()));
}

/// The NPY 1.0 layout checked by hand: magic, version, header length, header dict, then
/// rows*columns little-endian f64 in C order.
#[test]
fn npy_header_bytes_by_hand() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bytes = std::fs::read(written(dir.path())).expect("read");
    assert_eq!(&bytes[..6], b"\x93NUMPY");
    assert_eq!(&bytes[6..8], [1, 0], "format version 1.0");
    let header_len = usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
    let data_start = 10 + header_len;
    assert_eq!(data_start % 16, 0, "data aligned to 16 bytes");
    let header = std::str::from_utf8(&bytes[10..data_start]).expect("ascii header");
    assert!(header.contains("'descr': '<f8'"), "{header}");
    assert!(header.contains("'fortran_order': False"), "{header}");
    assert!(header.contains("'shape': (3, 4)"), "{header}");
    assert!(header.ends_with('\n'));
    let data = &bytes[data_start..];
    assert_eq!(data.len(), 3 * 4 * 8);
    let value = |row: usize, col: usize| {
        let at = (row * 4 + col) * 8;
        let mut le = [0u8; 8];
        le.copy_from_slice(&data[at..at + 8]);
        f64::from_le_bytes(le)
    };
    assert_eq!(value(1, 2).to_bits(), FORCE[1].to_bits());
    assert_eq!(value(2, 2).to_bits(), FORCE[2].to_bits());
    assert_eq!(value(1, 3), 2.0);
}

/// NumPy reads the file (CI installs numpy; without it, the hand check above still runs).
#[test]
fn numpy_loads_the_file() {
    if !nanopush_testkit::python_modules(&["numpy"]) {
        return;
    }
    let dir = tempfile::tempdir().expect("tempdir");
    let path = written(dir.path());
    let script = "import sys, numpy\n\
                  a = numpy.load(sys.argv[1])\n\
                  print(a.shape, a.dtype.str, a.flags['C_CONTIGUOUS'], int(a.view(numpy.uint64)[1, 2]), int(a[2, 3]))";
    let out = Command::new("python3")
        .args(["-c", script])
        .arg(&path)
        .output()
        .expect("run python3");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).expect("utf8");
    assert_eq!(
        stdout.trim(),
        format!("(3, 4) <f8 True {} 1", FORCE[1].to_bits())
    );
}

#[test]
fn npy_rejects_non_finite_values_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("bad.npy");
    let mut t = Table::new();
    t.push_f64("x_m", "m", "", vec![f64::NAN]);
    let msg = write_npy(&t, &path).expect_err("nan").to_string();
    assert!(msg.starts_with("column `x_m` row 1: NaN"), "{msg}");
    assert!(!path.exists() && !sidecar_path(&path).exists());
}
