//! Scan requests and tapping-mode images (MODEL.md §5.1, §9).

use nanopush_image::HeightMap;
use serde::{Deserialize, Serialize};

use crate::{Capabilities, InstrumentError};

/// A rectangular tapping-mode frame: `pixels[1]` lines along the slow axis y, each of
/// `pixels[0]` pixels along the fast axis x. A square image and a local scan of a few lines
/// across a particle are both frames.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScanRequest {
    /// Frame centre in stage coordinates x, y, m (where the tip stands after the scan).
    pub centre: [f64; 2],
    /// Frame size [width along x, height along y], m (MODEL.md §12.1: 2.5 µm square).
    pub size: [f64; 2],
    /// [pixels per line, lines per frame] (MODEL.md §12.1: 50 × 50).
    pub pixels: [usize; 2],
    /// Time per pixel and direction T_px, s (trace and retrace: the frame takes about
    /// 2·N_x·N_y·T_px; MODEL.md §12.1: 10 ms).
    pub pixel_time: f64,
}

impl ScanRequest {
    /// A square frame of side `size` (m) with `pixels` pixels per line and as many lines,
    /// `pixel_time` s per pixel and direction.
    pub fn square(centre: [f64; 2], size: f64, pixels: usize, pixel_time: f64) -> Self {
        Self {
            centre,
            size: [size; 2],
            pixels: [pixels; 2],
            pixel_time,
        }
    }

    /// Checks the request against the scanner's limits and the stage range: width and height
    /// in (0, scan_max_size] m, pixels per line in [2, scan_max_pixels], lines in
    /// [1, scan_max_pixels], pixel time > 0 s, and the whole frame inside the x–y stage range.
    pub fn check(&self, caps: &Capabilities) -> Result<(), InstrumentError> {
        let bad = |what: &str, value: f64, unit: &str, allowed: String| {
            Err(InstrumentError::InvalidScan {
                what: what.into(),
                value,
                unit: unit.into(),
                allowed,
            })
        };
        for (name, v) in ["width", "height"].into_iter().zip(self.size) {
            if !(v > 0.0 && v <= caps.scan_max_size) {
                return bad(name, v, "m", format!("(0, {:e}] m", caps.scan_max_size));
            }
        }
        if self.pixels[0] < 2 || self.pixels[0] > caps.scan_max_pixels {
            return bad(
                "pixels",
                self.pixels[0] as f64,
                "pixels",
                format!("[2, {}] pixels per line", caps.scan_max_pixels),
            );
        }
        if self.pixels[1] < 1 || self.pixels[1] > caps.scan_max_pixels {
            return bad(
                "lines",
                self.pixels[1] as f64,
                "lines",
                format!("[1, {}] lines per frame", caps.scan_max_pixels),
            );
        }
        if !(self.pixel_time.is_finite() && self.pixel_time > 0.0) {
            return bad("pixel_time", self.pixel_time, "s", "> 0 s".into());
        }
        for (i, name) in ["centre x", "centre y"].into_iter().enumerate() {
            let r = caps.stage_range[i];
            let c = self.centre[i];
            let (lo, hi) = (r.min + self.size[i] / 2.0, r.max - self.size[i] / 2.0);
            if !(c.is_finite() && c >= lo && c <= hi) {
                return bad(
                    name,
                    c,
                    "m",
                    format!("[{lo:e}, {hi:e}] m (the whole frame inside the stage range)"),
                );
            }
        }
        Ok(())
    }

    /// Nominal duration of the frame, s: 2·N_x·N_y·T_px (trace and retrace of every line).
    pub fn duration(&self) -> f64 {
        2.0 * (self.pixels[0] * self.pixels[1]) as f64 * self.pixel_time
    }

    /// An empty height map of the frame placed in stage coordinates: N_x × N_y pixels over
    /// width × height, corner at centre − size/2 (m), every height `value` (m).
    pub fn blank_map(&self, value: f64) -> HeightMap {
        let mut map = HeightMap::filled(
            self.pixels[0],
            self.pixels[1],
            self.size[0],
            self.size[1],
            value,
        );
        map.xoff = self.centre[0] - self.size[0] / 2.0;
        map.yoff = self.centre[1] - self.size[1] / 2.0;
        map
    }
}

/// A tapping-mode image as the instrument delivers it.
///
/// `map` is placed in stage coordinates: its corner is `xoff = centre_x − width/2`,
/// `yoff = centre_y − height/2`, so [`HeightMap::pixel_centre`] gives the stage position of a
/// pixel directly (MODEL.md §5.1, seed (13)); heights in m, in the z sensor's coordinate or
/// relative to any level (detection levels the map itself). Ground truth is never part of a
/// scan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scan {
    /// The request that produced it.
    pub request: ScanRequest,
    /// Instrument time at the start of the frame, s.
    pub t_start: f64,
    /// Instrument time at its end, s.
    pub t_end: f64,
    /// The height image, m, in stage coordinates.
    #[serde(with = "map_serde")]
    pub map: HeightMap,
}

/// Serde for [`HeightMap`] (which the pure image crate keeps free of serde): the Gwyddion
/// field layout with explicit unit-suffixed keys.
mod map_serde {
    use nanopush_image::HeightMap;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize, Deserialize)]
    struct Field {
        xres: usize,
        yres: usize,
        xreal_m: f64,
        yreal_m: f64,
        xoff_m: f64,
        yoff_m: f64,
        data_m: Vec<f64>,
    }

    pub fn serialize<S: Serializer>(map: &HeightMap, s: S) -> Result<S::Ok, S::Error> {
        Field {
            xres: map.xres,
            yres: map.yres,
            xreal_m: map.xreal,
            yreal_m: map.yreal,
            xoff_m: map.xoff,
            yoff_m: map.yoff,
            data_m: map.data.clone(),
        }
        .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<HeightMap, D::Error> {
        let f = Field::deserialize(d)?;
        Ok(HeightMap {
            xres: f.xres,
            yres: f.yres,
            xreal: f.xreal_m,
            yreal: f.yreal_m,
            xoff: f.xoff_m,
            yoff: f.yoff_m,
            data: f.data_m,
        })
    }
}
