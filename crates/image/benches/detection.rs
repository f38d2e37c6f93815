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
}

criterion_group!(benches, bench);
criterion_main!(benches);
