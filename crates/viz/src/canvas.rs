//! An RGB8 buffer drawn by plotters, saved as PNG or appended to a GIF.

use crate::error::VizError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// A drawing area over an in-memory RGB buffer.
pub(crate) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Result of drawing code: any plotters error, stringified at the boundary.
pub(crate) type DrawResult<T> = Result<T, Box<dyn std::error::Error + Send + Sync>>;

/// Checks a picture size.
pub(crate) fn check_size(width: u32, height: u32) -> Result<(), VizError> {
    if width == 0 || height == 0 || width > 16384 || height > 16384 {
        return Err(VizError::Invalid(format!(
            "picture size {width}x{height} (each side 1..=16384)"
        )));
    }
    Ok(())
}

/// Draws with `f` into a fresh white `width` x `height` RGB8 buffer.
pub(crate) fn draw_rgb<T>(
    width: u32,
    height: u32,
    target: &str,
    f: impl FnOnce(&Area<'_>) -> DrawResult<T>,
) -> Result<(Vec<u8>, T), VizError> {
    check_size(width, height)?;
    crate::font::ensure_font();
    let mut buf = vec![255u8; width as usize * height as usize * 3];
    let out = {
        let area = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        let out = f(&area).map_err(|e| draw_err(target, e))?;
        area.present().map_err(|e| draw_err(target, e))?;
        out
    };
    Ok((buf, out))
}

pub(crate) fn draw_err(target: &str, e: impl std::fmt::Display) -> VizError {
    VizError::Draw {
        target: target.to_string(),
        message: e.to_string(),
    }
}

/// Checks that `out` ends in `ext` and that a file can be created there.
pub(crate) fn prepare_output(out: &Path, ext: &str) -> Result<(), VizError> {
    let ok = out
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext));
    if !ok {
        return Err(VizError::Invalid(format!(
            "{} must have a .{ext} extension",
            out.display()
        )));
    }
    std::fs::File::create(out).map_err(|source| VizError::Io {
        path: out.to_path_buf(),
        source,
    })?;
    Ok(())
}

/// Writes an RGB8 buffer as a PNG at `out`.
pub(crate) fn save_png(buf: &[u8], width: u32, height: u32, out: &Path) -> Result<(), VizError> {
    prepare_output(out, "png")?;
    let target = out.display().to_string();
    let mut backend = BitMapBackend::new(out, (width, height));
    backend
        .blit_bitmap((0, 0), (width, height), buf)
        .map_err(|e| draw_err(&target, e))?;
    backend.present().map_err(|e| draw_err(&target, e))?;
    Ok(())
}

/// Text style in the bundled font.
pub(crate) fn text_style(px: f64) -> TextStyle<'static> {
    (crate::font::FAMILY, px)
        .into_font()
        .color(&crate::palette::TEXT)
}
