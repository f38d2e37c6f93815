//! Levelling (MODEL.md §10.1): a background plane, then row offsets.

use nalgebra::{Matrix3, Vector3};

use crate::height_map::HeightMap;

/// Largest number of pixels the background statistics (plane, median, MAD) are taken from;
/// larger maps are subsampled with a fixed stride. The median's standard error is then
/// ≈ 1.25·σ/√n, below 0.005·σ (1.5 pm at σ = 0.3 nm), negligible against the 10·σ threshold
/// and the 0.2-pixel centre accuracy; 2¹⁶ samples (a 256 × 256 map) take a quarter of the
/// time of 2¹⁸.
pub(crate) const BACKGROUND_SAMPLES: usize = 1 << 16;

/// Rounds of background selection after the first fit (MODEL.md §10.1: iterate three times).
const ROUNDS: usize = 3;

/// Background rule: residuals at most median + `MAD_FACTOR`·MAD (MODEL.md §10.1).
const MAD_FACTOR: f64 = 3.0;

/// A plane over a map, z = a + b·u + c·v (a, b, c in m), in the map's centred fractional
/// coordinates u = (x − x_off)/x_real − ½ and v = (y − y_off)/y_real − ½ (x, y in m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// Height at the map's centre, m.
    pub a: f64,
    /// Rise across the map's width, m.
    pub b: f64,
    /// Rise across the map's height, m.
    pub c: f64,
    /// The map's corner and size (x_off, y_off, x_real, y_real), m.
    frame: (f64, f64, f64, f64),
}

impl Plane {
    /// The plane's height at (x, y), m.
    pub fn at(&self, x: f64, y: f64) -> f64 {
        let (xoff, yoff, xreal, yreal) = self.frame;
        self.a + self.b * ((x - xoff) / xreal - 0.5) + self.c * ((y - yoff) / yreal - 0.5)
    }
}

/// The least-squares plane of the background (MODEL.md §10.1), which [`level_plane`]
/// subtracts: (a, b, c) minimise Σ (z − a − b·u − c·v)² over the background pixels, heights z
/// in m at pixel centres. The first fit takes every pixel; then, three times, the background
/// is re-selected as the pixels whose residual is ≤ median + 3·MAD (MAD = median absolute
/// deviation of the residuals) and the plane refitted. Particles, being high, drop out.
/// On an exactly flat background with particles covering less than half the map the plane
/// is recovered to rounding. Maps larger than 2¹⁶ pixels are fitted on
/// that many pixels taken at a fixed stride. The zero plane for an inconsistent map.
pub fn background_plane(map: &HeightMap) -> Plane {
    let frame = (map.xoff, map.yoff, map.xreal, map.yreal);
    if !map.is_consistent() {
        return Plane {
            a: 0.0,
            b: 0.0,
            c: 0.0,
            frame,
        };
    }
    let xres = map.xres;
    // at most BACKGROUND_SAMPLES pixels at a fixed stride, in centred, dimensionless
    // coordinates (which keep the normal equations well conditioned)
    let stride = map.data.len().div_ceil(BACKGROUND_SAMPLES).max(1);
    let picked: Vec<usize> = (0..map.data.len()).step_by(stride).collect();
    let z: Vec<f64> = picked.iter().map(|&k| map.data[k]).collect();
    let coords: Vec<(f64, f64)> = picked
        .iter()
        .map(|&k| {
            (
                ((k % xres) as f64 + 0.5) / xres as f64 - 0.5,
                ((k / xres) as f64 + 0.5) / map.yres as f64 - 0.5,
            )
        })
        .collect();
    let plane_at = |c: &Vector3<f64>, n: usize| c[0] + c[1] * coords[n].0 + c[2] * coords[n].1;
    let mut background = vec![true; z.len()];
    let mut coef = fit_plane(&z, &coords, &background);
    for _ in 0..ROUNDS {
        let residual: Vec<f64> = (0..z.len()).map(|n| z[n] - plane_at(&coef, n)).collect();
        select_background(&residual, &mut background);
        coef = fit_plane(&z, &coords, &background);
    }
    Plane {
        a: coef[0],
        b: coef[1],
        c: coef[2],
        frame,
    }
}

/// Subtract the least-squares plane of the background ([`background_plane`], MODEL.md
/// §10.1):
///
/// ```text
/// z'(x, y) = z(x, y) − (a + b·u + c·v)
/// ```
pub fn level_plane(map: &HeightMap) -> HeightMap {
    if !map.is_consistent() {
        return map.clone();
    }
    let plane = background_plane(map);
    map.with_data(
        (0..map.data.len())
            .map(|k| {
                let (x, y) = map.pixel_centre(k / map.xres, k % map.xres);
                map.data[k] - plane.at(x, y)
            })
            .collect(),
    )
}

/// Remove the scan-line offsets and keep the tilt (MODEL.md §10.1): [`level_rows`] of the
/// plane-levelled map, with the background plane added back. A sphere's image stays a
/// sphere (subtracting a plane shears it, and shifts its cap-fit apex by the slope times the
/// cap radius), so this is what [`crate::detect()`] should be given. Heights in m.
pub fn remove_line_offsets(map: &HeightMap) -> HeightMap {
    if !map.is_consistent() {
        return map.clone();
    }
    let plane = background_plane(map);
    let at = |k: usize| {
        let (x, y) = map.pixel_centre(k / map.xres, k % map.xres);
        plane.at(x, y)
    };
    let levelled =
        level_rows(&map.with_data((0..map.data.len()).map(|k| map.data[k] - at(k)).collect()));
    map.with_data(
        levelled
            .data
            .iter()
            .enumerate()
            .map(|(k, v)| v + at(k))
            .collect(),
    )
}

/// Subtract each row's background median (MODEL.md §10.1), which removes line offsets:
///
/// ```text
/// z'(i, j) = z(i, j) − median{ z(i, j') : (i, j') in the background }
/// ```
///
/// The background is selected over the whole map (pixels ≤ median + 3·MAD, three rounds), not
/// row by row, so that a row crossed by particles over more than half its length is still
/// levelled on its substrate pixels. Selection and subtraction are repeated three times on
/// the corrected map. A row without background pixels (its offset far beyond the others'
/// spread) is shifted by its lowest decile instead, and selected again in the next round.
/// Heights in m.
pub fn level_rows(map: &HeightMap) -> HeightMap {
    if !map.is_consistent() {
        return map.clone();
    }
    let mut data = map.data.clone();
    for _ in 0..ROUNDS {
        let mut background = vec![true; data.len()];
        for _ in 0..ROUNDS {
            select_background(&data, &mut background);
        }
        for (row, bg_row) in data.chunks_mut(map.xres).zip(background.chunks(map.xres)) {
            let mut bg: Vec<f64> = row
                .iter()
                .zip(bg_row)
                .filter_map(|(v, b)| b.then_some(*v))
                .collect();
            // a row offset several times the others' spread puts the whole row outside the
            // map-wide background: take its low decile, substrate unless particles cover
            // nine tenths of the row, and select again in the next round
            let offset = median(&mut bg).unwrap_or_else(|| low_decile(row));
            row.iter_mut().for_each(|v| *v -= offset);
        }
    }
    map.with_data(data)
}

/// The value one tenth of the way up the sorted `row` (m).
fn low_decile(row: &[f64]) -> f64 {
    let mut v = row.to_vec();
    let k = v.len() / 10;
    if v.is_empty() {
        return 0.0;
    }
    *v.select_nth_unstable_by(k, f64::total_cmp).1
}

/// Keep as background the values ≤ median + 3·MAD of the current background values.
pub(crate) fn select_background(values: &[f64], background: &mut [bool]) {
    let mut current: Vec<f64> = values
        .iter()
        .zip(background.iter())
        .filter_map(|(v, b)| b.then_some(*v))
        .collect();
    let Some(m) = median(&mut current) else {
        return;
    };
    let mut dev: Vec<f64> = current.iter().map(|v| (v - m).abs()).collect();
    let mad = median(&mut dev).unwrap_or(0.0);
    for (v, b) in values.iter().zip(background.iter_mut()) {
        *b = *v <= m + MAD_FACTOR * mad;
    }
}

/// Least-squares (a, b, c) of z = a + b·x + c·y over the selected pixels (SVD solve, so a
/// degenerate selection still gives the minimum-norm answer).
fn fit_plane(z: &[f64], coords: &[(f64, f64)], selected: &[bool]) -> Vector3<f64> {
    let mut ata = Matrix3::zeros();
    let mut atb = Vector3::zeros();
    for ((&zk, &(x, y)), _) in z.iter().zip(coords).zip(selected).filter(|(_, s)| **s) {
        let row = Vector3::new(1.0, x, y);
        ata += row * row.transpose();
        atb += row * zk;
    }
    ata.svd(true, true)
        .solve(&atb, 1e-12 * ata.norm())
        .unwrap_or_else(|_| Vector3::zeros())
}

/// Median of finite values (mean of the two middle ones for an even count), reordering `v`.
pub(crate) fn median(v: &mut [f64]) -> Option<f64> {
    let n = v.len();
    if n == 0 {
        return None;
    }
    let (_, upper, _) = v.select_nth_unstable_by(n / 2, f64::total_cmp);
    let upper = *upper;
    if n % 2 == 1 {
        return Some(upper);
    }
    let lower = v[..n / 2].iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Some(0.5 * (lower + upper))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::morphology::{dilate, true_surface};
    use crate::tip::Tip;

    const NM: f64 = 1e-9;

    /// A 128 × 96 image (5 nm pixels) of three 60 nm particles dilated by a 20 nm tip.
    fn particle_image() -> HeightMap {
        let s = true_surface(
            128,
            96,
            640.0 * NM,
            480.0 * NM,
            &[
                (150.0 * NM, 200.0 * NM, 60.0 * NM),
                (420.0 * NM, 300.0 * NM, 60.0 * NM),
                (500.0 * NM, 100.0 * NM, 30.0 * NM),
            ],
            0.0,
        );
        dilate(
            &s,
            &Tip {
                radius: 20.0 * NM,
                cone_half_angle: 20f64.to_radians(),
            },
        )
    }

    fn max_abs_diff(a: &HeightMap, b: &HeightMap) -> f64 {
        a.data
            .iter()
            .zip(&b.data)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn median_of_even_and_odd() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(median(&mut []), None);
    }

    #[test]
    fn plane_is_removed_to_rounding() {
        let clean = particle_image();
        let mut tilted = clean.clone();
        for i in 0..tilted.yres {
            for j in 0..tilted.xres {
                let (x, y) = tilted.pixel_centre(i, j);
                tilted.data[i * tilted.xres + j] += 7.0 * NM + 0.03 * x - 0.02 * y;
            }
        }
        let d = max_abs_diff(&level_plane(&tilted), &clean);
        assert!(d < 1e-12, "max error {d:e} m");
    }

    #[test]
    fn row_offsets_and_a_y_tilt_are_removed_to_rounding() {
        let clean = particle_image();
        let mut shifted = clean.clone();
        for i in 0..shifted.yres {
            let off =
                3.0 * NM * ((i * 7919) % 13) as f64 / 13.0 - 0.01 * shifted.pixel_centre(i, 0).1;
            for v in &mut shifted.data[i * shifted.xres..(i + 1) * shifted.xres] {
                *v += off;
            }
        }
        let d = max_abs_diff(&level_rows(&shifted), &clean);
        assert!(d < 1e-12, "max error {d:e} m");
    }

    #[test]
    fn plane_then_rows_remove_both() {
        let clean = particle_image();
        let mut dirty = clean.clone();
        for i in 0..dirty.yres {
            let off = 2.0 * NM * ((i * 31) % 7) as f64 / 7.0;
            for j in 0..dirty.xres {
                let (x, y) = dirty.pixel_centre(i, j);
                dirty.data[i * dirty.xres + j] += off + 0.02 * x + 0.01 * y;
            }
        }
        let d = max_abs_diff(&level_rows(&level_plane(&dirty)), &clean);
        assert!(d < 1e-12, "max error {d:e} m");
    }

    #[test]
    fn a_row_offset_far_beyond_the_others_is_removed() {
        // small offsets on every row and 50 nm on two rows (one crossing a particle): those
        // rows lie wholly above the map-wide background of the first round
        let clean = particle_image();
        let mut shifted = clean.clone();
        let xres = shifted.xres;
        for i in 0..shifted.yres {
            let big = if i == 5 || i == 48 { 50.0 * NM } else { 0.0 };
            let off = big + 0.5 * NM * ((i * 7919) % 13) as f64 / 13.0;
            shifted.data[i * xres..(i + 1) * xres]
                .iter_mut()
                .for_each(|v| *v += off);
        }
        let d = max_abs_diff(&level_rows(&shifted), &clean);
        assert!(d < 1e-12, "max error {d:e} m");
        // and the plane, then the offsets, with the plane added back, leave a tilt alone
        let tilted = clean.with_data(
            (0..clean.data.len())
                .map(|k| clean.data[k] + 0.01 * clean.pixel_centre(k / xres, k % xres).0)
                .collect(),
        );
        let mut dirty = tilted.clone();
        for i in 0..dirty.yres {
            let off = if i == 20 {
                40.0 * NM
            } else {
                1.0 * NM * (i % 3) as f64
            };
            dirty.data[i * xres..(i + 1) * xres]
                .iter_mut()
                .for_each(|v| *v += off);
        }
        // up to the mean offset (1 nm), which the plane's constant takes, and the trend of
        // the offsets, which its y slope takes
        let out = remove_line_offsets(&dirty);
        let diff: Vec<f64> = out
            .data
            .iter()
            .zip(&tilted.data)
            .map(|(a, b)| a - b)
            .collect();
        let mean = diff.iter().sum::<f64>() / diff.len() as f64;
        let d = diff.iter().map(|v| (v - mean).abs()).fold(0.0, f64::max);
        assert!(d < 0.1 * NM, "max error {d:e} m");
    }
}
