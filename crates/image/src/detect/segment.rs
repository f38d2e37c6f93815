//! Segmentation of a thresholded height map into grains (MODEL.md §10.2).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use rayon::prelude::*;

/// Calls `f` on each of the up to eight neighbours of pixel `k` in a `xres × yres` grid, in
/// raster order, until `f` returns false; returns whether it never did.
#[inline]
pub(crate) fn all_neighbours(
    k: usize,
    xres: usize,
    yres: usize,
    mut f: impl FnMut(usize) -> bool,
) -> bool {
    let (i, j) = (k / xres, k % xres);
    let (j0, j1) = (j.saturating_sub(1), (j + 2).min(xres));
    for ii in i.saturating_sub(1)..(i + 2).min(yres) {
        for n in ii * xres + j0..ii * xres + j1 {
            if n != k && !f(n) {
                return false;
            }
        }
    }
    true
}

/// A grain: the indices of its pixels, ascending.
pub(crate) type Grain = Vec<usize>;

/// 8-connected components of `mask`, in raster order of their first pixel.
///
/// Row runs of mask pixels are joined (union–find) with the runs of the row above that they
/// touch, including diagonally; each component's root is its first run, so reading the runs
/// in raster order numbers the components and lists their pixels in ascending order.
pub(crate) fn components(mask: &[bool], xres: usize, yres: usize) -> Vec<Grain> {
    // runs (first pixel, one past the last pixel) in raster order, and their union–find
    // parents (a parent always precedes its child)
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut parent: Vec<usize> = Vec::new();
    let root = |parent: &mut [usize], mut r: usize| {
        while parent[r] != r {
            parent[r] = parent[parent[r]];
            r = parent[r];
        }
        r
    };
    let mut above = 0..0;
    for (i, row) in mask.chunks_exact(xres).enumerate().take(yres) {
        let current = runs.len();
        let mut p = above.start;
        let mut j = 0;
        while j < xres {
            if !row[j] {
                j += 1;
                continue;
            }
            let s = j;
            while j < xres && row[j] {
                j += 1;
            }
            let r = runs.len();
            runs.push((i * xres + s, i * xres + j));
            parent.push(r);
            // a run of the row above over columns [a, b) touches [s, j) when a ≤ j and b ≥ s
            while p < above.end && runs[p].1 - (i - 1) * xres < s {
                p += 1;
            }
            let mut q = p;
            while q < above.end && runs[q].0 - (i - 1) * xres <= j {
                let (a, b) = (root(&mut parent, q), root(&mut parent, r));
                parent[a.max(b)] = a.min(b);
                q += 1;
            }
        }
        above = current..runs.len();
    }
    let mut grain_of_run = vec![usize::MAX; runs.len()];
    let mut grains: Vec<Grain> = Vec::new();
    for (r, &(first, end)) in runs.iter().enumerate() {
        let g = if parent[r] == r {
            grains.push(Vec::new());
            grains.len() - 1
        } else {
            grain_of_run[root(&mut parent, r)]
        };
        grain_of_run[r] = g;
        grains[g].extend(first..end);
    }
    grains
}

/// A pixel in the flooding queue, ordered by height (highest first), then by index (lowest
/// first).
struct Queued {
    h: f64,
    k: usize,
}

impl PartialEq for Queued {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Queued {}
impl PartialOrd for Queued {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Queued {
    fn cmp(&self, other: &Self) -> Ordering {
        self.h.total_cmp(&other.h).then(other.k.cmp(&self.k))
    }
}

/// Marker-controlled watershed of −h inside `mask` (MODEL.md §10.2).
///
/// Markers are the local maxima of h (≥ their 8 neighbours in the mask), kept greedily from
/// the highest down (ties in raster order) when no kept marker of the same connected
/// component lies within `min_separation` (m); pixel pitch `dx` × `dy` (m). The basins are
/// flooded from the markers in order of decreasing h (ties: lower pixel index first): each
/// mask pixel joins the basin of the flooded pixel that first reaches it. Returns the basins,
/// each a [`Grain`], in no particular order.
///
/// The connected components are independent, so they are split in parallel, each on its own
/// bounding box. A component holds at least one marker (its highest pixel); a component with
/// a single marker is its basin whole and is not flooded.
pub(crate) fn watershed(
    h: &[f64],
    mask: &[bool],
    xres: usize,
    yres: usize,
    pitch: (f64, f64),
    min_separation: f64,
) -> Vec<Grain> {
    components(mask, xres, yres)
        .into_par_iter()
        .flat_map_iter(|c| split(h, mask, c, (xres, yres), pitch, min_separation))
        .collect()
}

/// Distance, m, between the centres of pixels `a` and `b` of a grid `xres` wide with pitch
/// `dx` × `dy` (m).
fn pixel_distance(a: usize, b: usize, xres: usize, (dx, dy): (f64, f64)) -> f64 {
    let di = (a / xres) as f64 - (b / xres) as f64;
    let dj = (a % xres) as f64 - (b % xres) as f64;
    (di * dy).hypot(dj * dx)
}

/// The watershed basins of one connected component of the mask (see [`watershed`]).
fn split(
    h: &[f64],
    mask: &[bool],
    component: Grain,
    (xres, yres): (usize, usize),
    (dx, dy): (f64, f64),
    min_separation: f64,
) -> Vec<Grain> {
    let mut candidates: Vec<usize> = component
        .iter()
        .copied()
        .filter(|&k| all_neighbours(k, xres, yres, |n| !mask[n] || h[n] <= h[k]))
        .collect();
    candidates.sort_by(|&a, &b| h[b].total_cmp(&h[a]));
    let distance = |a, b| pixel_distance(a, b, xres, (dx, dy));
    let mut markers: Vec<usize> = Vec::new();
    for c in candidates {
        if markers.iter().all(|&m| distance(m, c) >= min_separation) {
            markers.push(c);
        }
    }
    if markers.len() < 2 {
        return vec![component];
    }
    // basin labels (1.. = marker index + 1) on the component's bounding box; every mask
    // neighbour of a component pixel is in the component, hence in the box
    let (mut i0, mut i1, mut j0, mut j1) = (usize::MAX, 0, usize::MAX, 0);
    for &k in &component {
        let (i, j) = (k / xres, k % xres);
        (i0, i1, j0, j1) = (i0.min(i), i1.max(i), j0.min(j), j1.max(j));
    }
    let width = j1 - j0 + 1;
    let local = |k: usize| (k / xres - i0) * width + k % xres - j0;
    let mut labels = vec![0usize; (i1 - i0 + 1) * width];
    let mut heap = BinaryHeap::new();
    for (n, &m) in markers.iter().enumerate() {
        labels[local(m)] = n + 1;
        heap.push(Queued { h: h[m], k: m });
    }
    while let Some(Queued { k, .. }) = heap.pop() {
        let label = labels[local(k)];
        all_neighbours(k, xres, yres, |n| {
            if mask[n] && labels[local(n)] == 0 {
                labels[local(n)] = label;
                heap.push(Queued { h: h[n], k: n });
            }
            true
        });
    }
    let mut basins = vec![Vec::new(); markers.len()];
    for k in component {
        basins[labels[local(k)] - 1].push(k);
    }
    basins
}

/// Grains of `mask` split at their saddles by prominence (MODEL.md §10.2): the 0-dimensional
/// persistence of the superlevel sets of `h` (m), with the pixels of `mask` in an
/// `xres × yres` map.
///
/// The mask pixels are taken in order of decreasing h (ties: lower index first). A pixel
/// without a visited neighbour starts a component whose peak is its height; a pixel that
/// joins several components merges into the one with the highest peak every other whose
/// peak rises less than `min_prominence` (m) above the pixel, and keeps apart those that rise
/// at least that much: they are separate particles, met at their saddle. Each pixel then joins
/// the component of its highest visited neighbour (steepest ascent, as a watershed floods).
/// Returns the components, each a [`Grain`], in raster order of their first pixel.
pub(crate) fn prominence(
    h: &[f64],
    mask: &[bool],
    xres: usize,
    yres: usize,
    min_prominence: f64,
) -> Vec<Grain> {
    const NONE: usize = usize::MAX;
    let mut order: Vec<usize> = (0..h.len()).filter(|&k| mask[k]).collect();
    order.sort_by(|&a, &b| h[b].total_cmp(&h[a]).then(a.cmp(&b)));
    let mut label = vec![NONE; h.len()];
    // union–find over components: parent and peak height of each
    let mut parent: Vec<usize> = Vec::new();
    let mut peak: Vec<f64> = Vec::new();
    fn find(parent: &mut [usize], mut c: usize) -> usize {
        while parent[c] != c {
            parent[c] = parent[parent[c]];
            c = parent[c];
        }
        c
    }
    let mut roots: Vec<usize> = Vec::with_capacity(8);
    for k in order {
        roots.clear();
        let mut steepest = NONE;
        all_neighbours(k, xres, yres, |n| {
            if label[n] != NONE {
                let r = find(&mut parent, label[n]);
                if !roots.contains(&r) {
                    roots.push(r);
                }
                if steepest == NONE || h[n] > h[steepest] {
                    steepest = n;
                }
            }
            true
        });
        if roots.is_empty() {
            label[k] = parent.len();
            parent.push(parent.len());
            peak.push(h[k]);
            continue;
        }
        let elder = roots
            .iter()
            .copied()
            .max_by(|&a, &b| peak[a].total_cmp(&peak[b]).then(b.cmp(&a)))
            .expect("a root");
        for &r in &roots {
            if r != elder && peak[r] - h[k] < min_prominence {
                parent[r] = elder;
            }
        }
        label[k] = find(&mut parent, label[steepest]);
    }
    let mut grain_of = vec![NONE; parent.len()];
    let mut grains: Vec<Grain> = Vec::new();
    for (k, &l) in label.iter().enumerate() {
        if l == NONE {
            continue;
        }
        let r = find(&mut parent, l);
        if grain_of[r] == NONE {
            grain_of[r] = grains.len();
            grains.push(Vec::new());
        }
        grains[grain_of[r]].push(k);
    }
    grains
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg64;

    /// The neighbours of pixel `k`, in raster order.
    fn neighbours(k: usize, xres: usize, yres: usize) -> Vec<usize> {
        let mut all = Vec::new();
        all_neighbours(k, xres, yres, |n| {
            all.push(n);
            true
        });
        all
    }

    /// Connected components by depth-first flood fill over the 8 neighbours, each listed
    /// ascending, in order of their first pixel.
    fn reference_components(mask: &[bool], xres: usize, yres: usize) -> Vec<Grain> {
        let mut seen = vec![false; mask.len()];
        let mut grains = Vec::new();
        for start in 0..mask.len() {
            if !mask[start] || seen[start] {
                continue;
            }
            seen[start] = true;
            let (mut stack, mut grain) = (vec![start], Vec::new());
            while let Some(k) = stack.pop() {
                grain.push(k);
                for n in neighbours(k, xres, yres) {
                    if mask[n] && !seen[n] {
                        seen[n] = true;
                        stack.push(n);
                    }
                }
            }
            grain.sort_unstable();
            grains.push(grain);
        }
        grains
    }

    #[test]
    fn components_match_a_flood_fill_on_random_masks() {
        // from sparse specks to nearly full masks, with U and spiral shapes joined late
        let mut rng = Pcg64::seed_from_u64(3);
        for case in 0..400 {
            let (xres, yres) = (rng.random_range(1..40), rng.random_range(1..30));
            let density = rng.random_range(0.05..0.95);
            let mask: Vec<bool> = (0..xres * yres).map(|_| rng.random_bool(density)).collect();
            assert_eq!(
                components(&mask, xres, yres),
                reference_components(&mask, xres, yres),
                "case {case}: {xres} × {yres}, density {density}"
            );
        }
        // a U joined only at its bottom, and a comb whose teeth meet diagonally
        #[rustfmt::skip]
        let u = [
            true, false, true,
            true, false, true,
            true, true, true,
        ];
        assert_eq!(components(&u, 3, 3), [vec![0, 2, 3, 5, 6, 7, 8]]);
        #[rustfmt::skip]
        let comb = [
            true, false, true, false, true,
            false, true, false, true, false,
        ];
        assert_eq!(components(&comb, 5, 2), [vec![0, 2, 4, 6, 8]]);
    }

    #[test]
    fn diagonal_pixels_are_connected() {
        #[rustfmt::skip]
        let mask = [
            true, false, false,
            false, true, false,
            false, false, true,
        ];
        assert_eq!(components(&mask, 3, 3), [vec![0, 4, 8]]);
        let mut split = mask;
        split[4] = false;
        assert_eq!(components(&split, 3, 3), [vec![0], vec![8]]);
    }

    #[test]
    fn neighbours_at_corners_edges_and_inside() {
        // 4 × 3 grid: a corner has 3 neighbours, an edge pixel 5, an inner one 8
        let of = |k| neighbours(k, 4, 3);
        assert_eq!(of(0), [1, 4, 5]);
        assert_eq!(of(11), [6, 7, 10]);
        assert_eq!(of(4), [0, 1, 5, 8, 9]);
        assert_eq!(of(5), [0, 1, 2, 4, 6, 8, 9, 10]);
        // a single row and a single pixel
        assert_eq!(neighbours(2, 5, 1), [1, 3]);
        assert!(neighbours(0, 1, 1).is_empty());
        // stops at the first refusal
        let mut seen = Vec::new();
        assert!(!all_neighbours(5, 4, 3, |n| {
            seen.push(n);
            n != 2
        }));
        assert_eq!(seen, [0, 1, 2]);
    }

    #[test]
    fn two_peaks_are_two_basins() {
        // a 1-D double hump on a 7 × 1 grid, peaks 4 pixels apart
        let h = [1.0, 3.0, 2.0, 1.5, 2.0, 4.0, 1.0];
        let mask = [true; 7];
        // the saddle pixel 3 (1.5) is reached from pixels 2 and 4 (both 2.0): the tie is
        // flooded lower index first, so pixel 2 reaches it first and it joins the left basin
        let basins = sorted(watershed(&h, &mask, 7, 1, (1.0, 1.0), 2.0));
        assert_eq!(basins, [vec![0, 1, 2, 3], vec![4, 5, 6]]);
        // peaks closer than the separation merge
        assert_eq!(
            watershed(&h, &mask, 7, 1, (1.0, 1.0), 5.0),
            [vec![0, 1, 2, 3, 4, 5, 6]]
        );
    }

    #[test]
    fn prominence_splits_at_deep_saddles_only() {
        // peaks 3.0 and 4.0 with a saddle of 1.5: the lower peak rises 1.5 above it
        let h = [1.0, 3.0, 2.0, 1.5, 2.0, 4.0, 1.0];
        let mask = [true; 7];
        assert_eq!(
            prominence(&h, &mask, 7, 1, 1.0),
            [vec![0, 1, 2, 3], vec![4, 5, 6]]
        );
        assert_eq!(
            prominence(&h, &mask, 7, 1, 1.6),
            [vec![0, 1, 2, 3, 4, 5, 6]]
        );
        // a shallow bump on a flank (prominence 0.2) is absorbed; outside the mask nothing
        let h = [0.0, 5.0, 4.0, 4.2, 3.0, 0.0];
        let mask = [false, true, true, true, true, false];
        assert_eq!(prominence(&h, &mask, 6, 1, 0.5), [vec![1, 2, 3, 4]]);
        assert_eq!(prominence(&h, &mask, 6, 1, 0.1), [vec![1, 2], vec![3, 4]]);
    }

    /// Persistence by brute force: a local maximum (≥ its mask neighbours, ties broken by the
    /// lower index) is a separate grain when every path in the mask to a higher-ranked pixel
    /// dips at least `min_prominence` below it. Returns the kept maxima, ascending.
    fn reference_peaks(
        h: &[f64],
        mask: &[bool],
        xres: usize,
        yres: usize,
        min_prominence: f64,
    ) -> Vec<usize> {
        let higher = |a: usize, b: usize| h[a] > h[b] || (h[a] == h[b] && a < b);
        let mut kept = Vec::new();
        for m in (0..h.len()).filter(|&k| mask[k]) {
            // flood from m through the pixels above h[m] − min_prominence (strictly above
            // the saddle level that would absorb m)
            let level = h[m] - min_prominence;
            let mut seen = vec![false; h.len()];
            let mut stack = vec![m];
            seen[m] = true;
            let mut absorbed = false;
            while let Some(k) = stack.pop() {
                if higher(k, m) {
                    absorbed = true;
                    break;
                }
                for n in neighbours(k, xres, yres) {
                    if mask[n] && !seen[n] && h[n] > level {
                        seen[n] = true;
                        stack.push(n);
                    }
                }
            }
            if !absorbed {
                kept.push(m);
            }
        }
        kept
    }

    #[test]
    fn prominence_keeps_the_peaks_of_brute_force_persistence() {
        let mut rng = Pcg64::seed_from_u64(5);
        for case in 0..300 {
            let (h, mask, xres, yres) = random_relief(&mut rng, 0.0);
            let min_prominence = rng.random_range(0.0..0.8);
            let grains = prominence(&h, &mask, xres, yres, min_prominence);
            // each grain's highest pixel, ascending, against the reference maxima
            let mut peaks: Vec<usize> = grains
                .iter()
                .map(|g| {
                    *g.iter()
                        .max_by(|&&a, &&b| h[a].total_cmp(&h[b]).then(b.cmp(&a)))
                        .expect("non-empty")
                })
                .collect();
            peaks.sort_unstable();
            assert_eq!(
                peaks,
                reference_peaks(&h, &mask, xres, yres, min_prominence),
                "case {case}: {xres} × {yres}, prominence {min_prominence}"
            );
            // the grains partition the mask
            let mut all: Vec<usize> = grains.concat();
            all.sort_unstable();
            let masked: Vec<usize> = (0..h.len()).filter(|&k| mask[k]).collect();
            assert_eq!(all, masked, "case {case}");
        }
    }

    /// The flooding as first written: every mask pixel is queued once per flooded
    /// neighbour that reaches it and labelled when first taken from the queue, all
    /// components together, from markers chosen over the whole map. Queue order: height
    /// (highest first), pixel index (lowest first), then push order (earliest first), which
    /// fixes the one choice a binary heap leaves open (equal keys of a pixel reached from two
    /// basins).
    fn reference_watershed(
        h: &[f64],
        mask: &[bool],
        xres: usize,
        yres: usize,
        (dx, dy): (f64, f64),
        min_separation: f64,
    ) -> Vec<Grain> {
        let mut component = vec![0; h.len()];
        for (c, grain) in components(mask, xres, yres).iter().enumerate() {
            grain.iter().for_each(|&k| component[k] = c);
        }
        let mut candidates: Vec<usize> = (0..h.len())
            .filter(|&k| {
                mask[k]
                    && neighbours(k, xres, yres)
                        .iter()
                        .all(|&n| !mask[n] || h[n] <= h[k])
            })
            .collect();
        candidates.sort_by(|&a, &b| h[b].total_cmp(&h[a]));
        let distance = |a, b| pixel_distance(a, b, xres, (dx, dy));
        let mut markers: Vec<usize> = Vec::new();
        for c in candidates {
            if markers
                .iter()
                .all(|&m| component[m] != component[c] || distance(m, c) >= min_separation)
            {
                markers.push(c);
            }
        }
        // (height, reversed index, reversed push number, label): a max-heap pops the highest
        // pixel, then the lowest index, then the earliest push
        type Entry = (Queued, std::cmp::Reverse<usize>, usize);
        let mut heap: BinaryHeap<Entry> = BinaryHeap::new();
        let mut pushes = 0;
        let mut push = |heap: &mut BinaryHeap<Entry>, k: usize, label: usize| {
            heap.push((Queued { h: h[k], k }, std::cmp::Reverse(pushes), label));
            pushes += 1;
        };
        for (n, &m) in markers.iter().enumerate() {
            push(&mut heap, m, n + 1);
        }
        let mut labels = vec![0; h.len()];
        while let Some((Queued { k, .. }, _, label)) = heap.pop() {
            if labels[k] != 0 {
                continue;
            }
            labels[k] = label;
            for n in neighbours(k, xres, yres) {
                if mask[n] && labels[n] == 0 {
                    push(&mut heap, n, label);
                }
            }
        }
        let mut basins = vec![Vec::new(); markers.len()];
        for (k, &l) in labels.iter().enumerate().filter(|(_, l)| **l > 0) {
            basins[l - 1].push(k);
        }
        sorted(basins)
    }

    /// Grains in the order of their first pixel.
    fn sorted(mut grains: Vec<Grain>) -> Vec<Grain> {
        grains.sort_by_key(|g| g.first().copied());
        grains
    }

    /// A random `xres × yres` relief of Gaussian bumps with noise, rounded to `step` when
    /// `step > 0` (to force ties), and its mask h > `threshold`.
    fn random_relief(rng: &mut Pcg64, step: f64) -> (Vec<f64>, Vec<bool>, usize, usize) {
        let (xres, yres) = (rng.random_range(1..48), rng.random_range(1..40));
        let bumps: Vec<(f64, f64, f64, f64)> = (0..rng.random_range(1..10))
            .map(|_| {
                (
                    rng.random_range(0.0..xres as f64),
                    rng.random_range(0.0..yres as f64),
                    rng.random_range(1.0..6.0),
                    rng.random_range(0.5..2.0),
                )
            })
            .collect();
        let noise = rng.random_range(0.0..0.2);
        let h: Vec<f64> = (0..xres * yres)
            .map(|k| {
                let (y, x) = ((k / xres) as f64, (k % xres) as f64);
                let v: f64 = bumps
                    .iter()
                    .map(|&(bx, by, w, a)| {
                        a * (-((x - bx).powi(2) + (y - by).powi(2)) / (w * w)).exp()
                    })
                    .sum::<f64>()
                    + noise * rng.random_range(-1.0..1.0);
                if step > 0.0 {
                    (v / step).round() * step
                } else {
                    v
                }
            })
            .collect();
        let threshold = rng.random_range(-0.1..0.6);
        let mask = h.iter().map(|&v| v > threshold).collect();
        (h, mask, xres, yres)
    }

    #[test]
    fn watershed_matches_the_reference_flooding_on_random_reliefs() {
        // continuous heights, and heights rounded to a coarse step (plateaus and ties
        // everywhere), anisotropic pitches, separations from none to larger than the map
        let mut rng = Pcg64::seed_from_u64(4);
        let mut split = 0;
        for case in 0..600 {
            let step = if case % 2 == 0 { 0.0 } else { 0.25 };
            let (h, mask, xres, yres) = random_relief(&mut rng, step);
            let pitch = (rng.random_range(0.5..2.0), rng.random_range(0.5..2.0));
            let separation = rng.random_range(0.0..12.0);
            let fast = sorted(watershed(&h, &mask, xres, yres, pitch, separation));
            let reference = reference_watershed(&h, &mask, xres, yres, pitch, separation);
            assert_eq!(fast, reference, "case {case}: {xres} × {yres}, step {step}");
            split += usize::from(fast.len() > components(&mask, xres, yres).len());
        }
        // the cases must exercise the flooding, not only whole components
        assert!(split > 100, "{split} of 600 cases split a component");
    }
}
