//! Animated GIF from RGB frames of one size (the run's side views over time), small enough to
//! mail or put in a slide: each frame stores only the rectangle that changed since the frame
//! before, and in it the unchanged pixels as transparent (disposal "keep": the frame before
//! shows through), on its own palette of at most 255 colours (exact when the changed pixels
//! have no more, else NeuQuant quantisation, Dekker 1994, through `color_quant`).

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use crate::output::write_atomically;
use crate::PlotError;

/// The palette index of "unchanged" pixels in every frame.
const TRANSPARENT: u8 = 255;

/// NeuQuant sampling factor (1 = best, 30 = fastest); 10 is its authors' recommendation.
const NEUQUANT_SAMPLE: i32 = 10;

/// An animated GIF being encoded in memory: frames of `width × height` RGB pixels, looping
/// forever.
pub struct GifAnimation {
    width: u16,
    height: u16,
    encoder: gif::Encoder<Vec<u8>>,
    /// The RGB picture of the last frame pushed: a pixel that keeps its colour from it is
    /// stored as transparent (the viewer keeps showing its quantised colour of before).
    last: Option<Vec<u8>>,
    frames: usize,
}

impl GifAnimation {
    /// An empty animation of frames `width × height` px (1..=65535 each).
    pub fn new(width: u32, height: u32) -> Result<GifAnimation, PlotError> {
        let dim = |name: &str, v: u32| {
            u16::try_from(v)
                .ok()
                .filter(|&v| v > 0)
                .ok_or_else(|| PlotError::invalid(name, v, "1..=65535 px (the GIF limit)"))
        };
        let (w, h) = (dim("frame width", width)?, dim("frame height", height)?);
        let gif_err = |e: gif::EncodingError| PlotError::Render(format!("GIF encoding: {e}"));
        let mut encoder = gif::Encoder::new(Vec::new(), w, h, &[]).map_err(gif_err)?;
        encoder.set_repeat(gif::Repeat::Infinite).map_err(gif_err)?;
        Ok(GifAnimation {
            width: w,
            height: h,
            encoder,
            last: None,
            frames: 0,
        })
    }

    /// Frames added so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Adds a frame (`3 × width × height` RGB bytes, row-major from the top-left) shown for
    /// `delay_s` seconds (rounded to the GIF's 0.01 s, at least 0.02 s: viewers slow down
    /// shorter delays).
    pub fn push(&mut self, rgb: &[u8], delay_s: f64) -> Result<(), PlotError> {
        let (w, h) = (self.width as usize, self.height as usize);
        if rgb.len() != 3 * w * h {
            return Err(PlotError::invalid(
                "frame (bytes)",
                rgb.len(),
                format!("3 × {w} × {h} (RGB of the animation's size)"),
            ));
        }
        if !(delay_s.is_finite() && delay_s > 0.0) {
            return Err(PlotError::invalid(
                "delay (s)",
                delay_s,
                "a finite time > 0",
            ));
        }
        let delay = (delay_s * 100.0).round().clamp(2.0, u16::MAX as f64) as u16;
        // The rectangle of pixels that differ from the last frame (all of the first frame).
        let differs = |i: usize, j: usize| {
            let k = 3 * (j * w + i);
            self.last
                .as_ref()
                .is_none_or(|s| s[k..k + 3] != rgb[k..k + 3])
        };
        let (mut i0, mut i1, mut j0, mut j1) = (w, 0, h, 0);
        for j in 0..h {
            for i in 0..w {
                if differs(i, j) {
                    (i0, i1, j0, j1) = (i0.min(i), i1.max(i), j0.min(j), j1.max(j));
                }
            }
        }
        if i0 > i1 {
            // Nothing changed: one transparent pixel keeps the frame and its time.
            (i0, i1, j0, j1) = (0, 0, 0, 0);
        }
        let (fw, fh) = (i1 - i0 + 1, j1 - j0 + 1);
        let mut changed = Vec::new(); // RGBA of the changed pixels, for the palette
        for j in j0..=j1 {
            for i in i0..=i1 {
                if differs(i, j) {
                    let k = 3 * (j * w + i);
                    changed.extend_from_slice(&[rgb[k], rgb[k + 1], rgb[k + 2], 255]);
                }
            }
        }
        let palette = Palette::of(&changed);
        let mut buffer = Vec::with_capacity(fw * fh);
        for j in j0..=j1 {
            for i in i0..=i1 {
                let k = 3 * (j * w + i);
                buffer.push(if differs(i, j) {
                    palette.index_of([rgb[k], rgb[k + 1], rgb[k + 2]])
                } else {
                    TRANSPARENT
                });
            }
        }
        match &mut self.last {
            Some(last) => last.copy_from_slice(rgb),
            None => self.last = Some(rgb.to_vec()),
        }
        let mut rgb_palette = palette.rgb;
        rgb_palette.resize(3 * 256, 0);
        let frame = gif::Frame {
            delay,
            dispose: gif::DisposalMethod::Keep,
            transparent: Some(TRANSPARENT),
            left: i0 as u16,
            top: j0 as u16,
            width: fw as u16,
            height: fh as u16,
            palette: Some(rgb_palette),
            buffer: Cow::Owned(buffer),
            ..gif::Frame::default()
        };
        self.encoder
            .write_frame(&frame)
            .map_err(|e| PlotError::Render(format!("GIF encoding: {e}")))?;
        self.frames += 1;
        Ok(())
    }

    /// The GIF file's bytes.
    pub fn finish(self) -> Result<Vec<u8>, PlotError> {
        self.encoder
            .into_inner()
            .map_err(|e| PlotError::Render(format!("GIF encoding: {e}")))
    }
}

/// At most 255 colours (index 255 is the transparent one) and the map to them.
struct Palette {
    rgb: Vec<u8>,
    map: PaletteMap,
}

enum PaletteMap {
    /// Every colour has its own entry.
    Exact(std::collections::HashMap<[u8; 3], u8>),
    /// Quantised.
    Quant(color_quant::NeuQuant),
}

impl Palette {
    /// The palette of `rgba` pixels (alpha 255).
    fn of(rgba: &[u8]) -> Palette {
        let mut exact = std::collections::HashMap::new();
        let mut rgb = Vec::new();
        for p in rgba.chunks_exact(4) {
            let c = [p[0], p[1], p[2]];
            if !exact.contains_key(&c) {
                if exact.len() == TRANSPARENT as usize {
                    let nq =
                        color_quant::NeuQuant::new(NEUQUANT_SAMPLE, TRANSPARENT as usize, rgba);
                    return Palette {
                        rgb: nq.color_map_rgb(),
                        map: PaletteMap::Quant(nq),
                    };
                }
                exact.insert(c, exact.len() as u8);
                rgb.extend_from_slice(&c);
            }
        }
        Palette {
            rgb,
            map: PaletteMap::Exact(exact),
        }
    }

    fn index_of(&self, c: [u8; 3]) -> u8 {
        match &self.map {
            PaletteMap::Exact(m) => m[&c],
            PaletteMap::Quant(nq) => nq.index_of(&[c[0], c[1], c[2], 255]) as u8,
        }
    }
}

/// Writes the PNG pictures `frames` (all of one size) as an animated GIF to `path`
/// (atomically), each shown for `delay_s` and the last for `hold_last_s`; returns the GIF's
/// size (bytes).
pub fn animated_gif_from_pngs(
    path: impl AsRef<Path>,
    frames: &[PathBuf],
    delay_s: f64,
    hold_last_s: f64,
) -> Result<u64, PlotError> {
    let mut anim: Option<GifAnimation> = None;
    for (k, f) in frames.iter().enumerate() {
        let img = image::open(f)
            .map_err(|e| PlotError::Render(format!("reading frame {}: {e}", f.display())))?
            .to_rgb8();
        let a = match &mut anim {
            Some(a) => a,
            None => anim.insert(GifAnimation::new(img.width(), img.height())?),
        };
        if (img.width(), img.height()) != (a.width as u32, a.height as u32) {
            return Err(PlotError::invalid(
                format!("frame {} (px)", f.display()),
                format!("{} × {}", img.width(), img.height()),
                format!("{} × {} like the first frame", a.width, a.height),
            ));
        }
        let last = k + 1 == frames.len();
        a.push(img.as_raw(), if last { hold_last_s } else { delay_s })?;
    }
    let anim = anim.ok_or_else(|| PlotError::invalid("frames", 0, "at least one picture"))?;
    let bytes = anim.finish()?;
    write_atomically(path.as_ref(), &bytes)?;
    Ok(bytes.len() as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Decodes a GIF into its frames as shown (RGB after each frame) and their delays (cs).
    fn shown_frames(bytes: &[u8]) -> (u32, u32, Vec<(Vec<u8>, u16)>) {
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::Indexed);
        let mut d = opts.read_info(bytes).unwrap();
        let (w, h) = (d.width() as usize, d.height() as usize);
        let mut screen = vec![0u8; 3 * w * h];
        let mut out = Vec::new();
        while let Some(f) = d.read_next_frame().unwrap() {
            let pal = f.palette.clone().unwrap();
            for (n, &c) in f.buffer.iter().enumerate() {
                if Some(c) == f.transparent {
                    continue;
                }
                let (i, j) = (
                    f.left as usize + n % f.width as usize,
                    f.top as usize + n / f.width as usize,
                );
                let k = 3 * (j * w + i);
                screen[k..k + 3].copy_from_slice(&pal[3 * c as usize..3 * c as usize + 3]);
            }
            assert_eq!(f.dispose, gif::DisposalMethod::Keep);
            out.push((screen.clone(), f.delay));
        }
        (w as u32, h as u32, out)
    }

    /// A frame of `w × h` px: a grey background with a disc of 200 colours moving right.
    fn frame(w: usize, h: usize, k: usize) -> Vec<u8> {
        let mut c = crate::raster::Canvas::new(w, h, [230, 230, 230]);
        c.fill_disc(20.0 + 10.0 * k as f64, 25.0, 12.0, [200, 40, 10], true);
        c.data
    }

    #[test]
    fn frames_decode_back_to_the_pictures_with_their_delays() {
        let (w, h) = (90, 50);
        let mut a = GifAnimation::new(w as u32, h as u32).unwrap();
        let pics: Vec<Vec<u8>> = (0..4).map(|k| frame(w, h, k)).collect();
        for (k, p) in pics.iter().enumerate() {
            a.push(p, if k == 3 { 1.5 } else { 0.2 }).unwrap();
        }
        // An unchanged frame still counts (one transparent pixel).
        a.push(&pics[3], 0.2).unwrap();
        assert_eq!(a.frames(), 5);
        let bytes = a.finish().unwrap();
        let (dw, dh, shown) = shown_frames(&bytes);
        assert_eq!((dw, dh), (w as u32, h as u32));
        assert_eq!(shown.len(), 5);
        let delays: Vec<u16> = shown.iter().map(|s| s.1).collect();
        assert_eq!(delays, [20, 20, 20, 150, 20]);
        // Each frame has ≤ 255 colours (shading makes fewer here): shown exactly.
        for (k, p) in pics.iter().enumerate() {
            assert_eq!(&shown[k].0, p, "frame {k}");
        }
        assert_eq!(shown[4].0, shown[3].0);
    }

    #[test]
    fn many_colours_are_quantised_close_and_only_changes_are_stored() {
        // A smooth 2-D gradient of 64 × 64 distinct colours, then a small square changed.
        let (w, h) = (128, 128);
        let mut first = vec![0u8; 3 * w * h];
        for j in 0..h {
            for i in 0..w {
                let k = 3 * (j * w + i);
                first[k..k + 3].copy_from_slice(&[(2 * i) as u8, (2 * j) as u8, 128]);
            }
        }
        let mut second = first.clone();
        for j in 40..50 {
            for i in 60..75 {
                let k = 3 * (j * w + i);
                second[k..k + 3].copy_from_slice(&[0, 0, 0]);
            }
        }
        let mut a = GifAnimation::new(w as u32, h as u32).unwrap();
        a.push(&first, 0.1).unwrap();
        a.push(&second, 0.1).unwrap();
        let bytes = a.finish().unwrap();
        let mut d = gif::DecodeOptions::new().read_info(&bytes[..]).unwrap();
        let f0 = d.read_next_frame().unwrap().unwrap().clone();
        assert_eq!((f0.left, f0.top, f0.width, f0.height), (0, 0, 128, 128));
        let f1 = d.read_next_frame().unwrap().unwrap().clone();
        assert_eq!((f1.left, f1.top, f1.width, f1.height), (60, 40, 15, 10));
        assert!(d.read_next_frame().unwrap().is_none());
        let (_, _, shown) = shown_frames(&bytes);
        let err: Vec<i32> = shown[0]
            .0
            .iter()
            .zip(&first)
            .map(|(a, b)| (*a as i32 - *b as i32).abs())
            .collect();
        let worst = *err.iter().max().unwrap();
        let mean = err.iter().sum::<i32>() as f64 / err.len() as f64;
        // 16 384 colours of a plane of the RGB cube (spacing 2 in R and G) on 255 entries: a
        // 16 × 16 lattice of them would be 16 levels apart, ≤ 8 off per channel, ≈ 3 on average.
        assert!(
            worst <= 48 && mean <= 6.0,
            "channel error: largest {worst}, mean {mean}"
        );
        assert!(shown[1].0[3 * (45 * w + 70)..][..3] == [0, 0, 0]);
    }

    #[test]
    fn wrong_sizes_are_named() {
        let mut a = GifAnimation::new(10, 10).unwrap();
        let e = a.push(&[0; 30], 0.1).unwrap_err().to_string();
        assert!(e.contains("frame (bytes)"), "{e}");
        assert!(GifAnimation::new(0, 10).is_err());
        assert!(GifAnimation::new(70_000, 10).is_err());
        let e = animated_gif_from_pngs("x.gif", &[], 0.1, 1.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("at least one picture"), "{e}");
    }
}
