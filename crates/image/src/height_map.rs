//! A height map with its physical extent (Gwyddion's data-field layout).

/// A rectangular height map.
///
/// - `xres`, `yres`: columns and rows (pixels).
/// - `xreal`, `yreal`: physical width and height of the whole map, m.
/// - `xoff`, `yoff`: position of the map's lower-left corner, m.
/// - `data`: heights, m, row-major with row 0 first; `data[i * xres + j]` is row i, column j.
///
/// Pixel-centre convention (Gwyddion's, MODEL.md §5.1): the centre of row i, column j is at
///
/// ```text
/// x = xoff + (j + ½)·xreal/xres,     y = yoff + (i + ½)·yreal/yres
/// ```
///
/// so row index grows with y and column index with x. Functions of this crate expect
/// `data.len() == xres·yres` ([`HeightMap::is_consistent`]); given an inconsistent map they
/// return it unchanged (or detect nothing) rather than panic.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightMap {
    /// Columns (pixels along x).
    pub xres: usize,
    /// Rows (pixels along y).
    pub yres: usize,
    /// Physical width of the field, m.
    pub xreal: f64,
    /// Physical height of the field, m.
    pub yreal: f64,
    /// x of the field's left edge, m.
    pub xoff: f64,
    /// y of the field's first row edge, m.
    pub yoff: f64,
    /// Heights, m, row-major (row 0 first), `xres·yres` values.
    pub data: Vec<f64>,
}

impl HeightMap {
    /// A map of `xres × yres` pixels over `xreal × yreal` m with its corner at the origin,
    /// filled with `value` (m).
    pub fn filled(xres: usize, yres: usize, xreal: f64, yreal: f64, value: f64) -> Self {
        Self {
            xres,
            yres,
            xreal,
            yreal,
            xoff: 0.0,
            yoff: 0.0,
            data: vec![value; xres * yres],
        }
    }

    /// A map with the same geometry as `self` and new data (same length expected).
    pub fn with_data(&self, data: Vec<f64>) -> Self {
        Self {
            data,
            ..self.clone()
        }
    }

    /// True when `data` holds exactly `xres·yres` values and the extent is positive and finite.
    pub fn is_consistent(&self) -> bool {
        self.data.len() == self.xres * self.yres
            && self.xres > 0
            && self.yres > 0
            && self.xreal.is_finite()
            && self.yreal.is_finite()
            && self.xreal > 0.0
            && self.yreal > 0.0
    }

    /// Pixel pitch along x, m: xreal/xres.
    pub fn dx(&self) -> f64 {
        self.xreal / self.xres as f64
    }

    /// Pixel pitch along y, m: yreal/yres.
    pub fn dy(&self) -> f64 {
        self.yreal / self.yres as f64
    }

    /// Centre (x, y) of row i, column j, m: (xoff + (j + ½)·dx, yoff + (i + ½)·dy).
    pub fn pixel_centre(&self, i: usize, j: usize) -> (f64, f64) {
        (
            self.xoff + (j as f64 + 0.5) * self.dx(),
            self.yoff + (i as f64 + 0.5) * self.dy(),
        )
    }

    /// Height of row i, column j, m, or `None` outside the map.
    pub fn get(&self, i: usize, j: usize) -> Option<f64> {
        if i < self.yres && j < self.xres {
            self.data.get(i * self.xres + j).copied()
        } else {
            None
        }
    }

    /// Smallest and largest height, m (`None` for an empty map).
    pub fn range(&self) -> Option<(f64, f64)> {
        let mut it = self.data.iter().copied().filter(|v| v.is_finite());
        let first = it.next()?;
        Some(it.fold((first, first), |(lo, hi), v| (lo.min(v), hi.max(v))))
    }

    /// Sample a map computed on a grid `factor` times finer per axis at the pixel centres
    /// of the coarse grid (MODEL.md §9.3: compute on an oversampled grid, then sample at
    /// pixel centres).
    ///
    /// With an odd factor a coarse centre coincides with the centre of fine pixel
    /// `k·factor + (factor − 1)/2`, which is taken as is. With an even factor it lies on the
    /// corner shared by four fine pixels, whose mean is taken. Returns `None` unless both
    /// resolutions are multiples of `factor` and the map is consistent.
    pub fn sample_centres(&self, factor: usize) -> Option<HeightMap> {
        if factor == 0
            || !self.is_consistent()
            || !self.xres.is_multiple_of(factor)
            || !self.yres.is_multiple_of(factor)
        {
            return None;
        }
        let (xres, yres) = (self.xres / factor, self.yres / factor);
        let at = |i: usize, j: usize| self.data[i * self.xres + j];
        let mut data = Vec::with_capacity(xres * yres);
        for i in 0..yres {
            for j in 0..xres {
                let (fi, fj) = (i * factor + factor / 2, j * factor + factor / 2);
                data.push(if factor % 2 == 1 {
                    at(fi, fj)
                } else {
                    0.25 * (at(fi - 1, fj - 1) + at(fi - 1, fj) + at(fi, fj - 1) + at(fi, fj))
                });
            }
        }
        Some(HeightMap {
            xres,
            yres,
            data,
            ..self.clone()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pixel_centres_follow_gwyddion() {
        let mut m = HeightMap::filled(4, 2, 4e-6, 1e-6, 0.0);
        m.xoff = 1e-6;
        let (x, y) = m.pixel_centre(1, 3);
        assert!((x - (1e-6 + 3.5e-6)).abs() < 1e-18);
        assert!((y - 0.75e-6).abs() < 1e-18);
        assert_eq!(m.dx(), 1e-6);
        assert_eq!(m.dy(), 0.5e-6);
    }

    #[test]
    fn odd_sampling_takes_the_coinciding_fine_pixel() {
        // fine value = x of the fine pixel centre: the coarse samples must equal the coarse
        // centres exactly (odd factor) or their mean (even factor, linear field)
        for factor in [3usize, 4] {
            let n = 2 * factor;
            let mut fine = HeightMap::filled(n, n, 2.0, 2.0, 0.0);
            for i in 0..n {
                for j in 0..n {
                    fine.data[i * n + j] = fine.pixel_centre(i, j).0;
                }
            }
            let coarse = fine.sample_centres(factor).unwrap();
            assert_eq!(coarse.xres, 2);
            assert!((coarse.data[0] - 0.5).abs() < 1e-15);
            assert!((coarse.data[3] - 1.5).abs() < 1e-15);
        }
        assert!(
            HeightMap::filled(5, 5, 1.0, 1.0, 0.0)
                .sample_centres(2)
                .is_none()
        );
    }
}
