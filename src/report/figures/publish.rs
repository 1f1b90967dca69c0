//! Publication formats made from a figure's SVG: a vector PDF (svg2pdf) and a PNG at a chosen
//! resolution (resvg), both through one usvg tree that reads the SVG with the embedded DejaVu
//! Sans as its sans-serif family. The PDF's text is the glyphs' outlines (exact, scalable, and
//! what journals ask for when they ask fonts to be outlined); the `pdf-fonts` feature embeds
//! it as a font subset instead, so that it can be selected and searched, at the price of the
//! font subsetter in the build (about a quarter of a fresh release build's compile time).

use super::style::FONT_BYTES;
use crate::error::{Error, Result};
use resvg::{tiny_skia, usvg};
use std::path::Path;
use std::sync::{Arc, OnceLock};

/// The font database with the embedded font, built once.
fn fonts() -> Arc<usvg::fontdb::Database> {
    static DB: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    DB.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        db.load_font_data(FONT_BYTES.to_vec());
        db.set_sans_serif_family("DejaVu Sans");
        Arc::new(db)
    })
    .clone()
}

/// The SVG text as a usvg tree.
fn tree(svg: &str, path: &Path) -> Result<usvg::Tree> {
    let opt = usvg::Options {
        fontdb: fonts(),
        font_family: "DejaVu Sans".into(),
        ..usvg::Options::default()
    };
    usvg::Tree::from_str(svg, &opt).map_err(|e| Error::io(path, format!("cannot read figure: {e}")))
}

/// Writes `svg` as a PDF whose page is the SVG's canvas at `ppi` layout pixels per inch.
pub(super) fn write_pdf(svg: &str, ppi: f64, path: &Path) -> Result<()> {
    let t = tree(svg, path)?;
    #[cfg(not(feature = "pdf-fonts"))]
    let t = outlined(&t, path)?;
    let pdf = svg2pdf::to_pdf(
        &t,
        svg2pdf::ConversionOptions::default(),
        svg2pdf::PageOptions { dpi: ppi as f32 },
    )
    .map_err(|e| Error::io(path, format!("cannot write PDF: {e}")))?;
    crate::output::rundir::write_bytes(path, &pdf)
}

/// `t` with every text node replaced by its glyphs' outlines: usvg writes the laid-out tree
/// back as SVG paths, which are read again without fonts.
#[cfg(not(feature = "pdf-fonts"))]
fn outlined(t: &usvg::Tree, path: &Path) -> Result<usvg::Tree> {
    let flat = t.to_string(&usvg::WriteOptions::default());
    usvg::Tree::from_str(&flat, &usvg::Options::default())
        .map_err(|e| Error::io(path, format!("cannot outline the figure's text: {e}")))
}

/// Writes an 8-bit RGB image of `size` (row-major, as plotters' bitmap backend draws it) as PNG.
pub(super) fn write_rgb_png(rgb: &[u8], size: (u32, u32), path: &Path) -> Result<()> {
    let mut bytes = Vec::new();
    let mut enc = png::Encoder::new(&mut bytes, size.0, size.1);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.write_header()
        .and_then(|mut w| w.write_image_data(rgb))
        .map_err(|e| Error::io(path, format!("cannot write PNG: {e}")))?;
    crate::output::rundir::write_bytes(path, &bytes)
}

/// Writes `svg` as a PNG scaled by `scale` (PNG pixels per layout pixel).
pub(super) fn write_png(svg: &str, scale: f64, path: &Path) -> Result<()> {
    let t = tree(svg, path)?;
    let s = scale as f32;
    let size = t.size();
    let (w, h) = (
        (size.width() * s).round().max(1.0) as u32,
        (size.height() * s).round().max(1.0) as u32,
    );
    let mut pm = tiny_skia::Pixmap::new(w, h)
        .ok_or_else(|| Error::io(path, format!("cannot make a {w} x {h} px image")))?;
    pm.fill(tiny_skia::Color::WHITE);
    resvg::render(&t, tiny_skia::Transform::from_scale(s, s), &mut pm.as_mut());
    let png = pm
        .encode_png()
        .map_err(|e| Error::io(path, format!("cannot write PNG: {e}")))?;
    crate::output::rundir::write_bytes(path, &png)
}
