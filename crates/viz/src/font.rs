//! The bundled font, registered once with plotters' `ab_glyph` text backend.

use std::sync::Once;

/// DejaVu Sans (Bitstream Vera licence, `fonts/LICENSE-DejaVu.txt`).
static DEJAVU_SANS: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// Family name every style in this crate uses (plotters' default family too).
pub(crate) const FAMILY: &str = "sans-serif";

static REGISTER: Once = Once::new();

/// Registers the bundled font under [`FAMILY`] (idempotent, thread-safe).
pub(crate) fn ensure_font() {
    REGISTER.call_once(|| {
        use plotters::style::FontStyle;
        for style in [
            FontStyle::Normal,
            FontStyle::Bold,
            FontStyle::Italic,
            FontStyle::Oblique,
        ] {
            // The bytes are a valid TTF compiled into the binary; failure is a build bug.
            if plotters::style::register_font(FAMILY, style, DEJAVU_SANS).is_err() {
                panic!("bundled DejaVuSans.ttf failed to parse");
            }
        }
    });
}
