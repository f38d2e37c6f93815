//! The 2-D push plan (MODEL.md §5.2, seed (14)) and the pushing height (§5.4).

use serde::{Deserialize, Serialize};

/// How the pushing height is chosen (`push.geometry`, MODEL.md §5.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PushHeight {
    /// z_b = (R − δ_s0) + (R + r)·sinθ₀ with the particle radius R from the image.
    FixedAngle {
        /// Contact angle θ₀ at first touch, rad.
        contact_angle: f64,
        /// Zero-load indentation δ_s0 of the particle on the substrate, m.
        indentation: f64,
    },
    /// z_b given, m.
    FixedHeight {
        /// Tip-centre height above the substrate, m.
        height: f64,
    },
}

impl PushHeight {
    /// Tip-sphere-centre height z_b above the substrate, m, for particle radius R (m) and tip
    /// radius r (m).
    pub fn height(&self, big_r: f64, r: f64) -> f64 {
        match *self {
            PushHeight::FixedAngle {
                contact_angle,
                indentation,
            } => big_r - indentation + (big_r + r) * contact_angle.sin(),
            PushHeight::FixedHeight { height } => height,
        }
    }

    /// Contact angle at first touch θ₀, rad: sinθ₀ = (z_b − R + δ_s0)/(R + r) (δ_s0 = 0 for
    /// a fixed height), clamped to ±90°.
    pub fn contact_angle(&self, big_r: f64, r: f64) -> f64 {
        match *self {
            PushHeight::FixedAngle { contact_angle, .. } => contact_angle,
            PushHeight::FixedHeight { height } => {
                ((height - big_r) / (big_r + r)).clamp(-1.0, 1.0).asin()
            }
        }
    }
}

/// A planned push in stage coordinates, m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Particle centre P, m.
    pub particle_m: [f64; 2],
    /// Target T, m.
    pub target_m: [f64; 2],
    /// Push distance d = |T − P|, m.
    pub distance_m: f64,
    /// Push direction û = (T − P)/d.
    pub direction: [f64; 2],
    /// Push angle α = atan2(T_y − P_y, T_x − P_x), rad.
    pub angle_rad: f64,
    /// Start distance ρ_A = R + r + ε_a, m.
    pub start_distance_m: f64,
    /// Approach point A = P − ρ_A·û, m.
    pub start_m: [f64; 2],
    /// Expected contact B* = P − (R + r)·cosθ₀·û, m (rigid contacts).
    pub expected_contact_m: [f64; 2],
}

/// Plans a push of the particle at `p` (radius `big_r`) to `t` with tip radius `r`, clearance
/// ε_a `clearance` and first-touch angle θ₀ `theta0` (rad), MODEL.md §5.2:
///
/// ```text
/// d = |T − P|,  û = (T − P)/d,  α = atan2(T_y − P_y, T_x − P_x)
/// A = P − (R + r + ε_a)·û,   B* = P − (R + r)·cosθ₀·û
/// ```
///
/// `None` when d = 0 (no direction).
pub fn plan(
    p: [f64; 2],
    t: [f64; 2],
    big_r: f64,
    r: f64,
    clearance: f64,
    theta0: f64,
) -> Option<Plan> {
    let (dx, dy) = (t[0] - p[0], t[1] - p[1]);
    let d = dx.hypot(dy);
    if !(d > 0.0 && d.is_finite()) {
        return None;
    }
    let u = [dx / d, dy / d];
    let rho = big_r + r + clearance;
    let b = (big_r + r) * theta0.cos();
    Some(Plan {
        particle_m: p,
        target_m: t,
        distance_m: d,
        direction: u,
        angle_rad: dy.atan2(dx),
        start_distance_m: rho,
        start_m: [p[0] - rho * u[0], p[1] - rho * u[1]],
        expected_contact_m: [p[0] - b * u[0], p[1] - b * u[1]],
    })
}

/// Distance from the point c to the segment [a, b] (x, y in m), m.
pub fn segment_distance(c: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    let t = if l2 > 0.0 {
        (((c[0] - a[0]) * d[0] + (c[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (c[0] - a[0] - t * d[0]).hypot(c[1] - a[1] - t * d[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Seed (14): A lies on the line through P and T, ρ_A behind P; B* between A and P.
    #[test]
    fn start_point_lies_behind_the_particle_on_the_push_line() {
        let (p, t) = ([10e-6, 10e-6], [10.6e-6, 10.8e-6]);
        let pl = plan(p, t, 242e-9, 20e-9, 100e-9, 30f64.to_radians()).unwrap();
        assert!((pl.distance_m - 1e-6).abs() < 1e-15);
        assert!((pl.direction[0] - 0.6).abs() < 1e-12 && (pl.direction[1] - 0.8).abs() < 1e-12);
        let back = (pl.start_m[0] - p[0]).hypot(pl.start_m[1] - p[1]);
        assert!((back - 362e-9).abs() < 1e-15);
        let cross =
            (pl.start_m[0] - p[0]) * pl.direction[1] - (pl.start_m[1] - p[1]) * pl.direction[0];
        assert!(cross.abs() < 1e-20);
        let b = (pl.expected_contact_m[0] - p[0]).hypot(pl.expected_contact_m[1] - p[1]);
        assert!((b - 262e-9 * 30f64.to_radians().cos()).abs() < 1e-15);
        assert!((pl.angle_rad - 0.8f64.atan2(0.6)).abs() < 1e-15);
        assert!(plan(p, p, 242e-9, 20e-9, 100e-9, 0.5).is_none());
    }

    /// The two height rules are inverse to each other (MODEL.md §5.4).
    #[test]
    fn fixed_angle_and_fixed_height_agree() {
        let (big_r, r) = (242e-9, 20e-9);
        let fa = PushHeight::FixedAngle {
            contact_angle: 0.5,
            indentation: 0.0,
        };
        let z = fa.height(big_r, r);
        let fh = PushHeight::FixedHeight { height: z };
        assert!((fh.contact_angle(big_r, r) - 0.5).abs() < 1e-12);
    }
}
