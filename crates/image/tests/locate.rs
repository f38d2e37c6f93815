//! `locate_in_lines` on local scans written here from the closed form of a sphere imaged
//! through a spherical tip apex (MODEL.md §9.3: the dilation of a sphere of radius R by a
//! sphere of radius r is a sphere of radius R + r, apex at 2R), on a tilted substrate with
//! Gaussian height noise, sampled at Gwyddion's pixel centres: not by nanopush's own
//! morphology or imaging. The thresholds were set on seed 1; the assertions run on seed 2.

use nanopush_image::{HeightMap, Undecided, locate_in_lines};
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;

const NM: f64 = 1e-9;
/// The default particle and tip (scenarios/default.toml).
const R: f64 = 242.0 * NM;
const TIP: f64 = 20.0 * NM;

/// The default local scan: 32 pixels × 8 lines over 1.0 µm × 0.7 µm.
fn strip() -> HeightMap {
    let mut m = HeightMap::filled(32, 8, 1.0e-6, 0.7e-6, 0.0);
    m.xoff = -0.5e-6;
    m.yoff = -0.35e-6;
    m
}

/// Apparent height at (x, y) over the substrate plane z = plane(x, y) of spheres (centre x,
/// y, radius) resting on it, through the spherical apex: the highest of the plane and, per
/// sphere, plane(x_c, y_c) + R − r + √((R + r)² − d²). A sphere on a tilted substrate is not
/// sheared by the tilt (to O(tilt²): its centre is R/cos θ above the plane), so neither is
/// its image.
fn surface(spheres: &[[f64; 3]], plane: impl Fn(f64, f64) -> f64, x: f64, y: f64) -> f64 {
    spheres
        .iter()
        .map(|&[cx, cy, radius]| {
            let d2 = (x - cx).powi(2) + (y - cy).powi(2);
            let rho = radius + TIP;
            if d2 < rho * rho {
                plane(cx, cy) + radius - TIP + (rho * rho - d2).sqrt()
            } else {
                f64::NEG_INFINITY
            }
        })
        .fold(plane(x, y), f64::max)
}

/// The strip over `spheres` on the substrate plane z = 3 µm + bx·x + by·y with noise σ, m.
fn image(spheres: &[[f64; 3]], tilt: [f64; 2], sigma: f64, rng: &mut Pcg64) -> HeightMap {
    let mut m = strip();
    let noise = Normal::new(0.0, sigma).expect("sigma >= 0");
    let plane = |x: f64, y: f64| 3e-6 + tilt[0] * x + tilt[1] * y;
    for i in 0..m.yres {
        for j in 0..m.xres {
            let (x, y) = m.pixel_centre(i, j);
            m.data[i * m.xres + j] = surface(spheres, plane, x, y) + noise.sample(&mut *rng);
        }
    }
    m
}

#[test]
fn a_particle_inside_the_window_is_located_to_a_nanometre() {
    let mut rng = Pcg64::seed_from_u64(2);
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        let c = [
            rng.random_range(-200.0..200.0) * NM,
            rng.random_range(-200.0..200.0) * NM,
        ];
        let tilt = [rng.random_range(-0.02..0.02), rng.random_range(-0.02..0.02)];
        let m = image(&[[c[0], c[1], R]], tilt, 0.3 * NM, &mut rng);
        let p = locate_in_lines(&m, 2.0 * R).unwrap_or_else(|e| panic!("at {c:?}: {e}"));
        let err = (p.x - c[0]).hypot(p.y - c[1]);
        worst = worst.max(err);
        assert!(
            (p.height - 2.0 * R).abs() < 2.0 * NM,
            "apex {} nm",
            p.height / NM
        );
        assert!(p.cap_lines >= 3);
    }
    eprintln!("worst centre error of 200: {:.2} nm", worst / NM);
    assert!(worst < 1.0 * NM, "worst centre error {:.2} nm", worst / NM);
}

#[test]
fn without_noise_the_centre_is_exact() {
    let mut rng = Pcg64::seed_from_u64(2);
    for c in [
        [0.0, 0.0],
        [137.0 * NM, -91.0 * NM],
        [-180.0 * NM, 205.0 * NM],
    ] {
        let m = image(&[[c[0], c[1], R]], [0.01, -0.005], 0.0, &mut rng);
        let p = locate_in_lines(&m, 2.0 * R).expect("decides");
        assert!(
            (p.x - c[0]).hypot(p.y - c[1]) < 1e-3 * NM,
            "{:?}",
            [(p.x - c[0]) / NM, (p.y - c[1]) / NM]
        );
        assert!((p.height - 2.0 * R).abs() < 1e-3 * NM);
    }
}

#[test]
fn a_particle_outside_the_window_is_not_decided() {
    let mut rng = Pcg64::seed_from_u64(2);
    // its top beyond the last line, its cap over the end of the lines, wholly outside
    let cases = [
        ([0.0, 330.0 * NM], "last line"),
        ([0.0, -330.0 * NM], "first line"),
        ([420.0 * NM, 0.0], "right end"),
        ([-420.0 * NM, 0.0], "left end"),
    ];
    for (c, edge) in cases {
        let m = image(&[[c[0], c[1], R]], [0.0, 0.0], 0.3 * NM, &mut rng);
        assert_eq!(
            locate_in_lines(&m, 2.0 * R),
            Err(Undecided::AtEdge { edge }),
            "{c:?}"
        );
    }
    let m = image(&[[2e-6, 0.0, R]], [0.0, 0.0], 0.3 * NM, &mut rng);
    assert!(matches!(
        locate_in_lines(&m, 2.0 * R),
        Err(Undecided::NoParticle { highest, .. }) if highest < 3.0 * NM
    ));
}

#[test]
fn of_two_particles_the_one_nearer_the_centre_is_taken() {
    let mut rng = Pcg64::seed_from_u64(2);
    // a smaller neighbour whose cap is at the end of the lines, and the particle off centre
    let c = [-60.0 * NM, 40.0 * NM];
    let m = image(
        &[[c[0], c[1], R], [560.0 * NM, 0.0, 150.0 * NM]],
        [0.0, 0.0],
        0.3 * NM,
        &mut rng,
    );
    let p = locate_in_lines(&m, 2.0 * R).expect("decides");
    assert!((p.x - c[0]).hypot(p.y - c[1]) < 1.0 * NM);
}

#[test]
fn too_few_lines_or_a_bad_height_are_refused_by_name() {
    let mut m = HeightMap::filled(32, 2, 1e-6, 0.2e-6, 0.0);
    m.xoff = -0.5e-6;
    let e = locate_in_lines(&m, 2.0 * R).unwrap_err();
    assert_eq!(e, Undecided::TooSmall { xres: 32, yres: 2 });
    assert!(e.to_string().contains("2 lines"), "{e}");
    let e = locate_in_lines(&strip(), f64::NAN).unwrap_err();
    assert!(e.to_string().contains("expected height"), "{e}");
    // a frame whose 3 lines span the particle too coarsely: its cap crosses one line
    let mut coarse = HeightMap::filled(32, 3, 1e-6, 1.5e-6, 0.0);
    coarse.xoff = -0.5e-6;
    coarse.yoff = -0.75e-6;
    for i in 0..3 {
        for j in 0..32 {
            let (x, y) = coarse.pixel_centre(i, j);
            coarse.data[i * 32 + j] = surface(&[[0.0, 0.0, R]], |_, _| 0.0, x, y);
        }
    }
    assert_eq!(
        locate_in_lines(&coarse, 2.0 * R),
        Err(Undecided::TooFewLines { lines: 1 })
    );
}
