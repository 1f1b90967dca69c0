//! Shared look of every figure: one colour per UAV (the same in every figure), the colours of
//! obstacles, limits and markers, and the embedded font.
//!
//! The font is DejaVu Sans (Bitstream Vera licence, `assets/fonts/DejaVuSans-LICENSE.txt`),
//! compiled into the binary and registered with plotters' ab_glyph text renderer, so PNG and GIF
//! output needs no system fonts. SVG files name the family `sans-serif` and leave the glyphs to the
//! viewer, but plotters still measures text with the embedded font to lay labels out.

use plotters::style::{FontStyle, RGBColor};
use std::sync::Once;

/// The font family every figure uses (registered under this name).
pub const FONT: &str = "sans-serif";

pub(super) static FONT_BYTES: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Registers the embedded font with plotters (idempotent, thread-safe). Every drawing entry point
/// calls it first.
pub fn ensure_fonts() {
    REGISTER.call_once(|| {
        // The bytes are a known-good TrueType file compiled into the binary, so a failure here is a
        // build defect, not bad input.
        if plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_err() {
            panic!("embedded font assets/fonts/DejaVuSans.ttf is not a valid font");
        }
    });
}

/// Text sizes in pixels, chosen for figures about 1000 px wide.
pub mod size {
    /// Figure title.
    pub const TITLE: f64 = 28.0;
    /// Second title line (outcome, controller).
    pub const SUBTITLE: f64 = 21.0;
    /// Axis descriptions (`x [m]`).
    pub const AXIS: f64 = 22.0;
    /// Tick labels.
    pub const TICK: f64 = 18.0;
    /// Legend entries.
    pub const LEGEND: f64 = 19.0;
    /// In-plot annotations (obstacle names, limit names).
    pub const NOTE: f64 = 17.0;
}

/// UAV colours: the colour-blind-safe Okabe-Ito hues (without red and yellow, which are kept
/// for contacts and limits), then Kelly's colours of maximum contrast (reds, near-whites and the
/// ones too close to an earlier entry dropped), so up to 20 UAVs are told apart; beyond, hues
/// on the golden angle.
const UAV_COLORS: [RGBColor; 20] = [
    RGBColor(0x00, 0x72, 0xB2), // blue
    RGBColor(0xE6, 0x9F, 0x00), // orange
    RGBColor(0x00, 0x9E, 0x73), // bluish green
    RGBColor(0xCC, 0x79, 0xA7), // reddish purple
    RGBColor(0x56, 0xB4, 0xE9), // sky blue
    RGBColor(0x8C, 0x56, 0x2D), // brown
    RGBColor(0x44, 0x44, 0x44), // dark grey
    RGBColor(0x7B, 0x3F, 0xC4), // violet
    RGBColor(0x93, 0xAA, 0x00), // vivid yellowish green
    RGBColor(0xF6, 0x76, 0x8E), // strong purplish pink
    RGBColor(0x00, 0x53, 0x8A), // strong blue
    RGBColor(0xCE, 0xA2, 0x62), // greyish yellow
    RGBColor(0x80, 0x3E, 0x75), // strong purple
    RGBColor(0x23, 0x2C, 0x16), // dark olive green
    RGBColor(0xA6, 0xBD, 0xD7), // very light blue
    RGBColor(0xFF, 0x68, 0x00), // vivid orange
    RGBColor(0x00, 0x7D, 0x34), // vivid green
    RGBColor(0x59, 0x33, 0x15), // deep yellowish brown
    RGBColor(0x81, 0x70, 0x66), // medium grey
    RGBColor(0x53, 0x37, 0x7A), // strong violet
];

/// The colour of UAV `i` (0-based) in every figure.
pub fn uav_color(i: usize) -> RGBColor {
    if i < UAV_COLORS.len() {
        return UAV_COLORS[i];
    }
    // Beyond: walk the hue circle by the golden angle (deterministic, distinct enough).
    let h = (i as f64 * 137.508) % 360.0;
    hsv(h, 0.75, 0.75)
}

/// Colours of UAV pairs in the spacing figure (pairs are not UAVs, so they get their own palette,
/// after Paul Tol's "muted" scheme with the pale entries replaced by darker ones for contrast on
/// white).
const PAIR_COLORS: [RGBColor; 12] = [
    RGBColor(0x33, 0x22, 0x88), // indigo
    RGBColor(0x11, 0x77, 0x33), // green
    RGBColor(0xCC, 0x66, 0x77), // rose
    RGBColor(0x44, 0xAA, 0x99), // teal
    RGBColor(0x99, 0x99, 0x33), // olive
    RGBColor(0xDD, 0x99, 0x22), // ochre
    RGBColor(0x88, 0x22, 0x55), // wine
    RGBColor(0xAA, 0x44, 0x99), // purple
    RGBColor(0x66, 0x99, 0xCC), // mid blue
    RGBColor(0x00, 0x55, 0x77), // petrol
    RGBColor(0x88, 0x66, 0x00), // dark ochre
    RGBColor(0x55, 0x22, 0x00), // dark brown
];

/// The colour of link number `q` in the spacing figure (links in row order 1-2, 1-3, ..., 2-3,
/// ...); 12 distinct colours, then repeated.
pub fn pair_color(q: usize) -> RGBColor {
    PAIR_COLORS[q % PAIR_COLORS.len()]
}

/// Obstacle bodies (filled discs).
pub const OBSTACLE: RGBColor = RGBColor(0x3C, 0x3C, 0x3C);
/// The repulsive field radius d0 (ring and light shading).
pub const FIELD: RGBColor = RGBColor(0x80, 0x80, 0x80);
/// Contacts and collisions.
pub const CONTACT: RGBColor = RGBColor(0xD0, 0x10, 0x10);
/// Hard limits (+/- vmax, collision distance).
pub const LIMIT: RGBColor = RGBColor(0xC0, 0x20, 0x20);
/// Reference lines (desired spacing).
pub const REFERENCE: RGBColor = RGBColor(0x30, 0x30, 0x30);
/// Formation links in the animation.
pub const LINK: RGBColor = RGBColor(0xA0, 0xA0, 0xA0);
/// Formation links in the snapshot figure.
pub const SNAPSHOT_LINK: RGBColor = RGBColor(0x30, 0x30, 0x30);
/// The desired shape, ghosted behind a snapshot.
pub const GHOST: RGBColor = RGBColor(0xB4, 0xB4, 0xB4);
/// Grid lines.
pub const GRID: RGBColor = RGBColor(0xE4, 0xE4, 0xE4);
/// Outline of a coloured sweep candidate that failed on some field.
pub const PARTIAL: RGBColor = RGBColor(0x20, 0x20, 0x20);
/// Failed sweep candidates that did not collide (timeout, trap).
pub const FAILED: RGBColor = RGBColor(0x9A, 0x9A, 0x9A);

/// `c` faded towards white (40 % colour, 60 % white), opaque: a path drawn behind snapshots.
pub fn faint(c: RGBColor) -> RGBColor {
    let f = |x: u8| (0.4 * x as f64 + 0.6 * 255.0).round() as u8;
    RGBColor(f(c.0), f(c.1), f(c.2))
}

/// A colour from hue (degrees), saturation and value in [0, 1].
fn hsv(h: f64, s: f64, v: f64) -> RGBColor {
    let c = v * s;
    let hp = h / 60.0;
    let x = c * (1.0 - (hp % 2.0 - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    let q = |f: f64| ((f + m) * 255.0).round().clamp(0.0, 255.0) as u8;
    RGBColor(q(r), q(g), q(b))
}

/// Sequential colour map for the sweep scatter (viridis-like anchors, interpolated linearly):
/// `f = 0` is the worst value (dark purple), `f = 1` the best (yellow).
pub fn sequential(f: f64) -> RGBColor {
    const ANCHORS: [(u8, u8, u8); 6] = [
        (0x44, 0x01, 0x54),
        (0x41, 0x44, 0x87),
        (0x2A, 0x78, 0x8E),
        (0x22, 0xA8, 0x84),
        (0x7A, 0xD1, 0x51),
        (0xFD, 0xE7, 0x25),
    ];
    let f = if f.is_finite() {
        f.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let pos = f * (ANCHORS.len() - 1) as f64;
    let k = (pos.floor() as usize).min(ANCHORS.len() - 2);
    let w = pos - k as f64;
    let (a, b) = (ANCHORS[k], ANCHORS[k + 1]);
    let mix = |p: u8, q: u8| (p as f64 + (q as f64 - p as f64) * w).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// `#RRGGBB` as plotters' SVG backend writes a colour (for tests and tools that read the SVG).
pub fn svg_hex(c: RGBColor) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uav_colors_are_distinct_and_stable() {
        let cs: Vec<_> = (0..20).map(uav_color).collect();
        for i in 0..cs.len() {
            for j in (i + 1)..cs.len() {
                assert_ne!(cs[i], cs[j], "UAV{} and UAV{} share a colour", i + 1, j + 1);
            }
            assert_ne!(cs[i], CONTACT);
            assert_eq!(cs[i], uav_color(i));
        }
    }

    #[test]
    fn sequential_map_runs_dark_to_light() {
        let lum = |c: RGBColor| 0.2126 * c.0 as f64 + 0.7152 * c.1 as f64 + 0.0722 * c.2 as f64;
        let mut prev = -1.0;
        for k in 0..=20 {
            let l = lum(sequential(k as f64 / 20.0));
            assert!(l > prev, "luminance must grow along the map");
            prev = l;
        }
        assert_eq!(sequential(f64::NAN), sequential(0.0));
    }
}
