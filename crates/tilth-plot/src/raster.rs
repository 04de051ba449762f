//! A plain RGB pixel buffer with the two primitives the particle picture needs: shaded
//! discs and filled triangles, written straight into a flat `Vec<u8>` (no per-element
//! overhead, no allocation per primitive).
//!
//! Pixel (i, j) covers [i, i + 1) × [j, j + 1) in pixel coordinates, j growing downwards;
//! its centre is (i + ½, j + ½). A primitive inks exactly the pixels whose centre it covers.

/// An 8-bit RGB image, row-major from the top-left.
#[derive(Debug, Clone)]
pub struct Canvas {
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    /// `3 × width × height` bytes, RGB per pixel.
    pub data: Vec<u8>,
}

impl Canvas {
    /// A canvas filled with `background`.
    pub fn new(width: usize, height: usize, background: [u8; 3]) -> Canvas {
        let mut data = vec![0u8; width * height * 3];
        for px in data.chunks_exact_mut(3) {
            px.copy_from_slice(&background);
        }
        Canvas {
            width,
            height,
            data,
        }
    }

    /// The colour of pixel (i, j).
    pub fn pixel(&self, i: usize, j: usize) -> [u8; 3] {
        let k = 3 * (j * self.width + i);
        [self.data[k], self.data[k + 1], self.data[k + 2]]
    }

    /// Fills the disc of centre (cx, cy) and radius r (px) with `color`, darkened towards
    /// the rim when `shade` (Lambert shading of a sphere lit from the viewer: brightness
    /// 0.55 + 0.45·cos θ, cos θ = √(1 − d²/r²)), so touching spheres stay distinguishable.
    /// Every pixel whose centre lies within the disc is inked; a disc smaller than a pixel
    /// still inks the pixel that holds its centre.
    pub fn fill_disc(&mut self, cx: f64, cy: f64, r: f64, color: [u8; 3], shade: bool) {
        if !(cx.is_finite() && cy.is_finite() && r.is_finite()) {
            return;
        }
        let (w, h) = (self.width as i64, self.height as i64);
        // Pixel centres i + ½ ∈ [cx − r, cx + r]  ⇔  i ∈ [cx − r − ½, cx + r − ½].
        let i0 = ((cx - r - 0.5).ceil() as i64).max(0);
        let i1 = ((cx + r - 0.5).floor() as i64).min(w - 1);
        let j0 = ((cy - r - 0.5).ceil() as i64).max(0);
        let j1 = ((cy + r - 0.5).floor() as i64).min(h - 1);
        let r2 = r * r;
        let inv_r2 = if r2 > 0.0 { 1.0 / r2 } else { 0.0 };
        let mut inked = false;
        for j in j0..=j1 {
            let dy = j as f64 + 0.5 - cy;
            let row = (j * w) as usize;
            for i in i0..=i1 {
                let dx = i as f64 + 0.5 - cx;
                let d2 = dx * dx + dy * dy;
                if d2 <= r2 {
                    let k = 3 * (row + i as usize);
                    if shade {
                        let b = 0.55 + 0.45 * (1.0 - d2 * inv_r2).max(0.0).sqrt();
                        self.data[k] = (color[0] as f64 * b) as u8;
                        self.data[k + 1] = (color[1] as f64 * b) as u8;
                        self.data[k + 2] = (color[2] as f64 * b) as u8;
                    } else {
                        self.data[k..k + 3].copy_from_slice(&color);
                    }
                    inked = true;
                }
            }
        }
        if !inked {
            let (i, j) = (cx.floor() as i64, cy.floor() as i64);
            if (0..w).contains(&i) && (0..h).contains(&j) {
                let k = 3 * (j * w + i) as usize;
                self.data[k..k + 3].copy_from_slice(&color);
            }
        }
    }

    /// Fills the triangle (a, b, c) (px) with `color`: every pixel whose centre lies inside
    /// or on an edge (edge functions, Pineda 1988).
    pub fn fill_triangle(&mut self, a: (f64, f64), b: (f64, f64), c: (f64, f64), color: [u8; 3]) {
        let pts = [a, b, c];
        if pts.iter().any(|p| !(p.0.is_finite() && p.1.is_finite())) {
            return;
        }
        let area2 = (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0);
        if area2 == 0.0 {
            return;
        }
        let (w, h) = (self.width as i64, self.height as i64);
        let min_x = a.0.min(b.0).min(c.0);
        let max_x = a.0.max(b.0).max(c.0);
        let min_y = a.1.min(b.1).min(c.1);
        let max_y = a.1.max(b.1).max(c.1);
        let i0 = ((min_x - 0.5).ceil() as i64).max(0);
        let i1 = ((max_x - 0.5).floor() as i64).min(w - 1);
        let j0 = ((min_y - 0.5).ceil() as i64).max(0);
        let j1 = ((max_y - 0.5).floor() as i64).min(h - 1);
        // Edge function of (p, q) at s, signed so that the interior is ≥ 0.
        let sign = area2.signum();
        let edge = |p: (f64, f64), q: (f64, f64), s: (f64, f64)| {
            sign * ((q.0 - p.0) * (s.1 - p.1) - (q.1 - p.1) * (s.0 - p.0))
        };
        for j in j0..=j1 {
            let y = j as f64 + 0.5;
            for i in i0..=i1 {
                let s = (i as f64 + 0.5, y);
                if edge(a, b, s) >= 0.0 && edge(b, c, s) >= 0.0 && edge(c, a, s) >= 0.0 {
                    let k = 3 * (j * w + i) as usize;
                    self.data[k..k + 3].copy_from_slice(&color);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BG: [u8; 3] = [255, 255, 255];
    const INK: [u8; 3] = [10, 200, 30];

    #[test]
    fn disc_inks_exactly_the_pixels_whose_centre_is_inside() {
        let mut c = Canvas::new(40, 30, BG);
        let (cx, cy, r) = (17.3, 12.8, 6.4);
        c.fill_disc(cx, cy, r, INK, false);
        let mut inked = 0;
        for j in 0..30 {
            for i in 0..40 {
                let d2 = (i as f64 + 0.5 - cx).powi(2) + (j as f64 + 0.5 - cy).powi(2);
                let lit = c.pixel(i, j) == INK;
                assert_eq!(lit, d2 <= r * r, "pixel ({i}, {j}), d² = {d2}");
                inked += lit as usize;
            }
        }
        // Pixel count ≈ disc area π r² (Gauss circle problem: error O(r)).
        let area = std::f64::consts::PI * r * r;
        assert!(
            (inked as f64 - area).abs() < 2.0 * std::f64::consts::PI * r,
            "{inked} vs {area}"
        );
    }

    #[test]
    fn disc_clipped_at_the_border_and_tiny_disc_visible() {
        let mut c = Canvas::new(10, 10, BG);
        c.fill_disc(-1.0, 5.0, 3.0, INK, true); // mostly outside: must not panic
        assert_ne!(c.pixel(0, 5), BG);
        assert_eq!(c.pixel(3, 5), BG);
        let mut c = Canvas::new(10, 10, BG);
        c.fill_disc(4.2, 7.9, 0.1, INK, false);
        assert_eq!(c.pixel(4, 7), INK);
        let lit = c.data.chunks(3).filter(|p| *p != BG).count();
        assert_eq!(lit, 1);
    }

    #[test]
    fn shading_is_full_brightness_at_centre_and_darker_at_rim() {
        let mut c = Canvas::new(21, 21, BG);
        c.fill_disc(10.5, 10.5, 9.0, [200, 100, 50], true);
        assert_eq!(c.pixel(10, 10), [200, 100, 50]);
        let rim = c.pixel(10, 2); // d = 8 of r = 9
        assert!(
            rim[0] < 200 && rim[0] as f64 >= 0.55 * 200.0 - 1.0,
            "{rim:?}"
        );
    }

    #[test]
    fn triangle_inks_its_interior_and_area() {
        let mut c = Canvas::new(50, 50, BG);
        let (a, b, t) = ((5.0, 5.0), (45.0, 10.0), (20.0, 40.0));
        c.fill_triangle(a, b, t, INK);
        let inked = c.data.chunks(3).filter(|p| *p == INK).count() as f64;
        let area = 0.5 * ((b.0 - a.0) * (t.1 - a.1) - (b.1 - a.1) * (t.0 - a.0)).abs();
        // Boundary pixels: error bounded by the perimeter.
        let perim = 40.3 + 43.0 + 38.1;
        assert!((inked - area).abs() < perim, "{inked} vs {area}");
        assert_eq!(c.pixel(22, 18), INK); // inside
        assert_eq!(c.pixel(45, 45), BG); // outside
                                         // Winding order does not matter.
        let mut d = Canvas::new(50, 50, BG);
        d.fill_triangle(a, t, b, INK);
        assert_eq!(c.data, d.data);
    }
}
