use super::*;
use nanopush_scenario::ScenarioBuilder;

fn setup(sets: &[&str]) -> Setup {
    let mut b = ScenarioBuilder::new();
    for s in sets {
        b = b.set(s).expect("valid assignment");
    }
    b.build().expect("valid scenario")
}

#[test]
fn default_sample_is_the_pushed_particle_at_the_field_centre() {
    let s = setup(&[]);
    let sample = Sample::from_setup(&s).unwrap();
    assert_eq!(sample.particles.len(), 1);
    let p = sample.particles[0];
    assert_eq!(p.radius, s.particle.radius);
    assert_eq!(
        p.position,
        [0.5 * s.sample.field_size[0], 0.5 * s.sample.field_size[1]]
    );
    assert!(p.fixed);
    // true surface: 2R at the centre, R + √(R² − ρ²) off it, flat 0 outside (MODEL §9.3)
    let grid = Grid {
        origin: [p.position[0] - 500e-9, p.position[1] - 500e-9],
        size: [1e-6, 1e-6],
        pixels: [101, 101],
    };
    let map = sample.true_surface(&grid);
    let r = p.radius;
    assert!((map.get(50, 50).unwrap() - 2.0 * r).abs() < 1e-15);
    let rho = grid.centre_x(60) - p.position[0];
    let expected = r + (r * r - rho * rho).sqrt();
    assert!((map.get(50, 60).unwrap() - expected).abs() < 1e-15);
    assert_eq!(map.get(0, 0), Some(0.0));
    assert_eq!((map.xoff, map.yoff), (grid.origin[0], grid.origin[1]));
}

#[test]
fn overlapping_list_particles_are_refused_with_their_indices() {
    let mut s = setup(&[]);
    let q = s.sample.particles[0].clone();
    let mut far = q.clone();
    far.x += 2e-6;
    let mut near = q.clone();
    near.x += 1.5 * q.radius;
    s.sample.particles = vec![q, far, near];
    match Sample::from_setup(&s) {
        Err(SampleError::Overlap {
            first,
            second,
            distance,
            contact,
        }) => {
            assert_eq!((first, second), (0, 2));
            assert!((distance - 1.5 * s.sample.particles[0].radius).abs() < 1e-15);
            assert!((contact - 2.0 * s.sample.particles[0].radius).abs() < 1e-15);
        }
        other => panic!("expected an overlap error, got {other:?}"),
    }
    // touching is allowed
    s.sample.particles[2].x = s.sample.particles[0].x + 2.0 * s.sample.particles[0].radius;
    assert!(Sample::from_setup(&s).is_ok());
}

#[test]
fn random_particles_fit_the_field_without_overlap_and_repeat_from_the_seed() {
    let sets = [
        "sample.source=\"random\"",
        "sample.random_count=40",
        "sample.random_radius=100e-9",
        "sample.random_radius_spread=0.3",
        "sample.random_min_gap=20e-9",
        "sample.field_size=[4e-6, 3e-6]",
    ];
    let s = setup(&sets);
    let a = Sample::from_setup(&s).unwrap();
    assert_eq!(a.particles.len(), 40);
    for (k, p) in a.particles.iter().enumerate() {
        assert!(p.radius >= 70e-9 - 1e-18 && p.radius <= 130e-9 + 1e-18);
        assert!(p.position[0] >= p.radius && p.position[0] <= 4e-6 - p.radius);
        assert!(p.position[1] >= p.radius && p.position[1] <= 3e-6 - p.radius);
        for q in &a.particles[k + 1..] {
            let d = (p.position[0] - q.position[0]).hypot(p.position[1] - q.position[1]);
            assert!(d >= p.radius + q.radius + 20e-9 - 1e-15, "{d:e}");
        }
    }
    assert_eq!(a, Sample::from_setup(&s).unwrap());
    let mut other = s.clone();
    other.sample.seed = 2;
    assert_ne!(a.particles, Sample::from_setup(&other).unwrap().particles);
}

#[test]
fn a_crowded_field_is_an_error_not_a_hang() {
    // 100 discs of radius 100 nm cannot fit in 1 µm² (packing limit ≈ 29)
    let s = setup(&[
        "sample.source=\"random\"",
        "sample.random_count=100",
        "sample.random_radius=100e-9",
        "sample.field_size=[1e-6, 1e-6]",
    ]);
    match Sample::from_setup(&s) {
        Err(SampleError::Crowded {
            requested, placed, ..
        }) => {
            assert_eq!(requested, 100);
            assert!(placed < 30);
        }
        other => panic!("expected Crowded, got {other:?}"),
    }
}

#[test]
fn tilted_substrate_is_a_plane_and_carries_the_particles() {
    let s = setup(&["sample.tilt_x_deg=2.0", "sample.tilt_y_deg=-1.0"]);
    let sample = Sample::from_setup(&s).unwrap();
    let (x, y) = (1.7e-6, 0.4e-6);
    let expected = 2f64.to_radians().tan() * x - 1f64.to_radians().tan() * y;
    assert!((sample.substrate_height(x, y) - expected).abs() < 1e-20);
    // the particle top stands 2R above the substrate under its centre
    let p = sample.particles[0];
    let grid = Grid {
        origin: [p.position[0] - 0.5e-9, p.position[1] - 0.5e-9],
        size: [1e-9, 1e-9],
        pixels: [1, 1],
    };
    let top = sample.true_surface(&grid).data[0];
    let base = sample.substrate_height(p.position[0], p.position[1]);
    assert!((top - base - 2.0 * p.radius).abs() < 1e-15);
}

#[test]
fn roughness_has_the_requested_rms_and_gaussian_correlation() {
    let (sigma, ell) = (2e-9, 30e-9);
    let s = setup(&[
        "sample.roughness_rms=2e-9",
        "sample.roughness_correlation_length=30e-9",
        "sample.seed=11",
    ]);
    let sample = Sample::from_setup(&s).unwrap();
    // 6 µm × 6 µm at 7.5 nm: 200 ℓ across, so spatial averages converge
    let n = 800;
    let pitch = 7.5e-9;
    let grid = Grid {
        origin: [0.0, 0.0],
        size: [n as f64 * pitch, n as f64 * pitch],
        pixels: [n, n],
    };
    // the statistics are of the substrate alone: drop the default particle
    let mut flat = sample.clone();
    flat.particles.clear();
    let h = flat.true_surface(&grid).data;
    let mean = h.iter().sum::<f64>() / h.len() as f64;
    let var = h.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / h.len() as f64;
    assert!(mean.abs() < 0.1 * sigma, "mean {mean:e}");
    assert!(
        (var.sqrt() / sigma - 1.0).abs() < 0.05,
        "rms {:e}",
        var.sqrt()
    );
    // normalised autocorrelation along x at lags ℓ/2, ℓ, 2ℓ vs exp(−ρ²/ℓ²)
    for lag_px in [2usize, 4, 8] {
        let rho = lag_px as f64 * pitch;
        let mut c = 0.0;
        let mut count = 0usize;
        for i in 0..n {
            for j in 0..n - lag_px {
                c += (h[i * n + j] - mean) * (h[i * n + j + lag_px] - mean);
                count += 1;
            }
        }
        let corr = c / count as f64 / var;
        let expected = (-(rho / ell).powi(2)).exp();
        assert!(
            (corr - expected).abs() < 0.08,
            "lag {rho:e}: {corr} vs {expected}"
        );
    }
    // the grid evaluation equals the point evaluation
    let k = 123 * n + 456;
    let (x, y) = (grid.centre_x(456), grid.centre_y(123));
    assert!((h[k] - flat.substrate_height(x, y)).abs() < 1e-20);
}
