//! The embedded font (DejaVu Sans, regular and bold; licence in `assets/LICENSE-DejaVu.txt`).
//!
//! plotters' `ab_glyph` feature looks fonts up by family name in a registry filled at run
//! time; we register the embedded bytes once, so no system font library is needed. The
//! bitmap backend rasterises glyphs from these bytes; the SVG backend uses them to measure
//! text and writes the family name below into `font-family` (a CSS list, so a viewer
//! without DejaVu falls back to its own sans-serif).

use plotters::style::{FontDesc, FontFamily, FontStyle, IntoFont, TextStyle};
use std::sync::Once;

/// The family name under which the embedded font is registered (also a valid CSS
/// `font-family` list).
pub const FONT_FAMILY: &str = "DejaVu Sans, sans-serif";

static REGULAR: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static BOLD: &[u8] = include_bytes!("../assets/DejaVuSans-Bold.ttf");
static REGISTER: Once = Once::new();

/// Registers the embedded font with plotters (idempotent, thread-safe). Every chart
/// calls this before drawing.
pub fn register_fonts() {
    REGISTER.call_once(|| {
        // The bytes are a known-good TrueType file, shipped with the crate; failure here
        // would be a packaging bug, caught by every test.
        // Also under plotters' default family "sans-serif", so any text left at the
        // default style still finds a font.
        let mut ok = true;
        for family in [FONT_FAMILY, "sans-serif"] {
            ok &= plotters::style::register_font(family, FontStyle::Normal, REGULAR).is_ok();
            ok &= plotters::style::register_font(family, FontStyle::Bold, BOLD).is_ok();
        }
        assert!(ok, "embedded DejaVu font failed to parse");
    });
}

/// Regular text style of `size` px.
pub(crate) fn text(size: f64) -> TextStyle<'static> {
    (FONT_FAMILY, size).into_font().into()
}

/// Bold text style of `size` px. (Built with `FontDesc::new`: plotters 0.3's
/// `FontDesc::style` keeps the regular face's glyphs and changes only the SVG attribute.)
pub(crate) fn bold(size: f64) -> TextStyle<'static> {
    FontDesc::new(FontFamily::Name(FONT_FAMILY), size, FontStyle::Bold).into()
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::prelude::*;

    /// Dark pixels of `text` drawn in `style` on a white 300 × 60 bitmap.
    fn ink(text: &str, style: &TextStyle) -> usize {
        let mut buf = vec![255u8; 300 * 60 * 3];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (300, 60)).into_drawing_area();
            root.draw_text(text, style, (5, 10)).unwrap();
            root.present().unwrap();
        }
        buf.chunks(3).filter(|p| p[0] < 128).count()
    }

    #[test]
    fn embedded_regular_and_bold_faces_render() {
        register_fonts();
        register_fonts(); // idempotent
        let regular = ink("Adhered mass", &text(26.0));
        let bold = ink("Adhered mass", &bold(26.0));
        // About 12 glyphs of ~20 px height: hundreds of dark pixels; bold strokes are wider.
        assert!(regular > 300, "regular face drew {regular} px");
        assert!(
            bold as f64 > 1.2 * regular as f64,
            "bold {bold} px vs regular {regular} px"
        );
        // The default family also resolves.
        assert!(ink("x", &("sans-serif", 26.0).into_font().into()) > 20);
    }
}
