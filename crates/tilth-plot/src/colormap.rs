//! Colour maps: a scalar in [0, 1] to an 8-bit RGB colour.

/// A colour map from a normalised scalar t ∈ [0, 1] to RGB.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColorMap {
    /// EDEM-style rainbow, purple (t = 0, low) → blue → cyan → green → yellow → red
    /// (t = 1, high): HSV hue falling linearly from 270° to 0°, full saturation and value.
    #[default]
    Rainbow,
    /// Perceptually uniform *viridis* (matplotlib, van der Walt & Smith 2015), dark purple
    /// → yellow, linear between its published 9-class anchors (R `viridis(9)`).
    Viridis,
}

/// `viridis(9)` anchors, equally spaced in t (sRGB).
const VIRIDIS9: [[u8; 3]; 9] = [
    [0x44, 0x01, 0x54],
    [0x47, 0x2D, 0x7B],
    [0x3B, 0x52, 0x8B],
    [0x2C, 0x72, 0x8E],
    [0x21, 0x90, 0x8C],
    [0x27, 0xAD, 0x81],
    [0x5D, 0xC8, 0x63],
    [0xAA, 0xDC, 0x32],
    [0xFD, 0xE7, 0x25],
];

/// Eight colours for categories (parts of a tool, kinds of things), distinguishable also
/// with the common colour-vision deficiencies: Okabe & Ito's palette (*Color Universal
/// Design*, 2008) without its black, in its published order, grey last.
pub const CATEGORY_PALETTE: [[u8; 3]; 8] = [
    [0xE6, 0x9F, 0x00], // orange
    [0x56, 0xB4, 0xE9], // sky blue
    [0x00, 0x9E, 0x73], // bluish green
    [0xF0, 0xE4, 0x42], // yellow
    [0x00, 0x72, 0xB2], // blue
    [0xD5, 0x5E, 0x00], // vermillion
    [0xCC, 0x79, 0xA7], // reddish purple
    [0x99, 0x99, 0x99], // grey
];

/// Colour of category `k` ([`CATEGORY_PALETTE`], cycling).
pub fn category_color(k: usize) -> [u8; 3] {
    CATEGORY_PALETTE[k % CATEGORY_PALETTE.len()]
}

/// `rgb` moved a fraction `f` ∈ [0, 1] of the way towards white (a lighter tint of one
/// category, for a sub-category such as a highlighted region of a part).
pub fn tint(rgb: [u8; 3], f: f64) -> [u8; 3] {
    let f = f.clamp(0.0, 1.0);
    rgb.map(|c| (c as f64 + f * (255.0 - c as f64)).round() as u8)
}

/// Hue (degrees) of [`ColorMap::Rainbow`] at t = 0.
pub const RAINBOW_HUE_LOW_DEG: f64 = 270.0;

impl ColorMap {
    /// The colour at `t` (clamped to [0, 1]; NaN maps to 0).
    pub fn rgb(self, t: f64) -> [u8; 3] {
        let t = if t >= 0.0 { t.min(1.0) } else { 0.0 };
        match self {
            ColorMap::Rainbow => hsv_to_rgb(RAINBOW_HUE_LOW_DEG * (1.0 - t), 1.0, 1.0),
            ColorMap::Viridis => {
                let s = t * (VIRIDIS9.len() - 1) as f64;
                let i = (s.floor() as usize).min(VIRIDIS9.len() - 2);
                let f = s - i as f64;
                let (a, b) = (VIRIDIS9[i], VIRIDIS9[i + 1]);
                let mix = |k: usize| (a[k] as f64 + f * (b[k] as f64 - a[k] as f64)).round() as u8;
                [mix(0), mix(1), mix(2)]
            }
        }
    }

    /// The colour of `value` on the scale `lo..hi` (value outside is clamped).
    pub fn rgb_in(self, value: f64, lo: f64, hi: f64) -> [u8; 3] {
        let span = hi - lo;
        let t = if span > 0.0 { (value - lo) / span } else { 0.5 };
        self.rgb(t)
    }
}

/// HSV → RGB (h in degrees, s and v in [0, 1]); the standard hexcone model
/// (Foley & van Dam, *Computer Graphics*, §13.3.4).
pub(crate) fn hsv_to_rgb(h: f64, s: f64, v: f64) -> [u8; 3] {
    let h = h.rem_euclid(360.0) / 60.0;
    let c = v * s;
    let x = c * (1.0 - ((h % 2.0) - 1.0).abs());
    let (r, g, b) = match h as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    let q = |u: f64| ((u + m) * 255.0).round() as u8;
    [q(r), q(g), q(b)]
}

/// Hue (degrees, [0, 360)) of an RGB colour; 0 for greys. Inverse of the HSV → RGB conversion behind [`ColorMap::Rainbow`].
pub fn hue_deg(rgb: [u8; 3]) -> f64 {
    let [r, g, b] = rgb.map(|c| c as f64 / 255.0);
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let d = max - min;
    if d == 0.0 {
        return 0.0;
    }
    let h = if max == r {
        ((g - b) / d).rem_euclid(6.0)
    } else if max == g {
        (b - r) / d + 2.0
    } else {
        (r - g) / d + 4.0
    };
    60.0 * h
}

/// Relative luminance (ITU-R BT.709 weights on linearised sRGB), in [0, 1].
pub fn relative_luminance(rgb: [u8; 3]) -> f64 {
    let lin = |c: u8| {
        let c = c as f64 / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    0.2126 * lin(rgb[0]) + 0.7152 * lin(rgb[1]) + 0.0722 * lin(rgb[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rainbow_endpoints_are_purple_and_red() {
        // HSV(270°, 1, 1) = (127.5, 0, 255) → purple; HSV(0°, 1, 1) = pure red.
        assert_eq!(ColorMap::Rainbow.rgb(0.0), [128, 0, 255]);
        assert_eq!(ColorMap::Rainbow.rgb(1.0), [255, 0, 0]);
        // Halfway: hue 135° (green-cyan side of green).
        let mid = ColorMap::Rainbow.rgb(0.5);
        assert!((hue_deg(mid) - 135.0).abs() < 1.0, "{mid:?}");
        // Clamping outside [0, 1] and NaN.
        assert_eq!(ColorMap::Rainbow.rgb(-3.0), ColorMap::Rainbow.rgb(0.0));
        assert_eq!(ColorMap::Rainbow.rgb(7.0), ColorMap::Rainbow.rgb(1.0));
        assert_eq!(ColorMap::Rainbow.rgb(f64::NAN), ColorMap::Rainbow.rgb(0.0));
    }

    #[test]
    fn rainbow_hue_falls_monotonically_and_linearly() {
        let mut prev = f64::INFINITY;
        for i in 0..=1000 {
            let t = i as f64 / 1000.0;
            let h = hue_deg(ColorMap::Rainbow.rgb(t));
            assert!(h <= prev + 1e-9, "hue rose at t = {t}: {prev} → {h}");
            // 8-bit quantisation of a channel moves the hue by at most 60°/255 ≈ 0.24°.
            let expect = RAINBOW_HUE_LOW_DEG * (1.0 - t);
            assert!(
                (h - expect).abs() < 0.5,
                "t = {t}: hue {h}, expected {expect}"
            );
            prev = h;
        }
    }

    #[test]
    fn viridis_matches_published_anchors_and_gets_lighter() {
        assert_eq!(ColorMap::Viridis.rgb(0.0), [0x44, 0x01, 0x54]);
        assert_eq!(ColorMap::Viridis.rgb(0.5), [0x21, 0x90, 0x8C]);
        assert_eq!(ColorMap::Viridis.rgb(1.0), [0xFD, 0xE7, 0x25]);
        let mut prev = -1.0;
        for i in 0..=200 {
            let l = relative_luminance(ColorMap::Viridis.rgb(i as f64 / 200.0));
            // Non-decreasing between samples (8-bit rounding may repeat a colour) ...
            assert!(l >= prev, "viridis luminance fell at {i}: {prev} → {l}");
            prev = l;
        }
        // ... and strictly increasing from anchor to anchor.
        for k in 0..8 {
            let a = relative_luminance(ColorMap::Viridis.rgb(k as f64 / 8.0));
            let b = relative_luminance(ColorMap::Viridis.rgb((k + 1) as f64 / 8.0));
            assert!(b > a, "anchor {k}: {a} → {b}");
        }
    }

    #[test]
    fn category_colours_are_distinct_and_cycle() {
        for a in 0..CATEGORY_PALETTE.len() {
            for b in 0..a {
                let (p, q) = (category_color(a), category_color(b));
                let d: i32 = (0..3).map(|k| (p[k] as i32 - q[k] as i32).abs()).sum();
                assert!(d > 60, "categories {a} and {b}: {p:?} vs {q:?}");
            }
        }
        assert_eq!(category_color(8), category_color(0));
        assert_eq!(tint([0, 100, 255], 0.5), [128, 178, 255]);
        assert_eq!(tint([10, 20, 30], 0.0), [10, 20, 30]);
    }

    #[test]
    fn hsv_round_trip() {
        for h in (0..360).step_by(7) {
            let rgb = hsv_to_rgb(h as f64, 1.0, 1.0);
            assert!((hue_deg(rgb) - h as f64).abs() < 0.5, "h = {h}: {rgb:?}");
        }
        assert_eq!(hue_deg([90, 90, 90]), 0.0);
    }
}
