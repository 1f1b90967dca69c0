//! The figures show what they claim: read back the SVG elements, decode the PNG and GIF, and
//! compare two runs byte for byte.

use crate::support::read_text as read;
use swarmfield::control::Mode;
use swarmfield::report::figures::style;
use swarmfield::report::figures::{self, ContactMark, Flight, Sweep};
use swarmfield::study::fly_traced;
use swarmfield::{Preset, Scenario};

/// One SVG element: its tag and attributes.
#[derive(Debug)]
struct El {
    tag: String,
    attrs: Vec<(String, String)>,
}

impl El {
    fn get(&self, k: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(a, _)| a == k)
            .map(|(_, v)| v.as_str())
    }
    fn num(&self, k: &str) -> f64 {
        self.get(k).and_then(|v| v.parse().ok()).unwrap_or(f64::NAN)
    }
    fn points(&self) -> Vec<(f64, f64)> {
        self.get("points")
            .unwrap_or("")
            .split_whitespace()
            .filter_map(|p| {
                let (x, y) = p.split_once(',')?;
                Some((x.parse().ok()?, y.parse().ok()?))
            })
            .collect()
    }
}

/// Parses the flat element list plotters writes (no nesting we care about).
fn elements(svg: &str) -> Vec<El> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(p) = rest.find('<') {
        rest = &rest[p + 1..];
        let end = rest.find('>').expect("unterminated tag");
        let body = &rest[..end];
        rest = &rest[end + 1..];
        if body.starts_with('/') || body.starts_with('?') {
            continue;
        }
        let tag: String = body
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric())
            .collect();
        let mut attrs = Vec::new();
        let mut s = &body[tag.len()..];
        while let Some(eq) = s.find("=\"") {
            let key = s[..eq].trim().to_string();
            let after = &s[eq + 2..];
            let close = after.find('"').expect("unterminated attribute");
            attrs.push((key, after[..close].to_string()));
            s = &after[close + 1..];
        }
        out.push(El { tag, attrs });
    }
    out
}

fn fly(
    p: Preset,
) -> (
    Scenario,
    swarmfield::sim::EpisodeSummary,
    swarmfield::output::trace::Trace,
) {
    let sc = Scenario::default_paper().with_preset(p);
    let (s, t) = fly_traced(&sc).expect("flight");
    (sc, s, t)
}

/// Long polylines (data curves, not legend glyphs or dashes) of colour `c`.
fn curves<'a>(els: &'a [El], c: &str) -> Vec<&'a El> {
    els.iter()
        .filter(|e| e.tag == "polyline" && e.get("stroke") == Some(c) && e.points().len() > 20)
        .collect()
}

#[test]
fn path_map_svg_has_one_curve_per_uav_and_a_disc_and_ring_per_obstacle() {
    let (sc, s, trace) = fly(Preset::IapfOptimal);
    let dir = tempfile::tempdir().unwrap();
    figures::path_map(dir.path(), &Flight::new(&sc, &trace, &s)).unwrap();
    let els = elements(&read(&dir.path().join("path_map.svg")));

    for i in 0..sc.n() {
        let c = curves(&els, &style::svg_hex(style::uav_color(i)));
        assert_eq!(
            c.len(),
            1,
            "UAV{} must have exactly one trajectory polyline",
            i + 1
        );
    }
    // Field rings: FIELD-coloured outlines larger than the legend glyph; bodies: OBSTACLE discs.
    let rings: Vec<&El> = els
        .iter()
        .filter(|e| {
            e.tag == "circle"
                && e.get("stroke") == Some(&style::svg_hex(style::FIELD))
                && e.num("r") > 20.0
        })
        .collect();
    let bodies: Vec<&El> = els
        .iter()
        .filter(|e| e.tag == "circle" && e.get("fill") == Some(&style::svg_hex(style::OBSTACLE)))
        .collect();
    assert_eq!(rings.len(), sc.obstacles.len(), "one d0 ring per obstacle");
    // Bodies on the map (the legend adds one more glyph of the same colour).
    let on_map: Vec<&El> = bodies
        .iter()
        .copied()
        .filter(|b| {
            rings
                .iter()
                .any(|r| r.num("cx") == b.num("cx") && r.num("cy") == b.num("cy"))
        })
        .collect();
    assert_eq!(
        on_map.len(),
        sc.obstacles.len(),
        "one body per obstacle, centred in its ring"
    );
    // Equal aspect and true scale: ring radius / body radius = d0 / r, and the pixel distance
    // between the two centres matches the metres between them.
    let px_per_m = rings[0].num("r") / sc.phys.d0;
    for (b, o) in on_map.iter().zip(&sc.obstacles) {
        assert!(
            (b.num("r") - o.radius * px_per_m).abs() <= 1.0,
            "body radius {} px",
            b.num("r")
        );
    }
    let (a, b) = (&sc.obstacles[0].center, &sc.obstacles[1].center);
    let dx = (rings[1].num("cx") - rings[0].num("cx")) / px_per_m;
    let dy = -(rings[1].num("cy") - rings[0].num("cy")) / px_per_m;
    assert!(
        (dx - (b[0] - a[0])).abs() < 0.1 && (dy - (b[1] - a[1])).abs() < 0.1,
        "obstacle offset ({dx}, {dy}) m"
    );

    // ESCAPE markers: a UAV that never entered ESCAPE has no triangle of its colour.
    for i in 0..sc.n() {
        let entered = (0..trace.steps()).any(|k| trace.at(k, i).mode == Mode::Escape);
        let tri = els
            .iter()
            .filter(|e| {
                e.tag == "polygon" && e.get("fill") == Some(&style::svg_hex(style::uav_color(i)))
            })
            .count();
        assert_eq!(
            entered,
            tri > 0,
            "UAV{}: entered ESCAPE = {entered}, triangles = {tri}",
            i + 1
        );
    }
    assert!(
        s.escape_uavs().contains(&0),
        "UAV1 enters ESCAPE at obstacle 1 (docs/model.md 7)"
    );

    let text = read(&dir.path().join("path_map.svg"));
    for label in [
        "x [m]",
        "y [m]",
        "UAV1",
        "UAV4",
        "obstacle 1",
        "field d0 = 5 m",
    ] {
        assert!(text.contains(label), "path map lacks `{label}`");
    }
}

/// Lines drawn in the contact colour (each contact cross is two lines).
fn contact_lines(svg: &str) -> usize {
    elements(svg)
        .iter()
        .filter(|e| e.tag == "line" && e.get("stroke") == Some(&style::svg_hex(style::CONTACT)))
        .count()
}

#[test]
fn contacts_are_marked_from_the_run_and_from_an_extra_record() {
    let dir = tempfile::tempdir().unwrap();
    let (sc, s, t) = fly(Preset::IapfOptimal);
    assert!(s.collision.is_none());
    figures::path_map(dir.path(), &Flight::new(&sc, &t, &s)).unwrap();
    let clean = contact_lines(&read(&dir.path().join("path_map.svg")));

    let extra = [ContactMark {
        t: 5.0,
        pos: [3.0, 1.0],
        what: "UAV2 - UAV3".into(),
    }];
    figures::path_map(dir.path(), &Flight::new(&sc, &t, &s).with_contacts(&extra)).unwrap();
    let svg = read(&dir.path().join("path_map.svg"));
    assert_eq!(
        contact_lines(&svg),
        clean + 2,
        "one cross for the extra contact"
    );
    assert!(
        svg.contains("5.00 s: UAV2 - UAV3"),
        "the legend lists the contact"
    );

    let (sc, s, t) = fly(Preset::Apf);
    let c = s
        .collision
        .expect("conventional APF collides at obstacle 1");
    figures::path_map(dir.path(), &Flight::new(&sc, &t, &s)).unwrap();
    let svg = read(&dir.path().join("path_map.svg"));
    assert_eq!(
        contact_lines(&svg),
        clean + 2,
        "the run's own collision is marked"
    );
    assert!(svg.contains(&format!("UAV{} - obstacle {}", c.uav + 1, c.other + 1)));
}

#[test]
fn velocity_curves_stay_between_the_vmax_lines() {
    let (sc, s, t) = fly(Preset::IapfOptimal);
    let dir = tempfile::tempdir().unwrap();
    figures::velocity(dir.path(), &Flight::new(&sc, &t, &s)).unwrap();
    let els = elements(&read(&dir.path().join("velocity.svg")));
    // The dashed limit lines: four heights, +vmax and -vmax in each panel, each made of many
    // dashes across the time axis (the legend glyph has only three).
    let mut heights: Vec<(f64, usize)> = Vec::new();
    for e in els
        .iter()
        .filter(|e| e.tag == "polyline" && e.get("stroke") == Some(&style::svg_hex(style::LIMIT)))
    {
        for p in e.points() {
            match heights.iter_mut().find(|h| h.0 == p.1) {
                Some(h) => h.1 += 1,
                None => heights.push((p.1, 1)),
            }
        }
    }
    let mut ys: Vec<f64> = heights.iter().filter(|h| h.1 >= 20).map(|h| h.0).collect();
    ys.sort_by(|a, b| a.total_cmp(b));
    assert_eq!(ys.len(), 4, "+/- vmax in two panels, got heights {ys:?}");
    for i in 0..sc.n() {
        let c = curves(&els, &style::svg_hex(style::uav_color(i)));
        assert_eq!(c.len(), 2, "UAV{}: one vx and one vy curve", i + 1);
        for (panel, curve) in c.iter().enumerate() {
            let (top, bottom) = (ys[2 * panel], ys[2 * panel + 1]);
            for p in curve.points() {
                assert!(
                    p.1 >= top - 1.0 && p.1 <= bottom + 1.0,
                    "UAV{} panel {panel}: y = {} outside [{top}, {bottom}]",
                    i + 1,
                    p.1
                );
            }
        }
    }
    // The speed limit is reached somewhere (otherwise this check would be vacuous).
    assert!((s.peak_axis_speed - sc.phys.vmax).abs() < 1e-9);
}

#[test]
fn spacing_has_every_pair_and_the_reference_levels() {
    let (sc, s, t) = fly(Preset::IapfNonoptimal);
    let dir = tempfile::tempdir().unwrap();
    figures::spacing(dir.path(), &Flight::new(&sc, &t, &s)).unwrap();
    let svg = read(&dir.path().join("spacing.svg"));
    let els = elements(&svg);
    let n = sc.n();
    let pairs = n * (n - 1) / 2;
    let long = (0..pairs)
        .map(|q| curves(&els, &style::svg_hex(style::pair_color(q))).len())
        .sum::<usize>();
    assert_eq!(long, pairs, "one curve per pair");
    for label in [
        "UAV1-UAV2",
        "UAV3-UAV4",
        "desired spacing",
        "1, 1.414 m",
        "collision 0.1 m",
        "time t [s]",
    ] {
        assert!(svg.contains(label), "spacing figure lacks `{label}`");
    }
    // The collision level is a horizontal line below every pair curve (nobody collided).
    let width = |e: &El| {
        e.points()
            .iter()
            .map(|p| p.0)
            .fold(f64::NEG_INFINITY, f64::max)
            - e.points()[0].0
    };
    let coll = els
        .iter()
        .filter(|e| e.tag == "polyline" && e.get("stroke") == Some(&style::svg_hex(style::LIMIT)))
        .max_by(|a, b| width(a).total_cmp(&width(b)))
        .expect("collision line");
    let y_coll = coll.points()[0].1;
    for q in 0..pairs {
        for c in curves(&els, &style::svg_hex(style::pair_color(q))) {
            assert!(
                c.points().iter().all(|p| p.1 < y_coll),
                "pair {q} drawn below the collision line"
            );
        }
    }
}

fn decode_png(p: &std::path::Path) -> (u32, u32, Vec<u8>, png::ColorType) {
    let dec = png::Decoder::new(std::fs::File::open(p).unwrap());
    let mut r = dec
        .read_info()
        .unwrap_or_else(|e| panic!("{}: not a PNG: {e}", p.display()));
    let mut buf = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf, info.color_type)
}

#[test]
fn run_plot_writes_decodable_png_and_gif_with_uav_colours() {
    let (sc, s, t) = fly(Preset::IapfOptimal);
    let dir = tempfile::tempdir().unwrap();
    let files = figures::flight_figures(dir.path(), &Flight::new(&sc, &t, &s), true).unwrap();
    assert_eq!(files.len(), 7, "3 x (SVG + PNG) + GIF");
    for p in files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
    {
        let (w, h, px, ct) = decode_png(p);
        assert!(w >= 800 && h >= 600, "{}: {w}x{h}", p.display());
        assert_eq!(ct, png::ColorType::Rgb);
        // Curves are drawn in their exact colour: UAV colours, or pair colours in the spacing plot.
        let spacing = p.file_stem().is_some_and(|s| s == "spacing");
        let n = sc.n();
        let colours: Vec<_> = if spacing {
            (0..n * (n - 1) / 2).map(style::pair_color).collect()
        } else {
            (0..n).map(style::uav_color).collect()
        };
        for (q, c) in colours.iter().enumerate() {
            let found = px.chunks(3).any(|x| x == [c.0, c.1, c.2]);
            assert!(
                found,
                "{}: no pixel in colour {q} ({})",
                p.display(),
                style::svg_hex(*c)
            );
        }
        let white = px.chunks(3).filter(|q| *q == [255, 255, 255]).count();
        assert!(white < px.len() / 3, "{}: almost blank", p.display());
    }
    let gif = dir.path().join(figures::ANIMATION);
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut d = opts
        .read_info(std::fs::File::open(&gif).unwrap())
        .expect("valid GIF");
    let mut frames = Vec::new();
    while let Some(f) = d.read_next_frame().unwrap() {
        frames.push(f.buffer.to_vec());
    }
    assert!(frames.len() >= 20, "{} frames", frames.len());
    assert_ne!(frames[0], frames[frames.len() / 2], "the formation moves");
    assert_eq!(
        frames[frames.len() - 1],
        frames[frames.len() - 2],
        "the last frame is held"
    );
}

#[test]
fn figures_are_byte_identical_across_runs() {
    let (sc, s, t) = fly(Preset::IapfOptimal);
    let f = Flight::new(&sc, &t, &s);
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let fa = figures::flight_figures(a.path(), &f, true).unwrap();
    let fb = figures::flight_figures(b.path(), &f, true).unwrap();
    for (pa, pb) in fa.iter().zip(&fb) {
        assert_eq!(
            std::fs::read(pa).unwrap(),
            std::fs::read(pb).unwrap(),
            "{} differs between runs",
            pa.display()
        );
    }
}

#[test]
fn sweep_scatter_marks_winner_collisions_and_failures() {
    let pts: Vec<(f64, f64, f64, bool)> = (0..30)
        .map(|k| {
            let (wp, wv) = (0.5 + 0.15 * k as f64, 0.5 + (k * 7 % 30) as f64 * 0.3);
            match k % 5 {
                0 => (wp, wv, f64::NEG_INFINITY, true),
                1 => (wp, wv, f64::NEG_INFINITY, false),
                _ => (wp, wv, -2.0 - 0.05 * k as f64, false),
            }
        })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let s = Sweep {
        points: &pts,
        winner: Some(2),
        reference: Some((2.0, 4.0, "HJB (2, 4)")),
        title: "RSHO sweep",
    };
    let files = figures::sweep_scatter(dir.path(), &s).unwrap();
    assert_eq!(files.len(), 2);
    let svg = read(&dir.path().join("sweep_scatter.svg"));
    let els = elements(&svg);
    let collided = pts.iter().filter(|p| p.3).count();
    let failed = pts.iter().filter(|p| !p.2.is_finite() && !p.3).count();
    // Crosses are two lines each; the legend adds one cross and one grey ring.
    assert_eq!(contact_lines(&svg), 2 * (collided + 1));
    let grey = els
        .iter()
        .filter(|e| e.tag == "circle" && e.get("stroke") == Some(&style::svg_hex(style::FAILED)))
        .count();
    assert_eq!(grey, failed + 1);
    // The best finite candidate gets the top colour of the map, the worst the bottom one.
    let best = style::svg_hex(style::sequential(1.0));
    let worst = style::svg_hex(style::sequential(0.0));
    let filled = |c: &str| {
        els.iter()
            .filter(|e| e.tag == "circle" && e.get("fill") == Some(c))
            .count()
    };
    assert!(filled(&best) >= 1 && filled(&worst) >= 1);
    assert!(
        svg.contains("wp = 0.8, wv = 4.7"),
        "the legend names the winner (candidate 2)"
    );
    assert!(
        svg.contains("HJB (2, 4)")
            && svg.contains("position weight wp")
            && svg.contains("velocity weight wv")
    );
    decode_png(&dir.path().join("sweep_scatter.png"));
}

#[test]
fn plot_without_out_is_a_usage_error() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_swarmfield"))
        .args(["run", "--plot"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--out"));
}

#[test]
fn figures_of_out_of_range_settings_and_a_huge_name_are_drawn_quickly_or_fail_in_one_line() {
    // Settings beyond the validation limits reach the figure code only through the library;
    // the figures must still get finite axes, clipped titles and no panic or hang.
    let (sc, s, t) = fly(Preset::IapfOptimal);
    for (what, change) in [
        (
            "d0 = 1e308",
            (|sc: &mut Scenario| sc.phys.d0 = 1e308) as fn(&mut Scenario),
        ),
        ("vmax = 1e308", |sc: &mut Scenario| sc.phys.vmax = 1e308),
        ("vmax = inf", |sc: &mut Scenario| {
            sc.phys.vmax = f64::INFINITY
        }),
        ("100 KB name", |sc: &mut Scenario| {
            sc.name = "n".repeat(100_000)
        }),
    ] {
        let mut bad = sc.clone();
        change(&mut bad);
        let dir = tempfile::tempdir().unwrap();
        let t0 = std::time::Instant::now();
        let r = figures::flight_figures(dir.path(), &Flight::new(&bad, &t, &s), false);
        let secs = t0.elapsed().as_secs_f64();
        if let Err(e) = r {
            assert!(!e.to_string().contains('\n'), "{what}: {e}");
        }
        assert!(secs < 20.0, "{what}: figures took {secs:.1} s");
    }
}
