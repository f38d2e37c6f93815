//! Particle detection on a 1024 × 1024 image (5 nm/px, 5.12 µm) of 64 particles (R = 60 and
//! 121 nm) dilated by the default tip, with 0.3 nm noise and a tilted background.

use criterion::{Criterion, criterion_group, criterion_main};
use nanopush_image::{
    DetectOptions, Segmentation, Tip, detect, dilate, level_plane, level_rows, true_surface,
};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;

fn bench(c: &mut Criterion) {
    let nm = 1e-9;
    let n = 1024;
    let spheres: Vec<(f64, f64, f64)> = (0..64)
        .map(|m| {
            let x = (320.0 + 640.0 * (m % 8) as f64 + 7.3 * m as f64) * nm;
            let y = (320.0 + 640.0 * (m / 8) as f64 - 5.1 * m as f64) * nm;
            (x, y, if m % 2 == 0 { 121.0 } else { 60.0 } * nm)
        })
        .collect();
    let surface = true_surface(n, n, 5120.0 * nm, 5120.0 * nm, &spheres, 0.0);
    let tip = Tip {
        radius: 20.0 * nm,
        cone_half_angle: 20f64.to_radians(),
    };
    let mut image = dilate(&surface, &tip);
    let mut rng = Pcg64::seed_from_u64(1);
    let noise = Normal::new(0.0, 0.3 * nm).expect("sigma");
    for (k, v) in image.data.iter_mut().enumerate() {
        *v += noise.sample(&mut rng) + 1e-3 * (k % n) as f64 * 5.0 * nm;
    }
    let levelled = level_rows(&level_plane(&image));
    for seg in [
        Segmentation::Prominence,
        Segmentation::Threshold,
        Segmentation::Watershed,
    ] {
        let opts = DetectOptions {
            segmentation: seg,
            ..DetectOptions::default()
        };
        eprintln!(
            "found {} particles ({seg:?})",
            detect(&levelled, &opts).len()
        );
    }
    let mut group = c.benchmark_group("detection 1024x1024, 5 nm/px, 64 particles");
    group.sample_size(20);
    for (name, seg) in [
        ("detect prominence", Segmentation::Prominence),
        ("detect threshold", Segmentation::Threshold),
        ("detect watershed", Segmentation::Watershed),
    ] {
        let opts = DetectOptions {
            segmentation: seg,
            ..DetectOptions::default()
        };
        group.bench_function(name, |b| b.iter(|| detect(&levelled, &opts)));
    }
    group.bench_function("level plane + rows", |b| {
        b.iter(|| level_rows(&level_plane(&image)))
    });
    group.finish();
    local_scans(c);
}

/// The default particle (R = 242 nm) in the default local scan of 32 pixels × 8 lines over
/// 1.0 × 0.7 µm, 70 nm off centre, against detection in the default 50 × 50 image of 2.5 µm.
fn local_scans(c: &mut Criterion) {
    let nm = 1e-9;
    let tip = Tip {
        radius: 20.0 * nm,
        cone_half_angle: 20f64.to_radians(),
    };
    let mut rng = Pcg64::seed_from_u64(2);
    let noise = Normal::new(0.0, 0.3 * nm).expect("sigma");
    let mut frame = |nx: usize, ny: usize, w: f64, h: f64, c: (f64, f64)| {
        let surface = true_surface(nx, ny, w, h, &[(c.0, c.1, 242.0 * nm)], 0.0);
        let mut m = dilate(&surface, &tip);
        for v in m.data.iter_mut() {
            *v += noise.sample(&mut rng);
        }
        m
    };
    let lines = frame(32, 8, 1000.0 * nm, 700.0 * nm, (570.0 * nm, 330.0 * nm));
    let image = frame(50, 50, 2500.0 * nm, 2500.0 * nm, (1320.0 * nm, 1210.0 * nm));
    eprintln!(
        "local scan: {:?}",
        nanopush_image::locate_in_lines(&lines, 484.0 * nm).map(|p| (p.x / nm, p.y / nm))
    );
    let mut group = c.benchmark_group("finding the default particle");
    group.bench_function("locate_in_lines 32x8", |b| {
        b.iter(|| nanopush_image::locate_in_lines(&lines, 484.0 * nm))
    });
    group.bench_function("detect 50x50", |b| {
        b.iter(|| detect(&image, &DetectOptions::default()))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
