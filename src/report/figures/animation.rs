//! The animated formation flight (GIF): obstacles with their fields, the trails so far, the
//! graph's links, the UAV bodies to scale and the UAVs in ESCAPE, one frame per sampled step.
//!
//! Frames are drawn into an RGB buffer and encoded here rather than by plotters' GIF backend,
//! which quantises every frame to its own palette and stores it whole: one global palette (the
//! colours of the first and last frame, which hold every colour the drawing uses), frames that
//! store only the rectangle that changed (unchanged pixels transparent), and one long last
//! frame make the file an order of magnitude smaller.

use super::frame::{curve, frame, thin, uav_rows, DrawResult, Glyph};
use super::inputs::Flight;
use super::layout::{Ctx, Legend};
use super::map::map_fit;
use super::map::{body_px, draw_obstacles, map_chart, tolerance_px};
use super::options::Page;
use super::style;
use crate::control::Mode;
use crate::error::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::HashMap;
use std::path::Path;

/// Canvas size in pixels.
const SIZE: (u32, u32) = (720, 660);
/// At most this many distinct frames (the run is sampled evenly).
const MAX_FRAMES: usize = 60;
/// Delay between frames (1/100 s).
const FRAME_DELAY_CS: u16 = 10;
/// How long the last frame stays on screen (1/100 s), so the final formation can be read.
const HOLD_CS: u16 = 200;

/// Writes an animated GIF of the formation flying: obstacles with their fields, the trails so
/// far, the formation links of the graph, the UAV bodies (to scale, at least 3 px, so they do not
/// hide the links), and a ring around every UAV that is in ESCAPE.
pub fn animation(path: &Path, f: &Flight) -> Result<()> {
    style::ensure_fonts();
    let steps = f.trace.steps();
    if steps == 0 {
        return Err(Error::Usage("cannot animate an empty trace".into()));
    }
    let stride = steps.div_ceil(MAX_FRAMES).max(1);
    let mut frames: Vec<usize> = (0..steps).step_by(stride).collect();
    if *frames.last().unwrap_or(&0) != steps - 1 {
        frames.push(steps - 1);
    }
    let err = |e: &dyn std::fmt::Display| Error::io(path, format!("cannot write GIF: {e}"));
    let render = |k: usize| -> Result<Vec<u8>> {
        let mut buf = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
            draw_frame(&root, f, k).map_err(|e| err(&e))?;
            root.present().map_err(|e| err(&e))?;
        }
        Ok(buf)
    };
    let first = render(frames[0])?;
    let last = render(steps - 1)?;
    let mut palette = Palette::of(&[&first, &last]);

    // Encoded in memory and written atomically: a full disk leaves no torn GIF, and the
    // trailer the encoder writes on drop cannot fail unseen.
    let mut bytes = Vec::new();
    let mut enc = gif::Encoder::new(&mut bytes, SIZE.0 as u16, SIZE.1 as u16, &palette.rgb)
        .map_err(|e| err(&e))?;
    enc.set_repeat(gif::Repeat::Infinite).map_err(|e| err(&e))?;
    let mut prev: Option<Vec<u8>> = None;
    for (q, &k) in frames.iter().enumerate() {
        let img = match q {
            0 => first.clone(),
            _ if k == steps - 1 => last.clone(),
            _ => render(k)?,
        };
        let delay = if q + 1 == frames.len() {
            HOLD_CS
        } else {
            FRAME_DELAY_CS
        };
        let frame = palette.frame(&img, prev.as_deref(), delay);
        enc.write_frame(&frame).map_err(|e| err(&e))?;
        prev = Some(img);
    }
    drop(enc);
    crate::output::rundir::write_bytes(path, &bytes)
}

/// One global palette of at most 255 colours plus a transparent entry.
struct Palette {
    /// `r, g, b` per entry.
    rgb: Vec<u8>,
    /// Palette index of every colour seen so far (the nearest entry for colours not in it).
    index: HashMap<[u8; 3], u8>,
    transparent: u8,
}

impl Palette {
    /// The 255 most frequent colours of `images` (RGB buffers), ties broken by colour value so
    /// the palette is deterministic.
    fn of(images: &[&[u8]]) -> Self {
        let mut count: HashMap<[u8; 3], u64> = HashMap::new();
        for img in images {
            for p in img.chunks_exact(3) {
                *count.entry([p[0], p[1], p[2]]).or_default() += 1;
            }
        }
        let mut colours: Vec<([u8; 3], u64)> = count.into_iter().collect();
        colours.sort_unstable_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        colours.truncate(255);
        let mut rgb: Vec<u8> = colours.iter().flat_map(|c| c.0).collect();
        let transparent = colours.len() as u8;
        rgb.extend([0, 0, 0]);
        let index = colours
            .iter()
            .enumerate()
            .map(|(i, c)| (c.0, i as u8))
            .collect();
        Self {
            rgb,
            index,
            transparent,
        }
    }

    /// The palette index of colour `c`: its own entry, else the nearest one (squared RGB
    /// distance, lowest index on a tie).
    fn lookup(&mut self, c: [u8; 3]) -> u8 {
        if let Some(&i) = self.index.get(&c) {
            return i;
        }
        let d = |e: &[u8]| -> i32 {
            (0..3)
                .map(|a| (e[a] as i32 - c[a] as i32).pow(2))
                .sum::<i32>()
        };
        let n = self.transparent as usize;
        let best = (0..n)
            .min_by_key(|&i| (d(&self.rgb[3 * i..3 * i + 3]), i))
            .unwrap_or(0) as u8;
        self.index.insert(c, best);
        best
    }

    /// The GIF frame of `img`: the whole image, or with `prev` only the rectangle that differs
    /// from it, unchanged pixels transparent.
    fn frame(&mut self, img: &[u8], prev: Option<&[u8]>, delay: u16) -> gif::Frame<'static> {
        let (w, h) = (SIZE.0 as usize, SIZE.1 as usize);
        let px = |b: &[u8], x: usize, y: usize| -> [u8; 3] {
            let o = 3 * (y * w + x);
            [b[o], b[o + 1], b[o + 2]]
        };
        let (mut x0, mut y0, mut x1, mut y1) = (0, 0, w - 1, h - 1);
        if let Some(p) = prev {
            let changed = |x: usize, y: usize| px(img, x, y) != px(p, x, y);
            let mut any = false;
            (x0, y0, x1, y1) = (w, h, 0, 0);
            for y in 0..h {
                for x in 0..w {
                    if changed(x, y) {
                        any = true;
                        x0 = x0.min(x);
                        x1 = x1.max(x);
                        y0 = y0.min(y);
                        y1 = y1.max(y);
                    }
                }
            }
            if !any {
                (x0, y0, x1, y1) = (0, 0, 0, 0);
            }
        }
        let mut buf = Vec::with_capacity((x1 - x0 + 1) * (y1 - y0 + 1));
        for y in y0..=y1 {
            for x in x0..=x1 {
                let c = px(img, x, y);
                let same = prev.is_some_and(|p| px(p, x, y) == c);
                buf.push(if same {
                    self.transparent
                } else {
                    self.lookup(c)
                });
            }
        }
        gif::Frame {
            delay,
            dispose: gif::DisposalMethod::Keep,
            transparent: prev.map(|_| self.transparent),
            left: x0 as u16,
            top: y0 as u16,
            width: (x1 - x0 + 1) as u16,
            height: (y1 - y0 + 1) as u16,
            buffer: std::borrow::Cow::Owned(buf),
            ..gif::Frame::default()
        }
    }
}

/// The frame of step `k`.
fn draw_frame<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, f: &Flight, k: usize) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let n = f.scenario.n();
    let t = f.trace.at(k, 0).t;
    let page = Page {
        legend: super::options::LegendPlace::Right,
        ..Page::default()
    };
    let ctx = Ctx {
        raster: true,
        page: &page,
        stem: "formation",
    };
    let mut rows = uav_rows(n, Glyph::Disc);
    rows.push((Glyph::Ring(BLACK), "ESCAPE".into()));
    rows.push((Glyph::Line(style::SNAPSHOT_LINK), "link".into()));
    let framed = frame(
        root,
        &ctx,
        &f.title(),
        &format!("t = {t:.2} s"),
        &Legend::new("", rows),
        map_fit(f, &ctx),
    )?;
    let (mut chart, ppm) = map_chart(&framed.plot, f, &ctx, 16.0, 18.0)?;
    draw_obstacles(&mut chart, f, ppm, None, &[t])?;
    let tol_px = tolerance_px(f, ppm);
    for (i, u) in f.scenario.uavs.iter().enumerate() {
        chart.draw_series(std::iter::once(Circle::new(
            (u.target[0], u.target[1]),
            tol_px,
            style::uav_color(i).stroke_width(2),
        )))?;
    }
    for i in 0..n {
        curve(
            &mut chart,
            &thin(f.path(i).take(k + 1), ppm, ppm, 2.0),
            style::faint(style::uav_color(i)),
            2,
            true,
        )?;
    }
    for i in 0..n {
        for j in f.scenario.graph.neighbours(i).filter(|&j| j > i) {
            let (a, b) = (f.trace.at(k, i).x, f.trace.at(k, j).x);
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(a[0], a[1]), (b[0], b[1])],
                style::SNAPSHOT_LINK.stroke_width(1),
            )))?;
        }
    }
    let r = body_px(f, ppm);
    for i in 0..n {
        let s = f.trace.at(k, i);
        let p = (s.x[0], s.x[1]);
        if s.mode == Mode::Escape {
            chart.draw_series(std::iter::once(Circle::new(
                p,
                r + 5,
                BLACK.stroke_width(2),
            )))?;
        }
        chart.draw_series(std::iter::once(Circle::new(
            p,
            r,
            style::uav_color(i).filled(),
        )))?;
    }
    framed.draw_legend()?;
    Ok(())
}
