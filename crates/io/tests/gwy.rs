//! Gwyddion `.gwy` and `.gsf`: real files written by other software (values from their README,
//! read by independent readers), round trips, hand-built files with known byte offsets, hostile
//! inputs, and the Python `gwyfile` package as an independent reader and writer.

use nanopush_io::gwy::{
    Channel, DataField, GwyError, GwyFile, MAX_DEPTH, read_gsf, read_gwy, read_path, write_gsf,
    write_gwy, write_path,
};
use proptest::prelude::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The system allocator, recording the largest single request made on each thread, so a test
/// can assert that a hostile length field was refused before anything was allocated for it.
struct LargestRequest;

thread_local! {
    static LARGEST: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded unchanged to `System`; the bookkeeping touches only a
// thread-local `Cell` without a destructor (`try_with` is a no-op during thread teardown).
unsafe impl GlobalAlloc for LargestRequest {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = LARGEST.try_with(|c| c.set(c.get().max(layout.size())));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = LARGEST.try_with(|c| c.set(c.get().max(new_size)));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: LargestRequest = LargestRequest;

// ---------------------------------------------------------------------------------------------
// Helpers

/// The shared folder of real files, or `None` (with a note) when it is absent.
fn shared_dir() -> Option<PathBuf> {
    nanopush_testkit::shared_data(env!("CARGO_MANIFEST_DIR"), "gwy")
}

fn read_shared(dir: &Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Asserts `actual` equals the quoted decimal `text` to 1e-6 relative, or to ±1 in the last
/// quoted digit when the text has fewer digits than that.
fn assert_quoted(actual: f64, text: &str, what: &str) {
    let expected: f64 = text.parse().expect("quoted number");
    let (mantissa, exponent) = match text.split_once(['e', 'E']) {
        Some((m, e)) => (m, e.parse::<i32>().expect("exponent")),
        None => (text, 0),
    };
    let decimals = mantissa.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
    let last_digit = 10f64.powi(exponent - decimals);
    let tolerance = (1e-6 * expected.abs()).max(last_digit);
    assert!(
        (actual - expected).abs() <= tolerance,
        "{what}: {actual:e}, expected {text} (± {tolerance:e})"
    );
}

struct Stats {
    min: f64,
    max: f64,
    mean: f64,
}

fn stats(data: &[f64]) -> Stats {
    let min = data.iter().copied().fold(f64::INFINITY, f64::min);
    let max = data.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mean = data.iter().sum::<f64>() / data.len() as f64;
    Stats { min, max, mean }
}

fn cstr(s: &[u8]) -> Vec<u8> {
    let mut v = s.to_vec();
    v.push(0);
    v
}

/// A serialized object, built by hand: class, u32 size, body.
fn object(class: &str, body: &[u8]) -> Vec<u8> {
    let mut v = cstr(class.as_bytes());
    v.extend_from_slice(&(body.len() as u32).to_le_bytes());
    v.extend_from_slice(body);
    v
}

/// A `GWYP` component: name, type byte, value bytes.
fn comp(name: &str, kind: u8, value: &[u8]) -> Vec<u8> {
    let mut v = cstr(name.as_bytes());
    v.push(kind);
    v.extend_from_slice(value);
    v
}

/// A `GWYO` container entry: GLib type number, key, value bytes.
fn entry(gtype: u32, key: &str, value: &[u8]) -> Vec<u8> {
    let mut v = gtype.to_le_bytes().to_vec();
    v.extend(cstr(key.as_bytes()));
    v.extend_from_slice(value);
    v
}

fn doubles(data: &[f64]) -> Vec<u8> {
    let mut v = (data.len() as u32).to_le_bytes().to_vec();
    for x in data {
        v.extend_from_slice(&x.to_le_bytes());
    }
    v
}

fn unit(name: &str, unit: &[u8]) -> Vec<u8> {
    comp(
        name,
        b'o',
        &object("GwySIUnit", &comp("unitstr", b's', &cstr(unit))),
    )
}

/// A `GwyDataField` object with the given components after `xres` and `yres`.
fn field_object(xres: i32, yres: i32, rest: &[u8]) -> Vec<u8> {
    let mut body = comp("xres", b'i', &xres.to_le_bytes());
    body.extend(comp("yres", b'i', &yres.to_le_bytes()));
    body.extend_from_slice(rest);
    object("GwyDataField", &body)
}

fn field_rest(xreal: f64, yreal: f64, data: &[f64], xy: &[u8], z: &[u8]) -> Vec<u8> {
    let mut v = comp("xreal", b'd', &xreal.to_le_bytes());
    v.extend(comp("yreal", b'd', &yreal.to_le_bytes()));
    v.extend(unit("si_unit_xy", xy));
    v.extend(unit("si_unit_z", z));
    v.extend(comp("data", b'D', &doubles(data)));
    v
}

fn gwyp(container_body: &[u8]) -> Vec<u8> {
    let mut v = b"GWYP".to_vec();
    v.extend(object("GwyContainer", container_body));
    v
}

/// A small `GWYP` file built by hand: a 3 x 2 field titled "Small" with a meta entry.
fn small_gwyp() -> Vec<u8> {
    let data = [1.0, 2.0, 3.0, 4.0, 5.0, 6.5];
    let mut body = comp(
        "/0/data",
        b'o',
        &field_object(3, 2, &field_rest(3e-6, 2e-6, &data, b"m", b"V")),
    );
    body.extend(comp("/0/data/title", b's', &cstr(b"Small")));
    body.extend(comp("/0/data/visible", b'b', &[1]));
    body.extend(comp(
        "/0/meta",
        b'o',
        &object("GwyContainer", &comp("Operator", b's', &cstr(b"AFM"))),
    ));
    gwyp(&body)
}

/// A small `GWYO` (old format) file built by hand, with Latin-1 unit strings as old Gwyddion
/// wrote them.
fn small_gwyo() -> Vec<u8> {
    let data = [0.5, -0.25, 1e-9, 7.0];
    let mut body = entry(64, "/0/base/palette", &cstr(b"Gold"));
    body.extend(entry(
        80,
        "/0/data",
        &field_object(2, 2, &field_rest(8e-5, 4e-5, &data, b"\xb5m", b"nm")),
    ));
    body.extend(entry(24, "/0/some/int", &7i32.to_le_bytes()));
    body.extend(entry(60, "/0/some/double", &0.5f64.to_le_bytes()));
    body.extend(entry(20, "/0/some/bool", &[1]));
    let mut v = b"GWYO".to_vec();
    v.extend(object("GwyContainer", &body));
    v
}

fn parse_error(result: Result<GwyFile, GwyError>) -> (usize, String) {
    match result {
        Err(e @ GwyError::Parse { offset, .. }) => (offset, e.to_string()),
        other => panic!("expected a parse error, got {other:?}"),
    }
}

// ---------------------------------------------------------------------------------------------
// Real files

#[test]
fn gwyfile_test_gwy_reads_with_its_readme_values() {
    let Some(dir) = shared_dir() else { return };
    let file = read_gwy(&read_shared(&dir, "gwyfile-test.gwy")).expect("read");
    assert_eq!(file.channels.len(), 1);
    let ch = &file.channels[0];
    assert_eq!(ch.title, "Test");
    assert!(ch.mask.is_none());
    let f = &ch.field;
    assert_eq!((f.xres, f.yres), (128, 128));
    assert_eq!((f.xreal, f.yreal), (128.0, 128.0));
    assert_eq!((f.si_unit_xy.as_str(), f.si_unit_z.as_str()), ("", ""));
    let s = stats(&f.data);
    assert_eq!((s.min, s.max), (0.0, 0.001));
    assert_quoted(s.mean, "0.000515297", "mean");
    assert_quoted(f.get(0, 0).unwrap(), "0.00082493854", "data[0][0]");
    assert_quoted(f.get(44, 33).unwrap(), "0.00085301", "data[44][33]");
}

#[test]
fn pto_gwy_reads_four_channels_with_their_readme_values() {
    let Some(dir) = shared_dir() else { return };
    let file = read_gwy(&read_shared(&dir, "PTO_110_Virgin0001.gwy")).expect("read");
    let titles: Vec<&str> = file.channels.iter().map(|c| c.title.as_str()).collect();
    assert_eq!(
        titles,
        [
            "HeightRetrace",
            "AmplitudeRetrace",
            "DeflectionRetrace",
            "PhaseRetrace"
        ]
    );
    for ch in &file.channels {
        let f = &ch.field;
        assert_eq!(
            (f.xres, f.yres, f.data.len()),
            (256, 256, 65536),
            "{}",
            ch.title
        );
        assert_eq!(
            (f.xreal, f.yreal),
            (1.003921568627451e-05, 1.003921568627451e-05)
        );
        assert_eq!(f.si_unit_xy, "m");
    }
    let [height, amplitude, deflection, phase] = &file.channels[..] else {
        unreachable!()
    };
    let h = stats(&height.field.data);
    assert_eq!(height.field.si_unit_z, "m");
    assert_quoted(h.min, "-1.54586e-08", "height min");
    assert_quoted(h.max, "1.09637e-07", "height max");
    assert_quoted(
        height.field.get(0, 0).unwrap(),
        "-3.8585313e-10",
        "height[0][0]",
    );
    assert_eq!(amplitude.field.si_unit_z, "m");
    assert_quoted(
        stats(&amplitude.field.data).max,
        "1.60214e-09",
        "amplitude max",
    );
    assert_eq!(deflection.field.si_unit_z, "m");
    assert_quoted(
        stats(&deflection.field.data).mean,
        "1.01194e-07",
        "deflection mean",
    );
    let p = stats(&phase.field.data);
    assert_eq!(phase.field.si_unit_z, "deg");
    assert_quoted(p.min, "-89.9843", "phase min");
    assert_quoted(p.max, "269.939", "phase max");
    // /0/meta: the instrument's strings, UTF-8 (values read with a separate Python walker).
    let meta = |k: &str| {
        file.meta
            .iter()
            .find(|(key, _)| key == k)
            .map(|(_, v)| v.as_str())
    };
    assert_eq!(meta("ScanSize"), Some("1e-05"));
    assert_eq!(meta("MicroscopeModel"), Some("Cypher"));
    assert_eq!(meta("LaserModule"), Some("10x30 µm Laser"));
    assert_eq!(file.meta.first().map(|(k, _)| k.as_str()), Some("ADCgain"));
}

/// The two old-format files: values in metres, legacy display units in Latin-1.
#[test]
fn old_format_gwy_files_read_with_their_readme_values() {
    let Some(dir) = shared_dir() else { return };
    let cases = [
        (
            "GwiddionReader_chip.gwy",
            300,
            8e-05,
            [
                "1.2514912e-05",
                "1.9495428e-05",
                "1.6141403e-05",
                "1.8345124e-05",
            ],
        ),
        (
            "GwiddionReader_bipm.gwy",
            500,
            5e-06,
            [
                "1.6878404e-05",
                "1.7016424e-05",
                "1.6944531e-05",
                "1.6992528e-05",
            ],
        ),
    ];
    for (name, res, real, [min, max, mean, first]) in cases {
        let file = read_gwy(&read_shared(&dir, name)).expect(name);
        assert_eq!(file.channels.len(), 1, "{name}");
        let f = &file.channels[0].field;
        assert_eq!((f.xres, f.yres), (res, res), "{name}");
        // The README rounds: the chip's stored size is 7.999999999999999e-05, 1 ulp below.
        for size in [f.xreal, f.yreal] {
            assert!((size - real).abs() <= 1e-15 * real, "{name}: {size:e}");
        }
        assert_eq!(f.si_unit_xy, "\u{b5}m", "{name}");
        assert_eq!(f.si_unit_z, "nm", "{name}");
        let s = stats(&f.data);
        assert_quoted(s.min, min, name);
        assert_quoted(s.max, max, name);
        assert_quoted(s.mean, mean, name);
        assert_quoted(f.get(0, 0).unwrap(), first, name);
        assert!(file.meta.is_empty());
    }
}

#[test]
fn chip_gsf_reads_with_its_readme_values_and_matches_the_gwy_as_f32() {
    let Some(dir) = shared_dir() else { return };
    let bytes = read_shared(&dir, "GwiddionReader_chip.gsf");
    assert_eq!(
        &bytes[117..120],
        b"\n\0\0",
        "header padded with NULs to byte 120"
    );
    let (f, title) = read_gsf(&bytes).expect("read gsf");
    assert_eq!(title, "Topography");
    assert_eq!((f.xres, f.yres), (300, 300));
    assert_eq!((f.xreal, f.yreal), (8e-05, 8e-05));
    assert_eq!((f.si_unit_xy.as_str(), f.si_unit_z.as_str()), ("m", "m"));
    let s = stats(&f.data);
    assert_quoted(s.min, "1.2514912e-05", "min");
    assert_quoted(s.max, "1.9495428e-05", "max");
    assert_quoted(f.get(0, 0).unwrap(), "1.8345125e-05", "data[0][0]");
    // The same chip in the old .gwy file: every value is the f64 rounded to f32.
    let gwy = read_gwy(&read_shared(&dir, "GwiddionReader_chip.gwy")).expect("read gwy");
    let g = &gwy.channels[0].field;
    assert!(
        f.data
            .iter()
            .zip(&g.data)
            .all(|(a, b)| *a == f64::from(*b as f32))
    );
    // And through the path helper.
    let via_path = read_path(dir.join("GwiddionReader_chip.gsf")).expect("read_path");
    assert_eq!(via_path.channels[0].field, f);
}

#[test]
fn every_prefix_of_a_real_file_is_rejected() {
    let Some(dir) = shared_dir() else { return };
    let bytes = read_shared(&dir, "gwyfile-test.gwy");
    for n in 0..bytes.len() {
        assert!(read_gwy(&bytes[..n]).is_err(), "prefix of {n} bytes");
    }
}

// ---------------------------------------------------------------------------------------------
// Round trips

fn rich_file() -> GwyFile {
    let height = DataField::new(
        3,
        2,
        3e-6,
        2e-6,
        vec![1e-9, -0.0, f64::NAN, f64::INFINITY, 5e-324, -1.5e300],
    )
    .and_then(|f| f.with_offsets(-1e-6, 2.5e-7))
    .expect("field")
    .with_units("m", "m");
    let mask = DataField::new(3, 2, 3e-6, 2e-6, vec![0.0, 1.0, 1.0, 0.0, 0.0, 1.0])
        .expect("mask")
        .with_units("m", "");
    let phase = DataField::new(1, 4, 1.0, 0.1, vec![-89.5, 0.1, 0.2, 269.9])
        .expect("phase")
        .with_units("µm", "deg");
    GwyFile {
        channels: vec![
            Channel {
                title: "Height".into(),
                field: height,
                mask: Some(mask),
            },
            Channel {
                title: "Phase ° µ".into(),
                field: phase,
                mask: None,
            },
        ],
        meta: vec![
            ("Operator".into(), "Sitti".into()),
            ("Temperature".into(), "21.5 °C".into()),
            ("Empty".into(), String::new()),
        ],
    }
}

fn assert_same_bits(a: &DataField, b: &DataField) {
    assert_eq!((a.xres, a.yres), (b.xres, b.yres));
    for (x, y) in [
        (a.xreal, b.xreal),
        (a.yreal, b.yreal),
        (a.xoff, b.xoff),
        (a.yoff, b.yoff),
    ] {
        assert_eq!(x.to_bits(), y.to_bits());
    }
    assert_eq!(a.si_unit_xy, b.si_unit_xy);
    assert_eq!(a.si_unit_z, b.si_unit_z);
    let bits = |f: &DataField| f.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(a), bits(b));
}

#[test]
fn gwy_round_trip_preserves_everything_bit_for_bit() {
    let file = rich_file();
    file.validate().expect("valid");
    let bytes = write_gwy(&file);
    assert_eq!(&bytes[..4], b"GWYP");
    let back = read_gwy(&bytes).expect("read back");
    assert_eq!(back.channels.len(), 2);
    for (a, b) in file.channels.iter().zip(&back.channels) {
        assert_eq!(a.title, b.title);
        assert_same_bits(&a.field, &b.field);
        assert_eq!(a.mask.is_some(), b.mask.is_some());
        if let (Some(ma), Some(mb)) = (&a.mask, &b.mask) {
            assert_same_bits(ma, mb);
        }
    }
    assert_eq!(back.meta, file.meta);
    assert_eq!(write_gwy(&back), bytes, "rewriting gives the same bytes");
}

#[test]
fn gwy_writer_emits_the_documented_layout() {
    let field = DataField::new(1, 1, 1.0, 2.0, vec![4.0]).expect("field");
    let file = GwyFile {
        channels: vec![Channel {
            title: "T".into(),
            field,
            mask: None,
        }],
        meta: vec![],
    };
    let mut rest = comp("xreal", b'd', &1.0f64.to_le_bytes());
    rest.extend(comp("yreal", b'd', &2.0f64.to_le_bytes()));
    rest.extend(comp("xoff", b'd', &0.0f64.to_le_bytes()));
    rest.extend(comp("yoff", b'd', &0.0f64.to_le_bytes()));
    rest.extend(unit("si_unit_xy", b""));
    rest.extend(unit("si_unit_z", b""));
    rest.extend(comp("data", b'D', &doubles(&[4.0])));
    let mut body = comp("/0/data", b'o', &field_object(1, 1, &rest));
    body.extend(comp("/0/data/title", b's', &cstr(b"T")));
    assert_eq!(write_gwy(&file), gwyp(&body));
}

#[test]
fn gsf_round_trip_preserves_f32_values_and_the_header() {
    let data: Vec<f64> = (0..12).map(|i| f64::from(i as f32 * 0.375 - 1.0)).collect();
    let field = DataField::new(4, 3, 4e-6, 3e-6, data)
        .and_then(|f| f.with_offsets(1e-7, -2e-7))
        .expect("field")
        .with_units("m", "V");
    let bytes = write_gsf(&field, "Topography µ");
    assert!(bytes.starts_with(b"Gwyddion Simple Field 1.0\nXRes = 4\nYRes = 3\n"));
    let header_end = bytes.iter().position(|&b| b == 0).expect("NUL");
    let data_start = bytes.len() - 4 * 12;
    assert_eq!(data_start % 4, 0);
    assert!((1..=4).contains(&(data_start - header_end)));
    assert!(bytes[header_end..data_start].iter().all(|&b| b == 0));
    assert_eq!(&bytes[data_start..data_start + 4], &(-1.0f32).to_le_bytes());
    let (back, title) = read_gsf(&bytes).expect("read back");
    assert_eq!(title, "Topography µ");
    assert_same_bits(&field, &back);
}

#[test]
fn path_helpers_choose_the_format_by_extension_and_name_the_path() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = rich_file();
    let gwy = dir.path().join("scan.GWY");
    write_path(&gwy, &file).expect("write gwy");
    assert_eq!(std::fs::read(&gwy).expect("bytes"), write_gwy(&file));
    let back = read_path(&gwy).expect("read gwy");
    assert_eq!(back.meta, file.meta);
    assert!(!dir.path().join("scan.GWY.tmp").exists());

    let single = GwyFile {
        channels: vec![Channel {
            title: "Phase".into(),
            field: file.channels[1].field.clone(),
            mask: None,
        }],
        meta: vec![],
    };
    let gsf = dir.path().join("scan.gsf");
    write_path(&gsf, &single).expect("write gsf");
    let back = read_path(&gsf).expect("read gsf");
    assert_eq!(back.channels[0].title, "Phase");
    assert_eq!(back.channels[0].field.xres, 1);

    let err = write_path(&gsf, &file).expect_err("two channels do not fit GSF");
    assert!(err.to_string().contains("scan.gsf"), "{err}");
    let err = read_path(dir.path().join("scan.txt")).expect_err("unknown extension");
    assert!(err.to_string().contains("scan.txt"), "{err}");
    let err = read_path(dir.path().join("missing.gwy")).expect_err("absent");
    assert!(err.to_string().contains("missing.gwy"), "{err}");
    let bad = dir.path().join("bad.gwy");
    std::fs::write(&bad, b"GWYPxx").expect("write");
    let err = read_path(&bad).expect_err("garbage");
    assert!(
        err.to_string()
            .starts_with(&format!("{}: byte ", bad.display())),
        "{err}"
    );
}

#[test]
fn validate_rejects_what_the_format_cannot_store() {
    let mut file = rich_file();
    file.channels[0].title = "a\0b".into();
    assert!(file.validate().is_err());
    let mut file = rich_file();
    file.meta.push(("Operator".into(), "again".into()));
    assert!(file.validate().is_err());
    let mut file = rich_file();
    file.channels[0].field.data.pop();
    assert!(file.validate().is_err());
    let mut file = rich_file();
    file.channels[1].mask = file.channels[0].mask.clone();
    assert!(file.validate().is_err(), "mask of another shape");
}

// ---------------------------------------------------------------------------------------------
// The data model

#[test]
fn data_field_new_validates_and_get_is_row_major() {
    let f = DataField::new(3, 2, 3.0, 1.0, vec![0.0, 1.0, 2.0, 10.0, 11.0, 12.0]).expect("ok");
    assert_eq!(f.get(1, 2), Some(12.0));
    assert_eq!(f.get(0, 1), Some(1.0));
    assert_eq!(f.get(2, 0), None);
    assert_eq!(f.get(0, 3), None);
    // Pixel centres: x = xoff + (j + 0.5) xreal / xres, y = yoff + (i + 0.5) yreal / yres.
    assert_eq!(f.pixel_centre(0, 0), (0.5, 0.25));
    assert_eq!(f.pixel_centre(1, 2), (2.5, 0.75));
    let shifted = f.clone().with_offsets(10.0, -1.0).expect("ok");
    assert_eq!(shifted.pixel_centre(1, 2), (12.5, -0.25));

    let err = DataField::new(3, 2, 3.0, 1.0, vec![0.0; 5]).expect_err("short");
    assert_eq!(
        err.to_string(),
        "invalid data field: data has 5 values, expected xres * yres = 3 * 2 = 6"
    );
    assert!(DataField::new(0, 2, 1.0, 1.0, vec![]).is_err());
    assert!(DataField::new(1 << 16, 1, 1.0, 1.0, vec![0.0; 1 << 16]).is_err());
    assert!(DataField::new(1, 1, 0.0, 1.0, vec![0.0]).is_err());
    assert!(DataField::new(1, 1, 1.0, f64::NAN, vec![0.0]).is_err());
    assert!(f.with_offsets(f64::INFINITY, 0.0).is_err());
}

// ---------------------------------------------------------------------------------------------
// Hand-built files: both formats, exact error offsets

#[test]
fn hand_built_new_and_old_format_files_read() {
    let file = read_gwy(&small_gwyp()).expect("GWYP");
    let ch = &file.channels[0];
    assert_eq!(ch.title, "Small");
    assert_eq!((ch.field.xres, ch.field.yres), (3, 2));
    assert_eq!(ch.field.get(1, 2), Some(6.5));
    assert_eq!((ch.field.xoff, ch.field.yoff), (0.0, 0.0));
    assert_eq!(ch.field.si_unit_z, "V");
    assert_eq!(file.meta, [("Operator".to_owned(), "AFM".to_owned())]);

    let old = read_gwy(&small_gwyo()).expect("GWYO");
    let f = &old.channels[0].field;
    assert_eq!(old.channels[0].title, "");
    assert_eq!((f.xres, f.yres, f.xreal, f.yreal), (2, 2, 8e-5, 4e-5));
    assert_eq!(f.data, [0.5, -0.25, 1e-9, 7.0]);
    assert_eq!(f.si_unit_xy, "µm", "Latin-1 0xB5 is the micro sign");
}

#[test]
fn channels_come_in_the_order_of_their_numbers() {
    let one = |v: f64| field_object(1, 1, &field_rest(1.0, 1.0, &[v], b"", b""));
    let mut body = comp("/10/data", b'o', &one(10.0));
    body.extend(comp("/2/data", b'o', &one(2.0)));
    body.extend(comp("/2/data/title", b's', &cstr(b"two")));
    body.extend(comp("/02/data", b'o', &one(99.0))); // not a channel key
    body.extend(comp("/3/mask", b'o', &one(1.0))); // a mask without a channel
    let file = read_gwy(&gwyp(&body)).expect("read");
    let values: Vec<f64> = file.channels.iter().map(|c| c.field.data[0]).collect();
    assert_eq!(values, [2.0, 10.0]);
    assert_eq!(file.channels[0].title, "two");
}

#[test]
fn a_wrong_type_names_the_byte_and_the_component_path() {
    let mut rest = comp("xres", b'd', &3.0f64.to_le_bytes());
    rest.extend(comp("yres", b'i', &1i32.to_le_bytes()));
    rest.extend(field_rest(1.0, 1.0, &[1.0, 2.0, 3.0], b"", b""));
    let body = comp("/0/data", b'o', &object("GwyDataField", &rest));
    // "GWYP" 4 + "GwyContainer\0" 13 + size 4 + "/0/data\0" 8 + 'o' 1 + "GwyDataField\0" 13
    // + size 4 + "xres\0" 5 = byte 52 holds the type.
    let (offset, message) = parse_error(read_gwy(&gwyp(&body)));
    assert_eq!(offset, 52);
    assert_eq!(
        message,
        "byte 52: component `/0/data` > `xres`: expected type 'i', found 'd'"
    );
}

#[test]
fn field_rules_are_enforced_on_reading() {
    let read = |xres: i32, yres: i32, data: &[f64]| {
        let body = comp(
            "/0/data",
            b'o',
            &field_object(xres, yres, &field_rest(1.0, 1.0, data, b"", b"")),
        );
        parse_error(read_gwy(&gwyp(&body))).1
    };
    let m = read(2, 2, &[1.0, 2.0, 3.0]);
    assert!(
        m.contains("data has 3 values, expected xres * yres = 2 * 2 = 4"),
        "{m}"
    );
    assert!(read(0, 1, &[]).contains("xres = 0: expected 1 to 32768"));
    assert!(read(1, -5, &[]).contains("yres = -5"));
    assert!(read(40000, 1, &[]).contains("xres = 40000"));
    let m = read(1 << 15, 1 << 12, &[]);
    assert!(m.contains("expected at most 67108864 values"), "{m}");

    // A missing required component.
    let mut rest = comp("xreal", b'd', &1.0f64.to_le_bytes());
    rest.extend(comp("data", b'D', &doubles(&[1.0])));
    let body = comp("/0/data", b'o', &field_object(1, 1, &rest));
    let (_, m) = parse_error(read_gwy(&gwyp(&body)));
    assert!(
        m.contains("component `/0/data`: expected component `yreal` of type 'd'"),
        "{m}"
    );

    // A mask of another shape than its field.
    let mut body = comp(
        "/0/data",
        b'o',
        &field_object(2, 1, &field_rest(1.0, 1.0, &[1.0, 2.0], b"", b"")),
    );
    body.extend(comp(
        "/0/mask",
        b'o',
        &field_object(1, 1, &field_rest(1.0, 1.0, &[1.0], b"", b"")),
    ));
    let (_, m) = parse_error(read_gwy(&gwyp(&body)));
    assert!(m.contains("expected a mask of 2 x 1"), "{m}");

    // A data field where a unit belongs.
    let mut rest = comp("xreal", b'd', &1.0f64.to_le_bytes());
    rest.extend(comp("yreal", b'd', &1.0f64.to_le_bytes()));
    rest.extend(comp("si_unit_z", b'o', &object("GwyFoo", &[])));
    rest.extend(comp("data", b'D', &doubles(&[1.0])));
    let body = comp("/0/data", b'o', &field_object(1, 1, &rest));
    let (_, m) = parse_error(read_gwy(&gwyp(&body)));
    assert!(
        m.contains("`/0/data` > `si_unit_z`: expected an object `GwySIUnit`, found `GwyFoo`"),
        "{m}"
    );
}

#[test]
fn framing_faults_are_rejected_with_their_offsets() {
    // Unknown type byte: "GWYP" 4 + "GwyContainer\0" 13 + size 4 + "/x\0" 3 = byte 24.
    let (offset, m) = parse_error(read_gwy(&gwyp(&comp("/x", b'z', &[0; 8]))));
    assert_eq!(offset, 24);
    assert!(m.contains("expected a component type"), "{m}");
    assert!(m.contains("found 'z'"), "{m}");

    // An object size larger than what remains.
    let mut bytes = small_gwyp();
    bytes[17..21].copy_from_slice(&u32::MAX.to_le_bytes());
    let (offset, m) = parse_error(read_gwy(&bytes));
    assert_eq!(offset, 17);
    assert!(
        m.contains("object `GwyContainer` declares 4294967295 bytes"),
        "{m}"
    );

    // A name with a control character.
    let (_, m) = parse_error(read_gwy(&gwyp(&comp("/0/\x01", b'i', &[0; 4]))));
    assert!(
        m.contains("expected a component name as UTF-8 or Latin-1 text"),
        "{m}"
    );

    // Bad magic, trailing bytes, a top level that is not a container.
    assert!(
        parse_error(read_gwy(b"GWYX"))
            .1
            .contains("expected the magic")
    );
    let mut bytes = small_gwyp();
    bytes.push(0);
    assert!(
        parse_error(read_gwy(&bytes))
            .1
            .contains("found 1 more bytes")
    );
    let mut bytes = b"GWYP".to_vec();
    bytes.extend(object("GwySIUnit", &[]));
    assert!(
        parse_error(read_gwy(&bytes))
            .1
            .contains("expected an object `GwyContainer`")
    );

    // An old-format entry of an unknown GLib type.
    let mut bytes = b"GWYO".to_vec();
    bytes.extend(object("GwyContainer", &entry(999, "/0/x", &[])));
    let (offset, m) = parse_error(read_gwy(&bytes));
    assert_eq!(offset, 21);
    assert!(
        m.contains("component `/0/x`: expected an old-format value type"),
        "{m}"
    );

    // A duplicate channel.
    let one = field_object(1, 1, &field_rest(1.0, 1.0, &[1.0], b"", b""));
    let mut body = comp("/0/data", b'o', &one);
    body.extend(comp("/0/data", b'o', &one));
    assert!(
        parse_error(read_gwy(&gwyp(&body)))
            .1
            .contains("appears a second time")
    );
}

#[test]
fn a_repeated_component_is_rejected_at_its_second_occurrence() {
    // in a data field, in a unit and in the metadata container: the error names the
    // component and the byte offset of its second copy
    let rest = field_rest(1.0, 1.0, &[1.0], b"m", b"m");
    let mut twice_xreal = rest.clone();
    twice_xreal.extend(comp("xreal", b'd', &2.0f64.to_le_bytes()));
    // an object component `name` of `class` holding the string component `key` twice
    let doubled = |name: &str, class: &str, key: &str| {
        let strings = [comp(key, b's', &cstr(b"a")), comp(key, b's', &cstr(b"b"))];
        comp(name, b'o', &object(class, &strings.concat()))
    };
    let doubled_unit = doubled("si_unit_z", "GwySIUnit", "unitstr");
    let twice_unitstr = [
        comp("xreal", b'd', &1.0f64.to_le_bytes()),
        comp("yreal", b'd', &1.0f64.to_le_bytes()),
        doubled_unit,
        comp("data", b'D', &doubles(&[1.0])),
    ]
    .concat();
    let meta = doubled("/0/meta", "GwyContainer", "Date");
    let field = |rest: &[u8]| comp("/0/data", b'o', &field_object(1, 1, rest));
    let cases = [
        ("xreal", gwyp(&field(&twice_xreal))),
        ("si_unit_z", gwyp(&field(&twice_unitstr))),
        ("Date", gwyp(&[field(&rest), meta].concat())),
    ];
    for (name, bytes) in cases {
        let (offset, m) = parse_error(read_gwy(&bytes));
        assert!(m.contains("appears a second time"), "{name}: {m}");
        assert!(m.contains(name), "{name}: {m}");
        // the second copy's name starts at the reported offset
        let second = match name {
            "si_unit_z" => b"unitstr\0".as_slice(),
            _ => name.as_bytes(),
        };
        assert_eq!(
            &bytes[offset..offset + second.len().min(bytes.len() - offset)],
            second,
            "{name}: {m}"
        );
        let first = bytes
            .windows(second.len())
            .position(|w| w == second)
            .expect("present");
        assert!(
            offset > first,
            "{name}: first at {first}, error at {offset}"
        );
    }
}

/// `depth` nested objects below the top-level container, in an ignored entry.
fn nested(depth: usize) -> Vec<u8> {
    let mut inner = object("GwyX", &[]);
    for _ in 1..depth {
        inner = object("GwyX", &comp("child", b'o', &inner));
    }
    gwyp(&comp("/0/deep", b'o', &inner))
}

#[test]
fn nesting_is_bounded() {
    // The container is depth 1, so MAX_DEPTH - 1 nested objects are the most allowed.
    assert!(read_gwy(&nested(MAX_DEPTH - 1)).is_ok());
    let (_, m) = parse_error(read_gwy(&nested(MAX_DEPTH)));
    assert!(m.contains("nested at most 32 deep"), "{m}");
    let (_, m) = parse_error(read_gwy(&nested(1000)));
    assert!(m.contains("nested at most 32 deep"), "{m}");
}

#[test]
fn huge_counts_fail_without_allocating() {
    LARGEST.with(|c| c.set(0));
    for kind in [b'C', b'I', b'Q', b'D', b'S', b'O'] {
        let bytes = gwyp(&comp("/0/x", kind, &u32::MAX.to_le_bytes()));
        let (offset, m) = parse_error(read_gwy(&bytes));
        assert_eq!(offset, 27, "{m}"); // 21 + "/0/x\0" 5 + type 1
        assert!(m.contains("array '"), "{m}");
        assert!(m.contains("4294967295 elements"), "{m}");
    }
    // A data array that claims the largest field: the count is checked before allocation.
    let mut rest = comp("xreal", b'd', &1.0f64.to_le_bytes());
    rest.extend(comp("yreal", b'd', &1.0f64.to_le_bytes()));
    rest.extend(comp("data", b'D', &(1u32 << 26).to_le_bytes()));
    let bytes = gwyp(&comp(
        "/0/data",
        b'o',
        &field_object(1 << 13, 1 << 13, &rest),
    ));
    assert!(
        parse_error(read_gwy(&bytes))
            .1
            .contains("67108864 elements")
    );
    // A GSF header that claims the largest field over a few bytes of data.
    let gsf = b"Gwyddion Simple Field 1.0\nXRes = 32768\nYRes = 2048\n\0\0\0\0\0\0\0\0";
    assert!(read_gsf(gsf).is_err());
    // The claims above are 4 GiB to 32 GiB; nothing near them may have been requested (the
    // largest legitimate buffer here is the few-hundred-byte file itself).
    let largest = LARGEST.with(Cell::get);
    assert!(
        largest < 1 << 20,
        "largest single allocation {largest} bytes"
    );
}

#[test]
fn every_truncation_of_small_files_is_rejected() {
    let gsf = write_gsf(&rich_file().channels[1].field, "Phase");
    let files = [small_gwyp(), small_gwyo(), write_gwy(&rich_file())];
    for bytes in &files {
        assert!(read_gwy(bytes).is_ok());
        for n in 0..bytes.len() {
            assert!(read_gwy(&bytes[..n]).is_err(), "prefix of {n} bytes");
        }
    }
    assert!(read_gsf(&gsf).is_ok());
    for n in 0..gsf.len() {
        assert!(read_gsf(&gsf[..n]).is_err(), "GSF prefix of {n} bytes");
    }
}

#[test]
fn gsf_faults_are_rejected_with_their_offsets() {
    let ok = b"Gwyddion Simple Field 1.0\nXRes = 1\nYRes = 1\n\0\0\0\0\0\0\x80\x3f";
    assert_eq!(ok.len() % 4, 0);
    let (f, title) = read_gsf(ok).expect("minimal GSF");
    assert_eq!(
        (f.xreal, f.yreal, f.get(0, 0), title.as_str()),
        (1.0, 1.0, Some(1.0), "")
    );
    let message = |bytes: &[u8]| match read_gsf(bytes) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted"),
    };
    let m = message(b"Gwyddion Simple Field 1.0\nXRes = x\nYRes = 1\n\0\0\0\0\0\0\0\0\0");
    assert!(
        m.starts_with("byte 26: component `XRes`: expected an integer"),
        "{m}"
    );
    let m = message(b"Gwyddion Simple Field 1.0\nXRes 1\n\0\0\0\0\0");
    assert!(
        m.starts_with("byte 26: expected a header line `name = value`"),
        "{m}"
    );
    let m = message(b"Gwyddion Simple Field 1.0\nYRes = 1\n\0\0\0\0\0\0\0\0\0\0");
    assert!(m.contains("`XRes = ...`"), "{m}");
    let m = message(b"Gwyddion Simple Field 1.0\nXRes = 1\nYRes = 1\n\0x\0\0\0\0\x80\x3f");
    assert!(
        m.starts_with("byte 45: expected NUL padding up to byte 48"),
        "{m}"
    );
    let m = message(b"Gwyddion Simple Field 1.0\nXRes = 1\nYRes = 1\n\0\0\0\0\0\0\x80\x3f\0\0\0\0");
    assert!(m.contains("found 4 more bytes"), "{m}");
    let m = message(b"Gwyddion Simple Field 1.0\nXRes = 1\nYRes = 1\nXReal = -1\n\0\0\0\0\x80\x3f");
    assert!(
        m.contains("xreal = -1: expected a finite positive size"),
        "{m}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// Random byte flips in valid files: any result, never a panic.
    #[test]
    fn byte_flips_never_panic(
        which in 0usize..3,
        flips in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
    ) {
        let mut bytes = match which {
            0 => small_gwyp(),
            1 => small_gwyo(),
            _ => write_gsf(&rich_file().channels[0].field, "x"),
        };
        for (index, value) in flips {
            let i = index.index(bytes.len());
            bytes[i] = value;
        }
        let _ = read_gwy(&bytes);
        let _ = read_gsf(&bytes);
    }

    /// Arbitrary bytes after a valid magic: never a panic.
    #[test]
    fn arbitrary_bytes_never_panic(tail in prop::collection::vec(any::<u8>(), 0..256)) {
        for magic in [&b"GWYP"[..], b"GWYO", b"Gwyddion Simple Field 1.0\n"] {
            let mut bytes = magic.to_vec();
            bytes.extend_from_slice(&tail);
            let _ = read_gwy(&bytes);
            let _ = read_gsf(&bytes);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The Python `gwyfile` package as an independent reader and writer

fn python_gwyfile() -> bool {
    nanopush_testkit::python_modules(&["gwyfile", "numpy"])
}

fn python(script: &str, arg: &Path) -> String {
    let out = Command::new("python3")
        .env("PYTHONIOENCODING", "utf-8")
        .args(["-c", script])
        .arg(arg)
        .output()
        .expect("run python3");
    assert!(
        out.status.success(),
        "python failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8 output")
}

#[test]
fn python_gwyfile_reads_what_we_write() {
    if !python_gwyfile() {
        return;
    }
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("ours.gwy");
    write_path(&path, &rich_file()).expect("write");
    let script = r#"
import sys, gwyfile
obj = gwyfile.load(sys.argv[1])
for title, f in gwyfile.util.get_datafields(obj).items():
    d = f.data
    print(title, d.shape[0], d.shape[1], repr(f.xreal), repr(f.yreal), repr(f.xoff),
          repr(f.yoff), f.si_unit_xy.unitstr, f.si_unit_z.unitstr, repr(float(d[1, 0])), sep='|')
print('meta', obj['/0/meta']['Temperature'], sep='|')
print('mask', obj['/0/mask'].data.shape, repr(float(obj['/0/mask'].data[0, 1])), sep='|')
"#;
    let out = python(script, &path);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(
        lines,
        [
            "Height|2|3|3e-06|2e-06|-1e-06|2.5e-07|m|m|inf",
            "Phase ° µ|4|1|1.0|0.1|0.0|0.0|µm|deg|0.1",
            "meta|21.5 °C",
            "mask|(2, 3)|1.0",
        ]
    );
}

#[test]
fn we_read_what_python_gwyfile_writes() {
    if !python_gwyfile() {
        return;
    }
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("theirs.gwy");
    let script = r#"
import sys, numpy as np
from gwyfile.objects import GwyContainer, GwyDataField, GwySIUnit
obj = GwyContainer()
data = np.arange(12, dtype=float).reshape((3, 4)) * 0.5e-9
obj['/0/data'] = GwyDataField(data, xreal=4e-6, yreal=3e-6, xoff=1e-7, yoff=2e-7,
                              si_unit_xy=GwySIUnit(unitstr='m'), si_unit_z=GwySIUnit(unitstr='m'))
obj['/0/data/title'] = 'Python'
obj['/1/data'] = GwyDataField(np.array([[1.0, -2.0]]), si_unit_xy=GwySIUnit(unitstr=''),
                              si_unit_z=GwySIUnit(unitstr='V'))
obj.tofile(sys.argv[1])
"#;
    python(script, &path);
    let file = read_path(&path).expect("read python's file");
    assert_eq!(file.channels.len(), 2);
    let f = &file.channels[0].field;
    assert_eq!(file.channels[0].title, "Python");
    assert_eq!((f.xres, f.yres, f.xreal, f.yreal), (4, 3, 4e-6, 3e-6));
    assert_eq!((f.xoff, f.yoff), (1e-7, 2e-7));
    assert_eq!(f.get(2, 1), Some(9.0 * 0.5e-9));
    assert_eq!(f.si_unit_z, "m");
    let g = &file.channels[1].field;
    assert_eq!(
        (g.xres, g.yres, g.data.as_slice()),
        (2, 1, &[1.0, -2.0][..])
    );
    assert_eq!(g.si_unit_z, "V");
}
