//! Output files: the format follows the extension, and every file is written atomically
//! (rendered in memory, written to a temporary file in the same directory, then renamed
//! over the destination, so a reader never sees a half-written picture).

use crate::PlotError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// The picture formats, chosen by the path's extension (case-insensitive).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `.png`: 8-bit RGB raster.
    Png,
    /// `.svg`: vector text and lines; raster layers (contour fill, particles) embedded as PNG.
    Svg,
}

impl Format {
    /// The format of `path` from its extension, or [`PlotError::UnsupportedFormat`].
    pub fn from_path(path: &Path) -> Result<Format, PlotError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase());
        match ext.as_deref() {
            Some("png") => Ok(Format::Png),
            Some("svg") => Ok(Format::Svg),
            _ => Err(PlotError::UnsupportedFormat {
                path: path.to_path_buf(),
            }),
        }
    }
}

/// A picture that can draw itself on any plotters backend.
pub(crate) trait Figure {
    /// Draws the whole picture on `root` (the full canvas, white already).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError>;
}

/// Renders `figure` at `size` (px) to `path` in the format of its extension, atomically.
pub(crate) fn write_figure<F: Figure>(
    path: &Path,
    size: (u32, u32),
    figure: &F,
) -> Result<(), PlotError> {
    crate::font::register_fonts();
    let format = Format::from_path(path)?;
    let bytes = match format {
        Format::Png => {
            let mut rgb = vec![255u8; size.0 as usize * size.1 as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
                root.fill(&WHITE)?;
                figure.draw(&root)?;
                root.present()?;
            }
            encode_png(&rgb, size)?
        }
        Format::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
                root.fill(&WHITE)?;
                figure.draw(&root)?;
                root.present()?;
            }
            fix_svg_data_uri(&svg).into_bytes()
        }
    };
    write_atomically(path, &bytes)
}

/// plotters-svg 0.3 writes embedded bitmaps as `href="data:png;base64,…"`, which is not a
/// valid data URI (RFC 2397 needs a MIME type, `image/png`), so browsers may refuse it.
fn fix_svg_data_uri(svg: &str) -> String {
    svg.replace("href=\"data:png;base64,", "href=\"data:image/png;base64,")
}

/// PNG bytes of an 8-bit RGB buffer of `size` (px), row-major from the top-left.
pub(crate) fn encode_png(rgb: &[u8], size: (u32, u32)) -> Result<Vec<u8>, PlotError> {
    use image::ImageEncoder;
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(rgb, size.0, size.1, image::ColorType::Rgb8)
        .map_err(|e| PlotError::Render(format!("PNG encoding: {e}")))?;
    Ok(out)
}

/// Writes `bytes` to a fresh temporary file next to `path`, flushes it to disk and renames
/// it over `path`. On failure the temporary file is removed.
pub(crate) fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), PlotError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let io = |source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    };
    let name = path
        .file_name()
        .ok_or_else(|| io(std::io::Error::other("the path has no file name")))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(
        ".tmp-{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let tmp: PathBuf = path.with_file_name(tmp_name);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(e));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_follows_extension() {
        assert_eq!(
            Format::from_path(Path::new("a/b.png")).unwrap(),
            Format::Png
        );
        assert_eq!(Format::from_path(Path::new("b.SVG")).unwrap(), Format::Svg);
        let e = Format::from_path(Path::new("b.jpg")).unwrap_err();
        assert!(e.to_string().contains("b.jpg") && e.to_string().contains(".png"));
        assert!(Format::from_path(Path::new("noext")).is_err());
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp() {
        let dir = std::env::temp_dir().join(format!("tilth-plot-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("x.svg");
        write_atomically(&p, b"first").unwrap();
        write_atomically(&p, b"second").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"second");
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "temporary files left behind: {names:?}");
        // A missing directory is an I/O error naming the path.
        let bad = dir.join("no/such/dir/y.png");
        let e = write_atomically(&bad, b"z").unwrap_err();
        assert!(e.to_string().contains("no/such/dir"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
