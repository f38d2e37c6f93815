//! A second generator of labelled force traces, written from the seed's descriptions of the
//! behaviours (its Fig. 25 and §§VII–VIII) and independent of the simulator: no contact
//! mechanics, no `nanopush-sim`, only the shapes the seed names, drawn with random positions,
//! slopes, amplitudes, periods, noise and sample spacing. It scores the analysis on traces
//! nanopush's own model did not make.
//!
//! Every trace: a free baseline F₀ (offset uniform in ±5 nN) of 40–150 samples, an optional
//! adhesive snap-in (probability ⅓: 1–3 samples 3–10 nN below F₀, the true contact B is its
//! first sample), the stick rise of the spring model (linear, 4–50 samples to the shearing
//! force F_E uniform in 30–120 nN; B is its first sample, E its last), then the behaviour's
//! signature for 150–400 samples, plus white Gaussian force noise σ_F (uniform in the set's
//! range; the default 0.2–2 nN). Sample spacing along the push is Δ uniform in 1–10 nm, each
//! step varied by ±10 % (a non-uniform axis); time is travel over a speed uniform in
//! 50–500 nm/s. The signatures [seed Fig. 25 and §VIII, shapes and ranges a nanopush choice]:
//! - **sliding**: "a linear slope": after E the force falls within 1–3 samples to
//!   F_sl = (0.6–0.95)·F_E and then follows a straight line in travel whose total change over
//!   the segment is within ±30 % of F_sl;
//! - **rolling**: "a periodic curve structure, with points where the force returns to zero at
//!   periodic intervals": F = F_r·|cos(π·u/P)|^γ from E, F_r = (0.7–1)·F_E, period P = 10–40
//!   samples, γ = 0.8–1.2;
//! - **rotation**: "two successive peaks", then the tip is separated: from E the force falls
//!   to a trough (0.2–0.6)·F_E over 10–60 samples, rises to a second peak (0.6–1.3)·F_E over
//!   10–60 samples, falls to zero over 2–30 samples and stays there (D is the first zero
//!   sample);
//! - **stick–slip**: "a saw-tooth": from E, teeth of 6–30 samples (each ±20 %) that drop within
//!   one sample to (0.3–0.7)·F_E and rise linearly back to (0.9–1)·F_E;
//! - **contact-lost**: one drop to a lasting zero: either after E, a sliding plateau of 20–150
//!   samples that then declines to zero over 20–80 samples (the tip slides off the particle's
//!   flank), or without E, a rise that bends over and returns to zero as a smooth hump (the tip
//!   rides over the particle). No second peak.
//!
//! Pure: the caller writes the traces (`crate::folder`).

use crate::Record;
use nanopush_analysis::{Behaviour, TruthEvents};
use nanopush_io::PushTrace;
use rand::{Rng, RngExt, SeedableRng};

/// The classes this generator makes, in turn (trace i is `CLASSES[i mod 5]`).
pub const CLASSES: [Behaviour; 5] = [
    Behaviour::Sliding,
    Behaviour::Rolling,
    Behaviour::Rotation,
    Behaviour::StickSlip,
    Behaviour::ContactLost,
];

/// The default force-noise range σ_F, N.
pub const NOISE_RANGE_N: (f64, f64) = (0.2e-9, 2e-9);

/// The seed of trace `index` of a set from `seed`: SplitMix64 of `seed + (index + 1)·φ64`, so
/// a trace does not depend on the order the set is made in.
pub fn trace_seed(seed: u64, index: usize) -> u64 {
    let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15_u64.wrapping_mul(index as u64 + 1));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One standard normal deviate (Box–Muller).
fn gauss(rng: &mut impl Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::MIN_POSITIVE..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The noise-free force after E of a behaviour: `n` samples, `f_e` the shearing force (N,
/// above F₀), `slope` the stick rise per sample (N). Returns the forces and, for the classes
/// that lose contact, the index (within the segment) of the first zero sample.
fn signature(
    class: Behaviour,
    n: usize,
    f_e: f64,
    rng: &mut impl Rng,
) -> (Vec<f64>, Option<usize>) {
    let mut f = vec![0.0; n];
    let mut loss = None;
    match class {
        Behaviour::Sliding => {
            let level = rng.random_range(0.6..0.95) * f_e;
            let change = rng.random_range(-0.3..0.3) * level;
            let settle = rng.random_range(1..=3usize);
            for (j, v) in f.iter_mut().enumerate() {
                let line = level + change * j as f64 / n as f64;
                *v = if j < settle {
                    f_e + (line - f_e) * (j + 1) as f64 / settle as f64
                } else {
                    line
                };
            }
        }
        Behaviour::Rolling => {
            let amplitude = rng.random_range(0.7..1.0) * f_e;
            let period = rng.random_range(10.0..40.0);
            let gamma = rng.random_range(0.8..1.2);
            for (j, v) in f.iter_mut().enumerate() {
                let u = (j + 1) as f64 / period;
                *v = amplitude * (std::f64::consts::PI * u).cos().abs().powf(gamma);
            }
        }
        Behaviour::Rotation => {
            let trough = rng.random_range(0.2..0.6) * f_e;
            let second = rng.random_range(0.6..1.3) * f_e;
            let (n1, n2, n3) = (
                rng.random_range(10..=60usize),
                rng.random_range(10..=60usize),
                rng.random_range(2..=30usize),
            );
            f.resize(n.max(n1 + n2 + n3 + 40), 0.0);
            for (j, v) in f.iter_mut().enumerate() {
                let x = (j + 1) as f64;
                *v = if j < n1 {
                    f_e + (trough - f_e) * x / n1 as f64
                } else if j < n1 + n2 {
                    trough + (second - trough) * (x - n1 as f64) / n2 as f64
                } else if j < n1 + n2 + n3 {
                    second * (1.0 - (x - (n1 + n2) as f64) / n3 as f64)
                } else {
                    0.0
                };
            }
            loss = Some(n1 + n2 + n3 - 1);
        }
        Behaviour::StickSlip => {
            let mut j = 0;
            while j < n {
                let teeth = rng.random_range(6.0..30.0_f64).round() as usize;
                let low = rng.random_range(0.3..0.7) * f_e;
                let high = rng.random_range(0.9..1.0) * f_e;
                for k in 0..teeth.min(n - j) {
                    f[j + k] = low + (high - low) * k as f64 / (teeth - 1) as f64;
                }
                j += teeth;
            }
        }
        _ => {
            // contact lost after a sliding plateau: a decline to zero over 20–80 samples
            let level = rng.random_range(0.6..0.95) * f_e;
            let plateau = rng.random_range(20..=150usize);
            let decline = rng.random_range(40..=120usize);
            f.resize(n.max(plateau + decline + 40), 0.0);
            for (j, v) in f.iter_mut().enumerate() {
                *v = if j < plateau {
                    level
                } else if j < plateau + decline {
                    level * (1.0 - (j + 1 - plateau) as f64 / decline as f64)
                } else {
                    0.0
                };
            }
            loss = Some(plateau + decline - 1);
        }
    }
    (f, loss)
}

/// Trace `index` of a signature set: class `CLASSES[index mod 5]`, drawn from a Pcg64 seeded
/// with `trace_seed`, with σ_F uniform in `noise_n` (N). Returns the record (`trace` is
/// `<stem(index)>.csv`, `sets` empty, the particle radius uniform in 100–300 nm) and the trace:
/// `t_s`, `stage_y_m` (the push axis), `force_measured_n`; the other columns are zero.
pub fn generate(trace_seed: u64, index: usize, noise_n: (f64, f64)) -> (Record, PushTrace) {
    let class = CLASSES[index % CLASSES.len()];
    let mut rng = rand_pcg::Pcg64::seed_from_u64(trace_seed);
    let sigma = if noise_n.1 > noise_n.0 {
        rng.random_range(noise_n.0..noise_n.1)
    } else {
        noise_n.0
    };
    let radius = rng.random_range(100e-9..300e-9);
    let spacing = rng.random_range(1e-9..10e-9);
    let speed = rng.random_range(50e-9..500e-9);
    let offset = rng.random_range(-5e-9..5e-9);
    let free = rng.random_range(40..=150usize);
    let rise = rng.random_range(4..=50usize);
    let f_e = rng.random_range(30e-9..120e-9);
    let after = rng.random_range(150..=400usize);
    let snap = if rng.random_range(0.0..1.0) < 1.0 / 3.0 {
        rng.random_range(1..=3usize)
    } else {
        0
    };
    let snap_depth = rng.random_range(3e-9..10e-9);
    // a hump without E (the tip rides over) for half of the contact losses
    let hump = class == Behaviour::ContactLost && rng.random_range(0.0..1.0) < 0.5;
    let mut clean: Vec<f64> = vec![0.0; free];
    let contact = free - snap;
    for v in &mut clean[contact..] {
        *v = -snap_depth;
    }
    let (shearing, loss) = if hump {
        // a smooth hump: F_E·sin(π·u) over 60–250 samples, then zero
        let width = rng.random_range(60..=250usize);
        for j in 0..width {
            clean.push(f_e * (std::f64::consts::PI * (j + 1) as f64 / (width + 1) as f64).sin());
        }
        let zeros = rng.random_range(40..=150usize);
        clean.extend(std::iter::repeat_n(0.0, zeros));
        (None, Some(free + width))
    } else {
        for j in 0..rise {
            clean.push(f_e * (j + 1) as f64 / rise as f64);
        }
        let e = clean.len() - 1;
        let (tail, loss) = signature(class, after, f_e, &mut rng);
        clean.extend(tail);
        (Some(e), loss.map(|d| e + 1 + d))
    };
    let n = clean.len();
    let mut y = Vec::with_capacity(n);
    let mut position = rng.random_range(0.0..1e-6);
    for _ in 0..n {
        y.push(position);
        position += spacing * rng.random_range(0.9..1.1);
    }
    let force: Vec<f64> = clean
        .iter()
        .map(|&f| offset + f + sigma * gauss(&mut rng))
        .collect();
    let zeros = vec![0.0; n];
    let trace = PushTrace {
        t_s: y.iter().map(|&p| (p - y[0]) / speed).collect(),
        stage_x_m: zeros.clone(),
        stage_y_m: y,
        stage_z_m: zeros.clone(),
        tip_x_m: zeros.clone(),
        tip_y_m: zeros.clone(),
        tip_z_m: zeros.clone(),
        particle_x_m: zeros.clone(),
        particle_y_m: zeros.clone(),
        particle_spin_rad_s: zeros.clone(),
        particle_yaw_rad: zeros.clone(),
        force_measured_n: force,
        normal_force_tp_n: zeros.clone(),
        friction_ps_n: zeros,
        mode: vec![0; n],
    };
    let label = class.as_str().to_owned();
    let record = Record {
        trace: format!("{}.csv", crate::stem(index)),
        label: label.clone(),
        aimed: label,
        events: TruthEvents {
            contact: Some(contact),
            shearing,
            contact_loss: loss,
        },
        force_noise_n: sigma,
        particle_radius_m: radius,
        sets: Vec::new(),
    };
    (record, trace)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The truth sits where the shapes were built: F is F₀ + noise before B, at F_E near E
    /// (the noise-free rise ends there), and F₀ + noise from D on; the same seed gives the
    /// same bits; the spacing stays in 0.9–11 nm.
    #[test]
    fn landmarks_are_where_the_shapes_are() {
        for i in 0..50 {
            let (r, t) = generate(1000 + i as u64, i, (0.2e-9, 0.2e-9));
            let f = &t.force_measured_n;
            let b = r.events.contact.unwrap();
            let base: f64 = f[..20].iter().sum::<f64>() / 20.0;
            assert!(f[..b].iter().all(|v| (v - base).abs() < 2e-9), "{i}");
            if let Some(d) = r.events.contact_loss {
                assert!(f[d + 1..].iter().all(|v| (v - base).abs() < 2e-9), "{i}");
            }
            if let Some(e) = r.events.shearing {
                assert!(f[e] - base > 25e-9, "{i}: F_E");
            }
            for w in t.stage_y_m.windows(2) {
                assert!((0.89e-9..11.1e-9).contains(&(w[1] - w[0])), "{i}");
            }
            assert_eq!(r.label, CLASSES[i % 5].as_str());
            assert_eq!(generate(1000 + i as u64, i, (0.2e-9, 0.2e-9)), (r, t));
        }
    }

    /// The noise of the free part has the drawn σ_F (sample standard deviation of the
    /// baselines within 15 % of σ_F, pooled over 20 traces).
    #[test]
    fn noise_has_the_drawn_sigma() {
        let mut ratio = 0.0;
        for i in 0..20 {
            let (r, t) = generate(7 + i as u64, i, (0.5e-9, 1.5e-9));
            let f = &t.force_measured_n[..r.events.contact.unwrap()];
            let m = f.iter().sum::<f64>() / f.len() as f64;
            let s = (f.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (f.len() - 1) as f64).sqrt();
            ratio += s / r.force_noise_n / 20.0;
        }
        assert!((ratio - 1.0).abs() < 0.15, "{ratio}");
    }
}
