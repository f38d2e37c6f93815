//! Detection on synthetic tip-dilated images with noise, against the known particles.

use rand::SeedableRng;
use rand_distr::{Distribution, Normal, Uniform};
use rand_pcg::Pcg64;

use super::*;
use crate::level::{level_plane, level_rows};
use crate::morphology::{dilate, true_surface};
use crate::score::{Score, score};

const NM: f64 = 1e-9;

fn default_tip() -> Tip {
    Tip {
        radius: 20.0 * NM,
        cone_half_angle: 20f64.to_radians(),
    }
}

/// An `n × n` image of pitch `pitch` (m) of spheres (x, y, R) dilated by `tip`: surface and
/// dilation on a grid oversampled by the smallest odd factor with a fine pitch ≤
/// min(7.5 nm, R_min/6), sampled at the pixel centres, plus white noise σ (m).
fn synthetic(
    n: usize,
    pitch: f64,
    spheres: &[(f64, f64, f64)],
    tip: &Tip,
    sigma: f64,
    seed: u64,
) -> HeightMap {
    let r_min = spheres.iter().map(|s| s.2).fold(f64::INFINITY, f64::min);
    let fine = (7.5 * NM).min(r_min / 6.0);
    let mut k = (pitch / fine).ceil() as usize;
    if k.is_multiple_of(2) {
        k += 1;
    }
    let size = n as f64 * pitch;
    let surface = true_surface(n * k, n * k, size, size, spheres, 0.0);
    let mut image = dilate(&surface, tip)
        .sample_centres(k)
        .expect("n·k is a multiple of k");
    if sigma > 0.0 {
        let mut rng = Pcg64::seed_from_u64(seed);
        let noise = Normal::new(0.0, sigma).expect("σ > 0");
        image
            .data
            .iter_mut()
            .for_each(|v| *v += noise.sample(&mut rng));
    }
    image
}

/// Particles of radii {1.5, 2, 3, 4}·Δ (diameters 3 to 8 pixels) on a 3 × 3 grid 16 pixels
/// apart, each centre shifted by a random sub-pixel offset.
fn small_particles(pitch: f64, seed: u64) -> Vec<(f64, f64, f64)> {
    let mut rng = Pcg64::seed_from_u64(seed);
    let shift = Uniform::new(-0.5, 0.5).expect("range");
    let radii = [1.5, 2.0, 3.0, 4.0];
    (0..9)
        .map(|m| {
            let (gi, gj) = ((m / 3) as f64, (m % 3) as f64);
            let x = (8.0 + 16.0 * gj + shift.sample(&mut rng)) * pitch;
            let y = (8.0 + 16.0 * gi + shift.sample(&mut rng)) * pitch;
            (x, y, radii[m % 4] * pitch)
        })
        .collect()
}

/// Detect on a levelled image and score against the truth (gate R_true of the smallest).
fn run(image: &HeightMap, truth: &[(f64, f64, f64)], options: &DetectOptions) -> Score {
    let levelled = level_rows(&level_plane(image));
    let found = detect(&levelled, options);
    let gate = truth.iter().map(|t| t.2).fold(f64::INFINITY, f64::min);
    score(&found, truth, gate)
}

#[test]
fn finds_every_particle_three_pixels_across_at_all_pitches() {
    // MODEL.md §10 acceptance, tightened: recall 1, no false detections, centre RMS ≤ 0.2 px,
    // every radius within 3 % (σ = 0.3 nm, r = 20 nm, α = 20°)
    for (seed, pitch_nm) in [5.0, 10.0, 25.0, 50.0].into_iter().enumerate() {
        let pitch = pitch_nm * NM;
        let truth = small_particles(pitch, seed as u64);
        let image = synthetic(
            48,
            pitch,
            &truth,
            &default_tip(),
            0.3 * NM,
            100 + seed as u64,
        );
        for centre in [CentreMethod::CapFit, CentreMethod::Centroid] {
            let options = DetectOptions {
                centre,
                ..DetectOptions::default()
            };
            let s = run(&image, &truth, &options);
            eprintln!(
                "{pitch_nm} nm/px {centre:?}: recall {} precision {} centre RMS {:.3} px \
                 radius max {:.2} % mean {:.3} nm",
                s.recall,
                s.precision,
                s.rms_centre_error / pitch,
                100.0 * s.max_relative_radius_error,
                s.mean_radius_error / NM
            );
            assert_eq!((s.misses, s.false_detections), (0, 0), "{pitch_nm} nm/px");
            if centre == CentreMethod::CapFit {
                assert!(s.rms_centre_error <= 0.2 * pitch, "{pitch_nm} nm/px");
                assert!(s.max_relative_radius_error <= 0.03, "{pitch_nm} nm/px");
            }
        }
    }
}

#[test]
fn default_particles_at_all_pitches() {
    // four R = 121 nm particles (the seed's 242 nm spheres), 600 nm apart
    for (seed, pitch_nm) in [5.0, 10.0, 25.0, 50.0].into_iter().enumerate() {
        let pitch = pitch_nm * NM;
        let n = (1200.0 / pitch_nm) as usize;
        let mut rng = Pcg64::seed_from_u64(seed as u64);
        let shift = Uniform::new(-0.5, 0.5).expect("range");
        let truth: Vec<(f64, f64, f64)> = (0..4)
            .map(|m| {
                let x = 300.0 * NM + 600.0 * NM * (m % 2) as f64 + shift.sample(&mut rng) * pitch;
                let y = 300.0 * NM + 600.0 * NM * (m / 2) as f64 + shift.sample(&mut rng) * pitch;
                (x, y, 121.0 * NM)
            })
            .collect();
        let image = synthetic(
            n,
            pitch,
            &truth,
            &default_tip(),
            0.3 * NM,
            200 + seed as u64,
        );
        let s = run(&image, &truth, &DetectOptions::default());
        eprintln!(
            "R = 121 nm, {pitch_nm} nm/px: centre RMS {:.3} px, radius max {:.2} %",
            s.rms_centre_error / pitch,
            100.0 * s.max_relative_radius_error
        );
        assert_eq!((s.misses, s.false_detections), (0, 0));
        assert!(s.rms_centre_error <= 0.2 * pitch);
        assert!(s.max_relative_radius_error <= 0.03);
    }
}

#[test]
fn watershed_splits_a_touching_pair() {
    let pitch = 10.0 * NM;
    let truth = [
        (377.0 * NM, 403.0 * NM, 121.0 * NM),
        (619.0 * NM, 403.0 * NM, 121.0 * NM),
    ];
    let image = synthetic(100, pitch, &truth, &default_tip(), 0.3 * NM, 7);
    let threshold = DetectOptions {
        segmentation: Segmentation::Threshold,
        ..DetectOptions::default()
    };
    assert_eq!(
        run(&image, &truth, &threshold).recall,
        0.5,
        "one merged grain matches at most one particle"
    );
    for segmentation in [Segmentation::Watershed, Segmentation::Prominence] {
        let options = DetectOptions {
            segmentation,
            ..DetectOptions::default()
        };
        let found = detect(&level_rows(&level_plane(&image)), &options);
        assert_eq!(found.len(), 2, "{segmentation:?}");
        let s = score(&found, &truth, 121.0 * NM);
        assert_eq!((s.misses, s.false_detections), (0, 0));
        assert!(
            s.rms_centre_error <= 0.3 * pitch,
            "{segmentation:?}: {:e}",
            s.rms_centre_error
        );
        assert!(s.max_relative_radius_error <= 0.03, "{segmentation:?}");
    }
}

#[test]
fn erosion_corrects_the_lateral_diameter_of_a_spherical_tip() {
    // α = 0 (sphere on a cylinder): the image at half height is 2·√(R² + 2Rr) = 278.8 nm
    // wide for R = 121 nm, r = 20 nm; the eroded image recovers the equator, 2R = 242 nm
    let (big_r, r, pitch) = (121.0 * NM, 20.0 * NM, 5.0 * NM);
    let tip = Tip {
        radius: r,
        cone_half_angle: 0.0,
    };
    let truth = [(251.0 * NM, 248.0 * NM, big_r)];
    let image = synthetic(100, pitch, &truth, &tip, 0.0, 0);
    let options = DetectOptions {
        tip: Some(tip),
        ..DetectOptions::default()
    };
    let found = detect(&image, &options);
    assert_eq!(found.len(), 1);
    let p = found[0];
    let apparent = 2.0 * (big_r * big_r + 2.0 * big_r * r).sqrt();
    assert!(
        (p.apparent_diameter - apparent).abs() < 0.01 * apparent,
        "{:e}",
        p.apparent_diameter
    );
    let corrected = p.corrected_diameter.expect("tip given");
    assert!(
        (corrected - 2.0 * big_r).abs() < 0.01 * 2.0 * big_r,
        "{corrected:e}"
    );
    // a 20° cone hides the equator: the reconstruction there is the cone flank tangent to the
    // sphere, 2R/cosα wide; the image adds the apex rounding, 2(R + r(1 − sinα))/cosα
    let cone = synthetic(100, pitch, &truth, &default_tip(), 0.0, 0);
    let p = detect(
        &cone,
        &DetectOptions {
            tip: Some(default_tip()),
            ..DetectOptions::default()
        },
    )[0];
    let (sin_a, cos_a) = 20f64.to_radians().sin_cos();
    let image_width = 2.0 * (big_r + r * (1.0 - sin_a)) / cos_a;
    assert!(
        (p.apparent_diameter - image_width).abs() < 0.01 * image_width,
        "{p:?}"
    );
    let shadow = 2.0 * big_r / cos_a;
    let corrected = p.corrected_diameter.unwrap_or(0.0);
    assert!((corrected - shadow).abs() < 0.01 * shadow, "{corrected:e}");
}

#[test]
fn noise_grains_are_dropped_and_border_grains_flagged() {
    // at 5 nm/px a particle of R = 20 nm sets h_th = 10 nm; a one-pixel spike of 12 nm is a
    // grain of 1 px < π·R_min²/4 = 78.5 px whose height spans < 2.5 px: dropped. A particle
    // cut by the left edge is kept and flagged.
    let pitch = 5.0 * NM;
    let truth = [
        (250.0 * NM, 250.0 * NM, 20.0 * NM),
        (5.0 * NM, 100.0 * NM, 20.0 * NM),
    ];
    let mut image = synthetic(100, pitch, &truth, &default_tip(), 0.0, 0);
    image.data[70 * 100 + 80] = 12.0 * NM;
    let found = detect(&image, &DetectOptions::default());
    assert_eq!(found.len(), 2);
    assert!(found.iter().any(|p| p.touches_border && p.x < 30.0 * NM));
    assert!(
        found
            .iter()
            .any(|p| !p.touches_border && (p.x - 250.0 * NM).abs() < pitch)
    );
}
