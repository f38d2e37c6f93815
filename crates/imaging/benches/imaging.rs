//! A simulated 512 × 512 tapping-mode image (trace and retrace; 2.56 µm, 5 nm/px) of 25
//! particles (R = 121 nm) with the default imaging settings (4× oversampled dilation, 0.1 ms
//! feedback, 10 ms dwell, 0.3 nm noise). The one-off amplitude–distance lookup it uses
//! (default curve, periodic orbits by shooting) is benchmarked separately; the MODEL.md §9.2
//! reference (5·Q settling cycles per point) is timed once and printed (`work settled
//! lookup:`).

use criterion::{Criterion, criterion_group, criterion_main};
use nanopush_imaging::sample::{Grid, Sample, SampleParticle};
use nanopush_imaging::scan::{AmplitudeLookup, ScanRequest, scan_with};
use nanopush_imaging::tapping::{Settling, TappingParams, approach_curve};
use nanopush_scenario::ScenarioBuilder;

fn bench(c: &mut Criterion) {
    let nm = 1e-9;
    let setup = ScenarioBuilder::new().build().expect("defaults");
    let mut sample = Sample::from_setup(&setup).expect("sample");
    sample.particles = (0..25)
        .map(|m| SampleParticle {
            position: [
                (256.0 + 512.0 * (m % 5) as f64 + 7.3 * m as f64) * nm,
                (256.0 + 512.0 * (m / 5) as f64 - 5.1 * m as f64) * nm,
            ],
            radius: 121.0 * nm,
            fixed: true,
        })
        .collect();
    let request = ScanRequest {
        origin: [0.0, 0.0],
        size: [2560.0 * nm; 2],
        pixels: [512, 512],
        dwell: setup.imaging.dwell,
    };
    let start = std::time::Instant::now();
    let settled = TappingParams {
        settling: Settling::Cycles,
        ..TappingParams::model_defaults()
    };
    let reference = approach_curve(&setup, &settled).expect("curve");
    eprintln!(
        "work settled lookup: default curve settled point by point in {:.2} s, {:?}",
        start.elapsed().as_secs_f64(),
        reference.stats
    );
    let lookup = AmplitudeLookup::from_setup(&setup).expect("curve");
    let once = scan_with(&setup, &sample, &request, &lookup, 1).expect("scan");
    eprintln!(
        "work 512x512: {:?}, scan time {} s",
        once.stats, once.scan_time_s
    );
    let mut group = c.benchmark_group("imaging");
    group.sample_size(10);
    group.bench_function(
        "amplitude-distance lookup, default curve (1201 points)",
        |b| b.iter(|| AmplitudeLookup::from_setup(&setup).expect("curve")),
    );
    group.bench_function("scan 512x512, 5 nm/px, 25 particles", |b| {
        b.iter(|| scan_with(&setup, &sample, &request, &lookup, 1).expect("scan"))
    });
    // the surface and dilation part of the scan alone (the rest is the z loop)
    let grid = Grid {
        origin: [-80.0 * nm; 2],
        size: [2800.0 * nm; 2],
        pixels: [560, 560],
    };
    let tip = nanopush_image::Tip {
        radius: setup.tip.radius,
        cone_half_angle: setup.tip.cone_half_angle(),
    };
    group.bench_function("surface + dilation 560x560 (part of the scan)", |b| {
        b.iter(|| nanopush_image::dilate(&sample.true_surface(&grid), &tip))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
