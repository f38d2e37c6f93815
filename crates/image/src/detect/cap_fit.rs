//! Least-squares fit of a spherical cap to the top of a grain (MODEL.md §10.3).

use nalgebra::{Matrix4, Vector4};

/// A fitted cap z = z_c + √(R_a² − (x − x_c)² − (y − y_c)²), all in m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Cap {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub radius: f64,
}

impl Cap {
    /// The cap's apex height z_c + R_a, m.
    pub fn top(&self) -> f64 {
        self.z + self.radius
    }
}

const MAX_ITERATIONS: usize = 100;

/// Fit a cap to the points (x, y, z) (m) by Levenberg–Marquardt on the vertical residuals
///
/// ```text
/// r_k = z_k − z_c − √(R_a² − (x_k − x_c)² − (y_k − y_c)²)
/// ```
///
/// started from the algebraic (Kåsa) sphere fit. Coordinates are shifted to the first point
/// and scaled by `scale` (m, e.g. the pixel pitch) for conditioning. `None` with fewer than
/// five points or when no finite cap covering every point is found.
pub(crate) fn fit_cap(points: &[(f64, f64, f64)], scale: f64) -> Option<Cap> {
    if points.len() < 5 || scale.is_nan() || scale <= 0.0 {
        return None;
    }
    let (x0, y0, z0) = points[0];
    let pts: Vec<(f64, f64, f64)> = points
        .iter()
        .map(|&(x, y, z)| ((x - x0) / scale, (y - y0) / scale, (z - z0) / scale))
        .collect();
    let mut p = kasa(&pts)?;
    // every point must lie under the cap: widen the start if needed
    let max_d2 = pts
        .iter()
        .map(|&(x, y, _)| (x - p[0]).powi(2) + (y - p[1]).powi(2))
        .fold(0.0, f64::max);
    if p[3] * p[3] <= max_d2 {
        p[3] = 1.05 * max_d2.sqrt() + 1.0;
    }
    let mut cost = sum_squares(&pts, &p)?;
    let mut lambda = 1e-3;
    for _ in 0..MAX_ITERATIONS {
        let (jtj, jtr) = normal_equations(&pts, &p)?;
        let mut damped = jtj;
        for d in 0..4 {
            damped[(d, d)] += lambda * jtj[(d, d)].max(1e-12);
        }
        let Some(step) = damped.lu().solve(&(-jtr)) else {
            lambda *= 10.0;
            continue;
        };
        let trial = p + step;
        match sum_squares(&pts, &trial) {
            Some(c) if c <= cost => {
                let converged = step.norm() < 1e-10 * (1.0 + p.norm()) || cost - c < 1e-15 * cost;
                p = trial;
                cost = c;
                lambda = (lambda * 0.3).max(1e-12);
                if converged {
                    break;
                }
            }
            _ => {
                lambda *= 10.0;
                if lambda > 1e12 {
                    break;
                }
            }
        }
    }
    let cap = Cap {
        x: x0 + p[0] * scale,
        y: y0 + p[1] * scale,
        z: z0 + p[2] * scale,
        radius: p[3] * scale,
    };
    (cap.x.is_finite() && cap.y.is_finite() && cap.z.is_finite() && cap.radius > 0.0).then_some(cap)
}

/// Algebraic sphere fit: x² + y² + z² = A·x + B·y + C·z + D, linear in (A, B, C, D);
/// returns (x_c, y_c, z_c, R).
fn kasa(pts: &[(f64, f64, f64)]) -> Option<Vector4<f64>> {
    let mut ata = Matrix4::zeros();
    let mut atb = Vector4::zeros();
    for &(x, y, z) in pts {
        let row = Vector4::new(x, y, z, 1.0);
        ata += row * row.transpose();
        atb += row * (x * x + y * y + z * z);
    }
    let s = ata.lu().solve(&atb)?;
    let (xc, yc, zc) = (0.5 * s[0], 0.5 * s[1], 0.5 * s[2]);
    let r2 = s[3] + xc * xc + yc * yc + zc * zc;
    (r2 > 0.0 && r2.is_finite()).then(|| Vector4::new(xc, yc, zc, r2.sqrt()))
}

/// Σ r_k², or `None` if a point lies outside the cap's footprint.
fn sum_squares(pts: &[(f64, f64, f64)], p: &Vector4<f64>) -> Option<f64> {
    pts.iter().try_fold(0.0, |acc, &(x, y, z)| {
        let w2 = p[3] * p[3] - (x - p[0]).powi(2) - (y - p[1]).powi(2);
        (w2 > 0.0).then(|| acc + (z - p[2] - w2.sqrt()).powi(2))
    })
}

/// JᵀJ and Jᵀr of the residuals at p = (x_c, y_c, z_c, R_a).
fn normal_equations(
    pts: &[(f64, f64, f64)],
    p: &Vector4<f64>,
) -> Option<(Matrix4<f64>, Vector4<f64>)> {
    let mut jtj = Matrix4::zeros();
    let mut jtr = Vector4::zeros();
    for &(x, y, z) in pts {
        let w2 = p[3] * p[3] - (x - p[0]).powi(2) - (y - p[1]).powi(2);
        if w2 <= 0.0 {
            return None;
        }
        let w = w2.sqrt();
        let r = z - p[2] - w;
        let j = [-(x - p[0]) / w, -(y - p[1]) / w, -1.0, -p[3] / w];
        // JᵀJ is symmetric: accumulate the upper triangle, mirror it below
        for a in 0..4 {
            for b in a..4 {
                jtj[(a, b)] += j[a] * j[b];
            }
            jtr[a] += j[a] * r;
        }
    }
    for a in 1..4 {
        for b in 0..a {
            jtj[(a, b)] = jtj[(b, a)];
        }
    }
    Some((jtj, jtr))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_an_exact_cap() {
        // R_a = 141 nm, centre (3.3, −1.7) nm, z_c = 101 nm, pixels of 10 nm
        let (xc, yc, zc, ra): (f64, f64, f64, f64) = (3.3e-9, -1.7e-9, 101e-9, 141e-9);
        let mut pts = Vec::new();
        for i in -4i32..=4 {
            for j in -4i32..=4 {
                let (x, y) = (j as f64 * 10e-9, i as f64 * 10e-9);
                let d2 = (x - xc).powi(2) + (y - yc).powi(2);
                if d2 < (0.7 * ra).powi(2) {
                    pts.push((x, y, zc + (ra * ra - d2).sqrt()));
                }
            }
        }
        let cap = fit_cap(&pts, 10e-9).unwrap();
        assert!((cap.x - xc).abs() < 1e-15);
        assert!((cap.y - yc).abs() < 1e-15);
        assert!((cap.top() - (zc + ra)).abs() < 1e-15);
        assert!((cap.radius - ra).abs() < 1e-14);
        assert!(fit_cap(&pts[..4], 10e-9).is_none());
    }
}
