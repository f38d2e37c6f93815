//! Height maps ([`nanopush_image::HeightMap`]) in Gwyddion files: the conversions to and from a
//! [`DataField`], and writing or reading whole files of them.
//!
//! The two types share Gwyddion's layout: `xres` × `yres` values, row-major, row 0 first, over
//! `xreal` × `yreal` with the corner at (`xoff`, `yoff`), heights and lengths in m. A field
//! made from a map carries the units `m` (x, y) and `m` (values).

use crate::gwy::{Channel, DataField, GwyError, GwyFile, read_path, write_path};
use nanopush_image::HeightMap;
use std::path::Path;

impl TryFrom<&HeightMap> for DataField {
    type Error = GwyError;

    /// The field of a map, units `m` and `m`; fails (naming the value and the rule) when the
    /// map breaks a rule of [`DataField::validate`] (shape, data length, finite positive size,
    /// finite offsets).
    fn try_from(map: &HeightMap) -> Result<Self, GwyError> {
        Ok(
            DataField::new(map.xres, map.yres, map.xreal, map.yreal, map.data.clone())?
                .with_offsets(map.xoff, map.yoff)?
                .with_units("m", "m"),
        )
    }
}

impl From<&DataField> for HeightMap {
    /// The map of a field: geometry and values as stored. The values are taken as heights in
    /// m, the file's units are not converted (Gwyddion 2 stores base SI units; old `GWYO`
    /// files may name a display unit such as `nm` for values that are in metres).
    fn from(field: &DataField) -> Self {
        HeightMap {
            xres: field.xres,
            yres: field.yres,
            xreal: field.xreal,
            yreal: field.yreal,
            xoff: field.xoff,
            yoff: field.yoff,
            data: field.data.clone(),
        }
    }
}

/// Writes height maps as the channels of one Gwyddion file, `.gwy` or `.gsf` by the extension
/// ([`write_path`]: atomic, checked first): `channels` are (title, map) in channel order,
/// `meta` the (key, value) strings of `/0/meta`. A `.gsf` file holds exactly one channel and
/// no metadata. Errors name the path, or the map value that no field can hold.
pub fn write_height_maps(
    path: impl AsRef<Path>,
    channels: &[(&str, &HeightMap)],
    meta: &[(&str, &str)],
) -> Result<(), GwyError> {
    let channels = channels
        .iter()
        .map(|&(title, map)| {
            Ok(Channel {
                title: title.into(),
                field: DataField::try_from(map)?,
                mask: None,
            })
        })
        .collect::<Result<Vec<_>, GwyError>>()?;
    let file = GwyFile {
        channels,
        meta: meta
            .iter()
            .map(|&(k, v)| (k.to_owned(), v.to_owned()))
            .collect(),
    };
    write_path(path, &file)
}

/// Reads the channels of a `.gwy` or `.gsf` file ([`read_path`]) as (title, height map), in
/// channel order; masks and metadata are left out. Errors name the path and the byte offset.
pub fn read_height_maps(path: impl AsRef<Path>) -> Result<Vec<(String, HeightMap)>, GwyError> {
    let file = read_path(path)?;
    Ok(file
        .channels
        .iter()
        .map(|c| (c.title.clone(), HeightMap::from(&c.field)))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> HeightMap {
        let mut m = HeightMap::filled(3, 2, 3e-6, 1e-6, 0.0);
        m.data = vec![1e-9, 2e-9, 3e-9, 4e-9, 5e-9, 6e-9];
        m.xoff = -1e-6;
        m.yoff = 2e-6;
        m
    }

    /// A map survives map → field → map unchanged, and the field has Gwyddion's pixel centres.
    #[test]
    fn map_field_round_trip() {
        let m = map();
        let f = DataField::try_from(&m).unwrap();
        assert_eq!((f.si_unit_xy.as_str(), f.si_unit_z.as_str()), ("m", "m"));
        assert_eq!(f.get(1, 2), Some(6e-9));
        // centre of row 1, column 2: (−1 + 2.5·1, 2 + 1.5·0.5) µm
        let (x, y) = f.pixel_centre(1, 2);
        assert!(
            (x - 1.5e-6).abs() < 1e-18 && (y - 2.75e-6).abs() < 1e-18,
            "{x} {y}"
        );
        assert_eq!(HeightMap::from(&f), m);
    }

    /// A map no field can hold is refused with the offending value named.
    #[test]
    fn inconsistent_maps_are_refused() {
        let mut m = map();
        m.data.pop();
        let e = DataField::try_from(&m).unwrap_err().to_string();
        assert!(e.contains("5 values") && e.contains("3 * 2"), "{e}");
        let mut m = map();
        m.xreal = f64::NAN;
        let e = DataField::try_from(&m).unwrap_err().to_string();
        assert!(e.contains("xreal") && e.contains("NaN"), "{e}");
    }

    /// Two maps written as `.gwy` come back bit for bit, with titles; one as `.gsf` comes back
    /// to the f32 precision of that format.
    #[test]
    fn files_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let (a, mut b) = (map(), map());
        b.data.iter_mut().for_each(|v| *v *= -1.0);
        let gwy = dir.path().join("two.gwy");
        write_height_maps(&gwy, &[("A", &a), ("B", &b)], &[("Software", "test")]).unwrap();
        let back = read_height_maps(&gwy).unwrap();
        assert_eq!(back, vec![("A".to_owned(), a.clone()), ("B".to_owned(), b)]);
        let gsf = dir.path().join("one.gsf");
        write_height_maps(&gsf, &[("A", &a)], &[]).unwrap();
        let (title, one) = &read_height_maps(&gsf).unwrap()[0];
        assert_eq!(title, "A");
        for (x, y) in one.data.iter().zip(&a.data) {
            assert!((x / y - 1.0).abs() < 1e-7, "{x} vs {y}");
        }
        let e = write_height_maps(dir.path().join("x.gsf"), &[("A", &a)], &[("k", "v")]);
        assert!(e.unwrap_err().to_string().contains("x.gsf"));
    }
}
