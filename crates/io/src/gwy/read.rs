//! Reading `.gwy` files: the top-level container's channels, masks, titles and metadata.

use super::error::{GwyError, Problem};
use super::field::{Channel, DataField, GwyFile, check_geometry, check_len, check_shape};
use super::serial::{Comp, Cur, Obj, read_obj, validate};
use std::collections::BTreeMap;

/// Reads a Gwyddion native file, new (`GWYP`) or old (`GWYO`) format.
///
/// The whole file is checked first (framing, names, types, nesting at most
/// [`super::MAX_DEPTH`] deep), then the channels are taken from the top-level `GwyContainer`:
/// `/N/data` (a `GwyDataField`), `/N/data/title`, `/N/mask`, and `/0/meta` (a container of
/// strings). Channels are returned in ascending order of `N`; other entries are ignored.
/// Strings are decoded as UTF-8, or as Latin-1 where they are not valid UTF-8.
pub fn read_gwy(bytes: &[u8]) -> Result<GwyFile, GwyError> {
    let old = match bytes.get(..4) {
        Some(b"GWYP") => false,
        Some(b"GWYO") => true,
        _ => {
            return Err(GwyError::at(
                0,
                Problem::Unexpected {
                    expected: "the magic `GWYP` or `GWYO`".to_owned(),
                    found: super::error::escaped(&bytes[..bytes.len().min(4)]),
                },
            ));
        }
    };
    let mut cur = Cur::new(bytes, 4);
    let top = read_obj(&mut cur, old)?;
    if cur.left() > 0 {
        return Err(GwyError::at(
            cur.pos,
            Problem::Trailing { extra: cur.left() },
        ));
    }
    validate(&top, 1)?;
    top.expect_class("GwyContainer")?;
    read_container(&top)
}

#[derive(Default)]
struct Parts {
    field: Option<DataField>,
    title: Option<String>,
    mask: Option<(usize, DataField)>,
}

fn read_container(top: &Obj<'_>) -> Result<GwyFile, GwyError> {
    let mut parts: BTreeMap<u32, Parts> = BTreeMap::new();
    let mut meta = None;
    for comp in top.components() {
        let comp = comp?;
        let Some((n, rest)) = channel_key(&comp.name) else {
            continue;
        };
        let first = match rest {
            "data" => parts
                .entry(n)
                .or_default()
                .field
                .replace(read_field(&comp)?)
                .is_none(),
            "data/title" => parts
                .entry(n)
                .or_default()
                .title
                .replace(comp.string()?)
                .is_none(),
            "mask" => {
                let mask = read_field(&comp)?;
                parts
                    .entry(n)
                    .or_default()
                    .mask
                    .replace((comp.offset, mask))
                    .is_none()
            }
            "meta" if n == 0 => meta.replace(read_meta(&comp)?).is_none(),
            _ => true,
        };
        only_once(first, &comp)?;
    }
    let mut channels = Vec::with_capacity(parts.len());
    for (n, part) in parts {
        let Some(field) = part.field else { continue };
        let mask = match part.mask {
            Some((offset, mask)) if (mask.xres, mask.yres) != (field.xres, field.yres) => {
                return Err(GwyError::at(
                    offset,
                    Problem::MaskShape {
                        xres: field.xres,
                        yres: field.yres,
                        mask_xres: mask.xres,
                        mask_yres: mask.yres,
                    },
                )
                .within(&format!("/{n}/mask")));
            }
            other => other.map(|(_, mask)| mask),
        };
        channels.push(Channel {
            title: part.title.unwrap_or_default(),
            field,
            mask,
        });
    }
    Ok(GwyFile {
        channels,
        meta: meta.unwrap_or_default(),
    })
}

/// `/N/rest` with `N` a decimal number as Gwyddion writes it (no sign, no leading zero).
fn channel_key(name: &str) -> Option<(u32, &str)> {
    let (number, rest) = name.strip_prefix('/')?.split_once('/')?;
    let canonical = !number.is_empty()
        && number.bytes().all(|b| b.is_ascii_digit())
        && (number == "0" || !number.starts_with('0'));
    if canonical {
        Some((number.parse().ok()?, rest))
    } else {
        None
    }
}

/// A `GwyDataField` component.
fn read_field(comp: &Comp<'_>) -> Result<DataField, GwyError> {
    let obj = comp.object()?;
    read_field_object(&obj).map_err(|e| e.within(&comp.name))
}

fn read_field_object(obj: &Obj<'_>) -> Result<DataField, GwyError> {
    obj.expect_class("GwyDataField")?;
    let mut xres = None;
    let mut yres = None;
    let mut xreal = None;
    let mut yreal = None;
    let mut xoff = None;
    let mut yoff = None;
    let mut unit_xy = None;
    let mut unit_z = None;
    let mut data = None;
    for comp in obj.components() {
        let comp = comp?;
        let first = match &*comp.name {
            "xres" => xres.replace((comp.int()?, comp.offset)).is_none(),
            "yres" => yres.replace((comp.int()?, comp.offset)).is_none(),
            "xreal" => xreal.replace(comp.double()?).is_none(),
            "yreal" => yreal.replace(comp.double()?).is_none(),
            "xoff" => xoff.replace(comp.double()?).is_none(),
            "yoff" => yoff.replace(comp.double()?).is_none(),
            "si_unit_xy" => unit_xy.replace(read_unit(&comp)?).is_none(),
            "si_unit_z" => unit_z.replace(read_unit(&comp)?).is_none(),
            "data" => data.replace(comp.array(b'D')?).is_none(),
            _ => true,
        };
        only_once(first, &comp)?;
    }
    let missing = |name, kind| GwyError::at(obj.offset, Problem::Missing { name, kind });
    let (xres, xres_at) = xres.ok_or_else(|| missing("xres", b'i'))?;
    let (yres, _) = yres.ok_or_else(|| missing("yres", b'i'))?;
    let xreal = xreal.ok_or_else(|| missing("xreal", b'd'))?;
    let yreal = yreal.ok_or_else(|| missing("yreal", b'd'))?;
    let data = data.ok_or_else(|| missing("data", b'D'))?;
    let (xoff, yoff) = (xoff.unwrap_or(0.0), yoff.unwrap_or(0.0));
    let field_error = |offset, p| GwyError::at(offset, Problem::Field(p));
    let (xres, yres) =
        check_shape(i64::from(xres), i64::from(yres)).map_err(|p| field_error(xres_at, p))?;
    check_len(xres, yres, data.count).map_err(|p| field_error(data.offset, p).within("data"))?;
    check_geometry(xreal, yreal, xoff, yoff).map_err(|p| field_error(obj.offset, p))?;
    Ok(DataField {
        xres,
        yres,
        xreal,
        yreal,
        xoff,
        yoff,
        si_unit_xy: unit_xy.unwrap_or_default(),
        si_unit_z: unit_z.unwrap_or_default(),
        data: data.doubles().collect(),
    })
}

/// `Ok` when `first` (the component's name had not yet been seen in its object), else the
/// duplicate-component error at the component's offset.
fn only_once(first: bool, comp: &Comp<'_>) -> Result<(), GwyError> {
    if first {
        return Ok(());
    }
    Err(GwyError::at(
        comp.offset,
        Problem::Duplicate {
            name: comp.name.to_string(),
        },
    ))
}

/// A `GwySIUnit` component's `unitstr` (empty when absent).
fn read_unit(comp: &Comp<'_>) -> Result<String, GwyError> {
    let obj = comp.object()?;
    let inner = || -> Result<String, GwyError> {
        obj.expect_class("GwySIUnit")?;
        let mut unit = None;
        for c in obj.components() {
            let c = c?;
            if c.name == "unitstr" {
                only_once(unit.replace(c.string()?).is_none(), &c)?;
            }
        }
        Ok(unit.unwrap_or_default())
    };
    inner().map_err(|e| e.within(&comp.name))
}

/// `/0/meta`: a `GwyContainer` of strings.
fn read_meta(comp: &Comp<'_>) -> Result<Vec<(String, String)>, GwyError> {
    let obj = comp.object()?;
    let inner = || -> Result<Vec<(String, String)>, GwyError> {
        obj.expect_class("GwyContainer")?;
        let mut meta = Vec::new();
        let mut keys = std::collections::HashSet::new();
        for c in obj.components() {
            let c = c?;
            let value = c.string()?;
            only_once(keys.insert(c.name.clone()), &c)?;
            meta.push((c.name.into_owned(), value));
        }
        Ok(meta)
    };
    inner().map_err(|e| e.within(&comp.name))
}
