//! Height-map figures: a grey-scale-free colour map (viridis) of a raster with physical axes,
//! a colour bar, and circles marking detected particles.

use crate::{FONT, PlotError, register_font, write_png};
use nanopush_image::HeightMap;
use plotters::prelude::*;
use std::path::Path;

/// Height of the plot area of a square map on the 760 px canvas (the caption, the margins and
/// the x labels take the rest), px.
const PLOT_HEIGHT_PX: f64 = 662.0;

/// A raster of heights with its physical extent, and circles to draw over it.
#[derive(Debug, Clone, PartialEq)]
pub struct MapFigure {
    /// Title.
    pub title: String,
    /// Columns (x pixels).
    pub xres: usize,
    /// Rows (y pixels); row 0 is drawn at the top, as Gwyddion does.
    pub yres: usize,
    /// Physical width, m.
    pub xreal: f64,
    /// Physical height, m.
    pub yreal: f64,
    /// Heights, m, row-major, row 0 first.
    pub data: Vec<f64>,
    /// Circles (x, y, radius), m, in the map's coordinates (origin at the top-left corner).
    pub circles: Vec<(f64, f64, f64)>,
    /// Length of a scale bar drawn in the lower-left corner, m (`None`: no bar). See
    /// [`MapFigure::scale_bar_length`] for a round length.
    pub scale_bar: Option<f64>,
}

impl MapFigure {
    /// The figure of a height map: its raster and extent (m), the title, the `circles`
    /// (x, y, radius), m, given in the map's own frame (the frame of `xoff`, `yoff`, where
    /// detections report their centres) and drawn relative to its corner, (x − xoff, y − yoff),
    /// and a round scale bar ([`MapFigure::scale_bar_length`] of `xreal`).
    pub fn from_height_map(
        map: &HeightMap,
        title: impl Into<String>,
        circles: &[(f64, f64, f64)],
    ) -> Self {
        Self {
            title: title.into(),
            xres: map.xres,
            yres: map.yres,
            xreal: map.xreal,
            yreal: map.yreal,
            data: map.data.clone(),
            circles: circles
                .iter()
                .map(|&(x, y, r)| (x - map.xoff, y - map.yoff, r))
                .collect(),
            scale_bar: Some(Self::scale_bar_length(map.xreal)),
        }
    }

    /// A round scale-bar length (1, 2 or 5 × 10ⁿ m) of at most a fifth of `width` (m).
    pub fn scale_bar_length(width: f64) -> f64 {
        if !(width > 0.0 && width.is_finite()) {
            return 0.0;
        }
        let target = 0.2 * width;
        let decade = 10f64.powf(target.log10().floor());
        [5.0, 2.0, 1.0]
            .into_iter()
            .map(|m| m * decade)
            .find(|&l| l <= target)
            .unwrap_or(decade)
    }

    /// Writes the map as a PNG (`.png` only: a raster does not belong in an SVG).
    pub fn save_png(&self, path: &Path) -> Result<(), PlotError> {
        self.save_png_at(path, [0.0, 0.0])
    }

    /// [`Self::save_png`] with the axes labelled in a frame in which the map's corner (row 0,
    /// column 0) lies at `origin` (x, y), m: e.g. stage coordinates, for an image whose
    /// `xoff`, `yoff` place it on the stage. The circles stay in the map's coordinates.
    pub fn save_png_at(&self, path: &Path, origin: [f64; 2]) -> Result<(), PlotError> {
        register_font();
        let shown = path.display().to_string();
        if path.extension().and_then(|e| e.to_str()) != Some("png") {
            return Err(PlotError::Extension(shown));
        }
        if self.data.len() != self.xres * self.yres || self.xres == 0 || self.yres == 0 {
            return Err(PlotError::Draw {
                path: shown,
                message: "map data length is not xres*yres".into(),
            });
        }
        // equal scales on both axes: the plot's height follows the frame's height / width
        // (a local scan of a few lines is a wide, low picture), about 662 px of the 760 px
        // canvas being the plot of a square map
        let ratio = (self.yreal / self.xreal).clamp(0.25, 4.0);
        let (w, h) = (
            900u32,
            (760.0 + PLOT_HEIGHT_PX * (ratio - 1.0)).round() as u32,
        );
        let mut buffer = vec![0u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
            self.draw(&root, origin).map_err(|e| PlotError::Draw {
                path: shown.clone(),
                message: e,
            })?;
            root.present().map_err(|e| PlotError::Draw {
                path: shown.clone(),
                message: e.to_string(),
            })?;
        }
        write_png(path, w, h, &buffer).map_err(|e| PlotError::Png {
            path: shown,
            message: e,
        })
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
        origin: [f64; 2],
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let (lo, hi) = self
            .data
            .iter()
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let span = if hi > lo { hi - lo } else { 1.0 };
        let (main, bar) = root.split_horizontally(760);
        let um = 1e6;
        let mut chart = ChartBuilder::on(&main)
            .caption(&self.title, (FONT, 20))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..self.xreal * um, self.yreal * um..0.0)
            .map_err(e)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_label_formatter(&|v| format!("{:.2}", v + origin[0] * um))
            .y_label_formatter(&|v| format!("{:.2}", v + origin[1] * um))
            .x_desc("x (µm)")
            .y_desc("y (µm)")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(e)?;
        let (dx, dy) = (self.xreal / self.xres as f64, self.yreal / self.yres as f64);
        let colour = |v: f64| {
            let c = colorous::VIRIDIS.eval_continuous(((v - lo) / span).clamp(0.0, 1.0));
            RGBColor(c.r, c.g, c.b)
        };
        chart
            .draw_series(
                (0..self.yres)
                    .flat_map(|i| (0..self.xres).map(move |j| (i, j)))
                    .map(|(i, j)| {
                        let v = self.data[i * self.xres + j];
                        Rectangle::new(
                            [
                                (j as f64 * dx * um, i as f64 * dy * um),
                                ((j + 1) as f64 * dx * um, (i + 1) as f64 * dy * um),
                            ],
                            colour(v).filled(),
                        )
                    }),
            )
            .map_err(e)?;
        for &(x, y, r) in &self.circles {
            let pts: Vec<(f64, f64)> = (0..=64)
                .map(|k| {
                    let a = k as f64 / 64.0 * std::f64::consts::TAU;
                    ((x + r * a.cos()) * um, (y + r * a.sin()) * um)
                })
                .collect();
            chart
                .draw_series(std::iter::once(PathElement::new(pts, RED.stroke_width(2))))
                .map_err(e)?;
            chart
                .draw_series(std::iter::once(Circle::new(
                    (x * um, y * um),
                    2,
                    RED.filled(),
                )))
                .map_err(e)?;
        }
        if let Some(len) = self.scale_bar.filter(|l| *l > 0.0 && l.is_finite()) {
            let (x0, y0) = (0.05 * self.xreal, 0.94 * self.yreal);
            let thick = 0.012 * self.yreal;
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x0 * um, y0 * um), ((x0 + len) * um, (y0 + thick) * um)],
                    WHITE.filled(),
                )))
                .map_err(e)?;
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x0 * um, y0 * um), ((x0 + len) * um, (y0 + thick) * um)],
                    BLACK.stroke_width(1),
                )))
                .map_err(e)?;
            let label = if len >= 1e-6 {
                format!("{} µm", len * 1e6)
            } else {
                format!("{} nm", (len * 1e9).round())
            };
            chart
                .draw_series(std::iter::once(Text::new(
                    label,
                    (x0 * um, (y0 - 0.05 * self.yreal) * um),
                    (FONT, 16).into_font().color(&WHITE),
                )))
                .map_err(e)?;
        }
        // colour bar in nm
        let nm = 1e9;
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(40)
            .margin_bottom(56)
            .margin_right(8)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..1.0, lo * nm..(lo + span) * nm)
            .map_err(e)?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc("height (nm)")
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 14))
            .draw()
            .map_err(e)?;
        let steps = 128;
        cb.draw_series((0..steps).map(|k| {
            let v0 = lo + span * k as f64 / steps as f64;
            let v1 = lo + span * (k + 1) as f64 / steps as f64;
            Rectangle::new([(0.0, v0 * nm), (1.0, v1 * nm)], colour(v0).filled())
        }))
        .map_err(e)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The figure keeps the raster and extent, moves circles into the corner's frame and
    /// picks the round bar: 2 µm for a 10 µm wide map (a fifth is 2 µm).
    #[test]
    fn from_height_map_keeps_the_raster_and_shifts_circles_to_the_corner() {
        let mut map = HeightMap::filled(3, 2, 10e-6, 4e-6, 1e-9);
        map.data[4] = 5e-9;
        map.xoff = 1e-6;
        map.yoff = -2e-6;
        let fig = MapFigure::from_height_map(&map, "t", &[(1.5e-6, -1.0e-6, 0.1e-6)]);
        assert_eq!(fig.title, "t");
        assert_eq!((fig.xres, fig.yres), (3, 2));
        assert_eq!((fig.xreal, fig.yreal), (10e-6, 4e-6));
        assert_eq!(fig.data, map.data);
        let (x, y, r) = fig.circles[0];
        assert!((x - 0.5e-6).abs() < 1e-18 && (y - 1.0e-6).abs() < 1e-18);
        assert_eq!(r, 0.1e-6);
        assert_eq!(fig.scale_bar, Some(2e-6));
    }

    /// Both axes have one scale: a circle of 250 nm drawn on a wide, a square and a tall
    /// frame comes out as wide as it is high (its red outline's bounding box), and the wide
    /// frame of a local scan gives a lower picture.
    #[test]
    fn a_circle_is_round_on_frames_of_any_aspect() {
        let dir = std::env::temp_dir().join(format!("nanopush-map-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut heights = Vec::new();
        for (k, (w, h)) in [(1.0e-6, 0.7e-6), (1.0e-6, 1.0e-6), (0.6e-6, 1.0e-6)]
            .into_iter()
            .enumerate()
        {
            let map = HeightMap::filled(32, 8, w, h, 0.0);
            let mut fig = MapFigure::from_height_map(&map, "", &[(0.5 * w, 0.5 * h, 250e-9)]);
            fig.scale_bar = None;
            let path = dir.join(format!("round{k}.png"));
            fig.save_png(&path).unwrap();
            let file = std::fs::File::open(&path).unwrap();
            let mut reader = png::Decoder::new(std::io::BufReader::new(file))
                .read_info()
                .unwrap();
            let mut buf = vec![0; reader.output_buffer_size()];
            let info = reader.next_frame(&mut buf).unwrap();
            let (iw, ih) = (info.width as usize, info.height as usize);
            heights.push(ih);
            let (mut x0, mut x1, mut y0, mut y1) = (usize::MAX, 0, usize::MAX, 0);
            for row in 0..ih {
                for col in 0..iw {
                    if buf[(row * iw + col) * 3..(row * iw + col) * 3 + 3] == [255, 0, 0] {
                        (x0, x1, y0, y1) = (x0.min(col), x1.max(col), y0.min(row), y1.max(row));
                    }
                }
            }
            let (cw, ch) = ((x1 - x0) as f64, (y1 - y0) as f64);
            assert!(
                (cw / ch - 1.0).abs() < 0.03,
                "{w:e} × {h:e} m: circle {cw} × {ch} px"
            );
        }
        assert!(
            heights[0] < heights[1] && heights[1] < heights[2],
            "{heights:?}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
