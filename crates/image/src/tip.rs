//! The AFM tip: a sphere on a cone (MODEL.md §9.3) and its discrete structuring element.

/// Largest half-width of a [`Kernel`] in pixels per axis, a guard against a nearly flat cone
/// on a very fine grid.
pub const MAX_KERNEL_HALF_WIDTH: usize = 2048;

/// An axisymmetric tip: a sphere of radius `radius` (r, m) joined tangentially to a cone of
/// half-angle `cone_half_angle` (α, rad). Valid for r ≥ 0 and 0 ≤ α < π/2; α = 0 is a sphere
/// on a cylinder (a "purely spherical" tip), r = 0 a sharp cone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tip {
    /// Apex radius r, m.
    pub radius: f64,
    /// Cone half-angle α, rad.
    pub cone_half_angle: f64,
}

/// A discrete tip: the pixel offsets where the tip surface lies at most `height_range` above
/// its apex, with the height p there (m), sorted by p ascending (the apex first).
///
/// The tip is symmetric under u → −u, so the same element serves dilation and erosion.
#[derive(Debug, Clone, PartialEq)]
pub struct Kernel {
    /// Half-extent in rows (pixels along y).
    pub half_rows: usize,
    /// Half-extent in columns (pixels along x).
    pub half_cols: usize,
    /// (row offset, column offset, p in m), p ascending.
    pub elements: Vec<(isize, isize, f64)>,
}

impl Tip {
    /// Height of the tip surface above its apex at lateral distance u (m), MODEL.md §9.3:
    ///
    /// ```text
    /// p(u) = r − √(r² − u²)                        |u| ≤ r·cosα     (apex sphere)
    /// p(u) = r·(1 − sinα) + (|u| − r·cosα)/tanα     |u| > r·cosα     (cone, tangent to it)
    /// ```
    ///
    /// r = tip radius (m), α = cone half-angle (rad). For α = 0 the profile is +∞ beyond r.
    pub fn profile(&self, u: f64) -> f64 {
        let u = u.abs();
        let r = self.radius.max(0.0);
        let (sin_a, cos_a) = self.cone_half_angle.sin_cos();
        if u <= r * cos_a {
            r - (r * r - u * u).max(0.0).sqrt()
        } else {
            let tan_a = sin_a / cos_a;
            if tan_a <= 0.0 {
                f64::INFINITY
            } else {
                r * (1.0 - sin_a) + (u - r * cos_a) / tan_a
            }
        }
    }

    /// Inverse of [`Tip::profile`]: the lateral distance u (m) where the tip surface stands
    /// h (m) above the apex.
    pub fn half_width_at(&self, h: f64) -> f64 {
        let h = h.max(0.0);
        let r = self.radius.max(0.0);
        let (sin_a, cos_a) = self.cone_half_angle.sin_cos();
        let h_joint = r * (1.0 - sin_a);
        if h <= h_joint {
            (r * r - (r - h) * (r - h)).max(0.0).sqrt()
        } else {
            r * cos_a + (h - h_joint) * sin_a / cos_a
        }
    }

    /// The discrete tip on a grid of pitch `dx` × `dy` (m): every offset (k·dy, l·dx) with
    /// p ≤ `height_range` (m), the image's height range (MODEL.md §9.3: truncate the tip
    /// support where p exceeds it; points higher than that can never touch). The apex
    /// (0, 0) is always included; the half-width is at most [`MAX_KERNEL_HALF_WIDTH`].
    pub fn kernel(&self, dx: f64, dy: f64, height_range: f64) -> Kernel {
        self.kernel_within(
            dx,
            dy,
            height_range,
            MAX_KERNEL_HALF_WIDTH,
            MAX_KERNEL_HALF_WIDTH,
        )
    }

    /// [`Tip::kernel`] with the half-extents capped (pixels), e.g. to the image size.
    pub(crate) fn kernel_within(
        &self,
        dx: f64,
        dy: f64,
        height_range: f64,
        max_rows: usize,
        max_cols: usize,
    ) -> Kernel {
        let range = if height_range.is_finite() {
            height_range.max(0.0)
        } else {
            0.0
        };
        let u_max = self.half_width_at(range);
        let half = |pitch: f64, cap: usize| {
            if pitch > 0.0 && pitch.is_finite() && u_max.is_finite() {
                ((u_max / pitch).floor() as usize).min(cap)
            } else {
                0
            }
        };
        let (half_rows, half_cols) = (half(dy, max_rows), half(dx, max_cols));
        let mut elements = Vec::new();
        for k in -(half_rows as isize)..=half_rows as isize {
            for l in -(half_cols as isize)..=half_cols as isize {
                let p = self.profile((k as f64 * dy).hypot(l as f64 * dx));
                if p <= range || (k == 0 && l == 0) {
                    elements.push((k, l, p));
                }
            }
        }
        elements.sort_by(|a, b| a.2.total_cmp(&b.2));
        Kernel {
            half_rows,
            half_cols,
            elements,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const NM: f64 = 1e-9;

    #[test]
    fn profile_joins_sphere_and_cone() {
        let tip = Tip {
            radius: 20.0 * NM,
            cone_half_angle: 20f64.to_radians(),
        };
        // apex and the tangent point r·cosα, where p = r(1 − sinα)
        assert_eq!(tip.profile(0.0), 0.0);
        let u_t = 20.0 * NM * 20f64.to_radians().cos();
        let h_t = 20.0 * NM * (1.0 - 20f64.to_radians().sin());
        assert!((tip.profile(u_t) - h_t).abs() < 1e-12 * NM);
        // the cone flank rises by cot α per unit of u: 2.7474774194546216 at 20°
        let slope = (tip.profile(u_t + 10.0 * NM) - tip.profile(u_t)) / (10.0 * NM);
        assert!((slope - 2.747_477_419_454_621_6).abs() < 1e-9);
        // sphere: p(r/2) = r(1 − √3/2)
        let s = Tip {
            radius: 20.0 * NM,
            cone_half_angle: 0.0,
        };
        assert!((s.profile(10.0 * NM) - 20.0 * NM * (1.0 - 0.75f64.sqrt())).abs() < 1e-22);
        assert!(s.profile(20.1 * NM).is_infinite());
    }

    #[test]
    fn kernel_is_truncated_at_the_height_range_and_sorted() {
        let tip = Tip {
            radius: 20.0 * NM,
            cone_half_angle: 20f64.to_radians(),
        };
        let k = tip.kernel(5.0 * NM, 5.0 * NM, 100.0 * NM);
        // u(100 nm) = r cosα + (100 nm − r(1 − sinα))·tanα = 50.40 nm → 10 pixels
        assert_eq!(k.half_cols, 10);
        assert_eq!(k.elements[0], (0, 0, 0.0));
        assert!(k.elements.windows(2).all(|w| w[0].2 <= w[1].2));
        assert!(k.elements.iter().all(|e| e.2 <= 100.0 * NM));
        let flat = tip.kernel(5.0 * NM, 5.0 * NM, 0.0);
        assert_eq!(flat.elements.len(), 1);
    }

    proptest! {
        #[test]
        fn half_width_inverts_profile(u in 0.0f64..500e-9, r in 0.0f64..50e-9, a in 0.0f64..1.4) {
            let tip = Tip { radius: r, cone_half_angle: a };
            let p = tip.profile(u);
            prop_assume!(p.is_finite());
            prop_assert!((tip.half_width_at(p) - u).abs() < 1e-6 * (u + 1e-9));
        }
    }
}
