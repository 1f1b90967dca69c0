//! The figures show what they claim: read back the SVG elements, decode the PNG and GIF, and
//! compare two runs byte for byte.

use crate::support::read_text as read;
use swarmfield::control::Mode;
use swarmfield::report::figures::style;
use swarmfield::report::figures::{
    self, ContactMark, FigureOptions, Flight, Page, ScatterColour, SnapshotTime, Snapshots, Sweep,
    SweepPoint,
};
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
    figures::path_map(dir.path(), &Flight::new(&sc, &trace, &s), &Page::default()).unwrap();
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
    figures::path_map(dir.path(), &Flight::new(&sc, &t, &s), &Page::default()).unwrap();
    let clean = contact_lines(&read(&dir.path().join("path_map.svg")));

    let extra = [ContactMark {
        t: 5.0,
        pos: [3.0, 1.0],
        what: "UAV2 - UAV3".into(),
    }];
    figures::path_map(
        dir.path(),
        &Flight::new(&sc, &t, &s).with_contacts(&extra),
        &Page::default(),
    )
    .unwrap();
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
    figures::path_map(dir.path(), &Flight::new(&sc, &t, &s), &Page::default()).unwrap();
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
    figures::velocity(dir.path(), &Flight::new(&sc, &t, &s), &Page::default()).unwrap();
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

/// Graph links `(i, j)`, `i < j`, in row order.
fn graph_links(sc: &Scenario) -> Vec<(usize, usize)> {
    let n = sc.n();
    (0..n)
        .flat_map(|i| ((i + 1)..n).map(move |j| (i, j)))
        .filter(|&(i, j)| sc.graph.a(i, j) != 0)
        .collect()
}

#[test]
fn spacing_has_one_curve_per_graph_link_and_the_reference_levels() {
    let (sc, s, t) = fly(Preset::IapfNonoptimal);
    let dir = tempfile::tempdir().unwrap();
    figures::spacing(dir.path(), &Flight::new(&sc, &t, &s), &Page::default()).unwrap();
    let svg = read(&dir.path().join("spacing.svg"));
    let els = elements(&svg);
    let links = graph_links(&sc);
    let n = sc.n();
    assert!(
        links.len() < n * (n - 1) / 2,
        "the paper graph leaves a pair unlinked"
    );
    for q in 0..links.len() {
        assert_eq!(
            curves(&els, &style::svg_hex(style::pair_color(q))).len(),
            1,
            "one curve for link {q}"
        );
    }
    for (i, j) in &links {
        let label = format!("UAV{}-UAV{}", i + 1, j + 1);
        assert!(svg.contains(&label), "legend lacks link {label}");
    }
    // UAV2 and UAV3 do not communicate: no curve of theirs, but the closest pair is drawn.
    assert!(!svg.contains("UAV2-UAV3"));
    assert!(svg.contains("closest pair, any"));
    assert_eq!(curves(&els, "#000000").len(), 1, "one closest-pair curve");
    for label in [
        "desired link distance",
        "1, 1.414 m",
        "collision 0.1 m",
        "time t [s]",
    ] {
        assert!(svg.contains(label), "spacing figure lacks `{label}`");
    }
    // The collision level is a horizontal line below every link curve (nobody collided).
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
    for q in 0..links.len() {
        for c in curves(&els, &style::svg_hex(style::pair_color(q))) {
            assert!(
                c.points().iter().all(|p| p.1 < y_coll),
                "link {q} drawn below the collision line"
            );
        }
    }
}

#[test]
fn spacing_of_many_links_is_a_band_and_the_formation_error() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/octet_ring.toml"
    ))
    .unwrap()
    .replace("family = \"ring\"", "family = \"complete\"");
    let sc = Scenario::from_toml(&text, "octet_complete").expect("scenario");
    let (s, t) = fly_traced(&sc).expect("flight");
    assert_eq!(graph_links(&sc).len(), 28);
    let dir = tempfile::tempdir().unwrap();
    figures::spacing(dir.path(), &Flight::new(&sc, &t, &s), &Page::default()).unwrap();
    let svg = read(&dir.path().join("spacing.svg"));
    let els = elements(&svg);
    let per_link: usize = (0..12)
        .map(|q| curves(&els, &style::svg_hex(style::pair_color(q))).len())
        .sum();
    assert_eq!(per_link, 0, "no per-link curves above 12 links");
    assert!(svg.contains("28 links, min to max") && svg.contains("formation error"));
    assert!(!svg.contains("UAV1-UAV2"));
    let band = els
        .iter()
        .filter(|e| e.tag == "polygon" && e.points().len() > 40)
        .count();
    assert_eq!(band, 1, "one min/max band");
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
    let files = figures::flight_figures(
        dir.path(),
        &Flight::new(&sc, &t, &s),
        &FigureOptions::default(),
    )
    .unwrap();
    assert_eq!(files.len(), 9, "4 x (SVG + PNG) + GIF");
    for p in files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
    {
        let (w, h, px, ct) = decode_png(p);
        assert!(w >= 800 && h >= 600, "{}: {w}x{h}", p.display());
        assert_eq!(ct, png::ColorType::Rgb);
        // Curves are drawn in their exact colour: UAV colours, or pair colours in the spacing plot.
        let spacing = p.file_stem().is_some_and(|s| s == "spacing");
        let colours: Vec<_> = if spacing {
            (0..graph_links(&sc).len()).map(style::pair_color).collect()
        } else {
            (0..sc.n()).map(style::uav_color).collect()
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
    let (frames, delays) = decode_gif(&gif);
    assert!(frames.len() >= 20, "{} frames", frames.len());
    assert_ne!(frames[0], frames[frames.len() / 2], "the formation moves");
    let hold = *delays.last().unwrap();
    assert!(
        hold >= 10 * delays[0],
        "the last frame is held: {hold} cs vs {} cs",
        delays[0]
    );
    // The bodies are drawn in their exact UAV colours (one global palette keeps them).
    let last = frames.last().unwrap();
    for i in 0..sc.n() {
        let c = style::uav_color(i);
        assert!(
            last.chunks(4).any(|x| x[..3] == [c.0, c.1, c.2]),
            "GIF: no pixel of UAV{}",
            i + 1
        );
    }
}

/// Every frame of a GIF composed onto the canvas (RGBA), and each frame's delay (1/100 s).
fn decode_gif(p: &std::path::Path) -> (Vec<Vec<u8>>, Vec<u16>) {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut d = opts
        .read_info(std::fs::File::open(p).unwrap())
        .expect("valid GIF");
    let (w, h) = (d.width() as usize, d.height() as usize);
    let mut canvas = vec![0u8; w * h * 4];
    let (mut frames, mut delays) = (Vec::new(), Vec::new());
    while let Some(f) = d.read_next_frame().unwrap() {
        for y in 0..f.height as usize {
            for x in 0..f.width as usize {
                let s = 4 * (y * f.width as usize + x);
                if f.buffer[s + 3] == 0 {
                    continue;
                }
                let o = 4 * ((y + f.top as usize) * w + x + f.left as usize);
                canvas[o..o + 4].copy_from_slice(&f.buffer[s..s + 4]);
            }
        }
        frames.push(canvas.clone());
        delays.push(f.delay);
    }
    (frames, delays)
}

#[test]
fn figures_are_byte_identical_across_runs() {
    let (sc, s, t) = fly(Preset::IapfOptimal);
    let f = Flight::new(&sc, &t, &s);
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let opts = FigureOptions::default();
    let fa = figures::flight_figures(a.path(), &f, &opts).unwrap();
    let fb = figures::flight_figures(b.path(), &f, &opts).unwrap();
    for (pa, pb) in fa.iter().zip(&fb) {
        assert_eq!(
            std::fs::read(pa).unwrap(),
            std::fs::read(pb).unwrap(),
            "{} differs between runs",
            pa.display()
        );
    }
}

/// Candidate `k` of a synthetic sweep: every fifth collided everywhere, the next failed
/// everywhere without a collision, the next arrived on half the fields, the rest everywhere.
fn sweep_point(k: usize) -> SweepPoint {
    let (wp, wv) = (0.5 + 0.15 * k as f64, 0.5 + (k * 7 % 30) as f64 * 0.3);
    let r = -2.0 - 0.05 * k as f64;
    let (rate, collided) = match k % 5 {
        0 => (0.0, true),
        1 => (0.0, false),
        2 => (0.5, false),
        _ => (1.0, false),
    };
    SweepPoint {
        wp,
        wv,
        success_rate: rate,
        reward_success: if rate > 0.0 { r } else { f64::NAN },
        reward_strict: if rate == 1.0 { r } else { f64::NEG_INFINITY },
        collided,
    }
}

fn circles_with<'a>(els: &'a [El], key: &str, c: &str) -> Vec<&'a El> {
    els.iter()
        .filter(|e| e.tag == "circle" && e.get(key) == Some(c))
        .collect()
}

#[test]
fn sweep_scatter_marks_winner_collisions_and_failures() {
    let pts: Vec<SweepPoint> = (0..30).map(sweep_point).collect();
    let dir = tempfile::tempdir().unwrap();
    let s = Sweep {
        points: &pts,
        winner: Some(2),
        reference: Some((2.0, 4.0, "HJB (2, 4)")),
        title: "RSHO sweep",
        colour: ScatterColour::SuccessReward,
    };
    let files = figures::sweep_scatter(dir.path(), &s, &Page::default()).unwrap();
    assert_eq!(files.len(), 2);
    let svg = read(&dir.path().join("sweep_scatter.svg"));
    let els = elements(&svg);
    let none_collided = pts
        .iter()
        .filter(|p| p.success_rate == 0.0 && p.collided)
        .count();
    let none_clean = pts
        .iter()
        .filter(|p| p.success_rate == 0.0 && !p.collided)
        .count();
    let partial = pts
        .iter()
        .filter(|p| p.success_rate > 0.0 && p.success_rate < 1.0)
        .count();
    // Crosses are two lines each; the legend adds one cross, one grey ring, one dark outline.
    assert_eq!(contact_lines(&svg), 2 * (none_collided + 1));
    let grey = circles_with(&els, "stroke", &style::svg_hex(style::FAILED)).len();
    assert_eq!(grey, none_clean + 1);
    let outlined = circles_with(&els, "stroke", &style::svg_hex(style::PARTIAL)).len();
    assert_eq!(outlined, partial + 1, "partial successes are outlined");
    // The best coloured candidate gets the top colour of the map, the worst the bottom one.
    let best = style::svg_hex(style::sequential(1.0));
    let worst = style::svg_hex(style::sequential(0.0));
    assert!(
        !circles_with(&els, "fill", &best).is_empty()
            && !circles_with(&els, "fill", &worst).is_empty()
    );
    // The winner (a partial success) is coloured, not drawn as a failure.
    let winner_ring = els
        .iter()
        .find(|e| e.tag == "circle" && e.get("stroke") == Some("#000000") && e.num("r") == 15.0)
        .expect("winner ring");
    let at_winner =
        |e: &&El| e.num("cx") == winner_ring.num("cx") && e.num("cy") == winner_ring.num("cy");
    assert!(
        els.iter()
            .filter(at_winner)
            .any(|e| e.tag == "circle" && e.get("fill").is_some_and(|f| f != "none")),
        "the winner has a colour"
    );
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

    // The strict Reward colours only the candidates that arrived everywhere.
    figures::sweep_scatter(
        dir.path(),
        &Sweep {
            colour: ScatterColour::StrictReward,
            ..s.clone()
        },
        &Page::default(),
    )
    .unwrap();
    let els = elements(&read(&dir.path().join("sweep_scatter.svg")));
    let grey = circles_with(&els, "stroke", &style::svg_hex(style::FAILED)).len();
    assert_eq!(grey, none_clean + partial + 1);
}

#[test]
fn a_sweep_failing_somewhere_everywhere_still_has_a_colour_bar() {
    let pts: Vec<SweepPoint> = (0..20)
        .map(|k| SweepPoint {
            success_rate: 0.5,
            reward_strict: f64::NEG_INFINITY,
            collided: true,
            ..sweep_point(k * 5 + 3)
        })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let bar = |colour| {
        figures::sweep_scatter(
            dir.path(),
            &Sweep {
                points: &pts,
                winner: None,
                reference: None,
                title: "all partial",
                colour,
            },
            &Page::default(),
        )
        .unwrap();
        read(&dir.path().join("sweep_scatter.svg")).contains("top: best")
    };
    assert!(bar(ScatterColour::SuccessReward));
    assert!(bar(ScatterColour::SuccessRate));
    assert!(
        !bar(ScatterColour::StrictReward),
        "no strict Reward to colour"
    );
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
        let r = figures::flight_figures(
            dir.path(),
            &Flight::new(&bad, &t, &s),
            &FigureOptions::default().without_gif(),
        );
        let secs = t0.elapsed().as_secs_f64();
        if let Err(e) = r {
            assert!(!e.to_string().contains('\n'), "{what}: {e}");
        }
        assert!(secs < 20.0, "{what}: figures took {secs:.1} s");
    }
}

/// Pixel position of map point `p` (m) in a map SVG, from the first two obstacles' d0 rings,
/// whose centres fix the map's offset and scale (pixel centres are rounded, so positions are
/// good to about 2 px).
fn map_px(els: &[El], sc: &Scenario, p: [f64; 2]) -> (f64, f64) {
    let rings: Vec<&El> = els
        .iter()
        .filter(|e| {
            e.tag == "circle"
                && e.get("stroke") == Some(&style::svg_hex(style::FIELD))
                && e.num("r") > 20.0
        })
        .collect();
    let (a, b) = (sc.obstacles[0].center, sc.obstacles[1].center);
    let px =
        (rings[1].num("cx") - rings[0].num("cx")).hypot(rings[1].num("cy") - rings[0].num("cy"));
    let ppm = px / (b[0] - a[0]).hypot(b[1] - a[1]);
    (
        rings[0].num("cx") + (p[0] - a[0]) * ppm,
        rings[0].num("cy") - (p[1] - a[1]) * ppm,
    )
}

#[test]
fn snapshots_show_one_body_per_uav_and_the_graph_links_at_each_time() {
    let (sc, s, t) = fly(Preset::IapfOptimal);
    let times: Vec<f64> = (0..t.steps()).map(|k| t.at(k, 0).t).collect();
    let steps = Snapshots::At(vec![
        SnapshotTime::Seconds(0.0),
        SnapshotTime::Seconds(5.0),
        SnapshotTime::Seconds(10.0),
        SnapshotTime::End,
    ])
    .steps(&times);
    assert_eq!(steps.len(), 4);
    assert_eq!(*steps.last().unwrap(), t.steps() - 1);
    let dir = tempfile::tempdir().unwrap();
    figures::snapshots(
        dir.path(),
        &Flight::new(&sc, &t, &s),
        &steps,
        &Page::default(),
    )
    .unwrap();
    let svg = read(&dir.path().join("snapshots.svg"));
    let els = elements(&svg);
    let near = |e: &El, p: (f64, f64)| (e.num("cx") - p.0).hypot(e.num("cy") - p.1) <= 3.0;
    for i in 0..sc.n() {
        let bodies: Vec<&El> = circles_with(&els, "fill", &style::svg_hex(style::uav_color(i)))
            .into_iter()
            .filter(|e| e.get("opacity") == Some("1"))
            .collect();
        assert_eq!(
            bodies.len(),
            steps.len(),
            "UAV{}: one body per snapshot",
            i + 1
        );
        for &k in &steps {
            let p = map_px(&els, &sc, t.at(k, i).x);
            assert!(
                bodies.iter().any(|b| near(b, p)),
                "UAV{} at step {k}: no body at {p:?}",
                i + 1
            );
        }
    }
    // Links: dark two-point lines between bodies of one snapshot, exactly the graph's edges.
    let link_ends: Vec<((f64, f64), (f64, f64))> = els
        .iter()
        .filter(|e| {
            e.tag == "polyline"
                && e.get("stroke") == Some(&style::svg_hex(style::SNAPSHOT_LINK))
                && e.points().len() == 2
        })
        .map(|e| (e.points()[0], e.points()[1]))
        .collect();
    let close = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).hypot(a.1 - b.1) <= 3.0;
    let mut on_map = 0;
    for &k in &steps {
        let px: Vec<(f64, f64)> = (0..sc.n())
            .map(|i| map_px(&els, &sc, t.at(k, i).x))
            .collect();
        let mut found = Vec::new();
        for &(a, b) in &link_ends {
            let ia = px.iter().position(|&p| close(p, a));
            let ib = px.iter().position(|&p| close(p, b));
            if let (Some(i), Some(j)) = (ia, ib) {
                found.push((i.min(j), i.max(j)));
            }
        }
        found.sort_unstable();
        on_map += found.len();
        assert_eq!(
            found,
            graph_links(&sc),
            "links at step {k} are the graph's edges"
        );
    }
    assert_eq!(on_map, steps.len() * graph_links(&sc).len());
    for k in &steps {
        let label = format!("t = {} s", fmt_time(times[*k]));
        assert!(svg.contains(&label), "no label `{label}`");
    }
    assert!(svg.contains("desired shape") && svg.contains("graph link"));
}

/// A time as the figures print it (at most 3 decimals, no trailing zeros).
fn fmt_time(t: f64) -> String {
    let s = format!("{t:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// ESCAPE intervals of UAV `i` read from the trace's mode column.
fn escape_intervals(t: &swarmfield::output::trace::Trace, i: usize) -> usize {
    let mut n = 0;
    let mut prev = Mode::Free;
    for k in 0..t.steps() {
        let m = t.at(k, i).mode;
        if m == Mode::Escape && prev != Mode::Escape {
            n += 1;
        }
        prev = m;
    }
    n
}

#[test]
fn escape_intervals_are_shaded_once_per_interval_in_velocity_and_spacing() {
    let (sc, s, t) = fly(Preset::IapfOptimal);
    let dir = tempfile::tempdir().unwrap();
    let f = Flight::new(&sc, &t, &s);
    figures::velocity(dir.path(), &f, &Page::default()).unwrap();
    figures::spacing(dir.path(), &f, &Page::default()).unwrap();
    let mut any = false;
    for (file, panels) in [("velocity.svg", 2), ("spacing.svg", 1)] {
        let els = elements(&read(&dir.path().join(file)));
        for i in 0..sc.n() {
            let c = style::svg_hex(style::uav_color(i));
            let rects = |opaque: bool| {
                els.iter()
                    .filter(|e| {
                        e.tag == "rect"
                            && e.get("fill") == Some(c.as_str())
                            && (e.get("opacity") == Some("1")) == opaque
                    })
                    .count()
            };
            let expect = escape_intervals(&t, i) * panels;
            any |= expect > 0;
            assert_eq!(
                rects(true),
                expect,
                "{file} UAV{}: one lane band per interval",
                i + 1
            );
            assert_eq!(
                rects(false),
                expect,
                "{file} UAV{}: one shade per interval",
                i + 1
            );
            let entries = els
                .iter()
                .filter(|e| e.tag == "polygon" && e.get("fill") == Some(c.as_str()))
                .count();
            assert_eq!(entries, expect, "{file} UAV{}: every entry marked", i + 1);
        }
    }
    assert!(any, "the paper scenario enters ESCAPE (docs/model.md 7)");
}

#[test]
fn a_column_wide_page_writes_a_pdf_and_a_png_at_the_asked_resolution() {
    let (sc, s, t) = fly(Preset::IapfOptimal);
    let dir = tempfile::tempdir().unwrap();
    let page = Page {
        size_in: Some([3.5, 3.0]),
        font_pt: 8.0,
        dpi: Some(150.0),
        pdf: true,
        ..Page::default()
    };
    let files = figures::path_map(dir.path(), &Flight::new(&sc, &t, &s), &page).unwrap();
    assert_eq!(files.len(), 3, "SVG, PNG and PDF");
    let (w, h, _, _) = decode_png(&dir.path().join("path_map.png"));
    assert_eq!((w, h), (525, 450), "3.5 x 3 in at 150 dpi");
    let pdf = std::fs::read(dir.path().join("path_map.pdf")).unwrap();
    assert!(pdf.starts_with(b"%PDF-"));
    // The page is 3.5 x 3 in: 252 x 216 pt.
    let text = String::from_utf8_lossy(&pdf);
    assert!(
        text.contains("/MediaBox [0 0 252 216]"),
        "PDF page is not 3.5 x 3 in"
    );
    if cfg!(feature = "pdf-fonts") {
        // The text is embedded as text with the figure font.
        assert!(text.contains("DejaVu"), "PDF lacks the embedded font");
    } else {
        // The text is drawn as the glyphs' outlines: no font in the file, yet more than the
        // lines and discs of the map (every label's outline is in the page's content).
        assert!(!text.contains("/FontFile"), "PDF embeds a font");
        assert!(
            pdf.len() > 4000,
            "{} bytes: the outlines are missing",
            pdf.len()
        );
    }
}

#[test]
fn sweep_and_pareto_figures_take_the_page_flags() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let st = crate::support::bin()
        .args([
            "sweep",
            "--candidates",
            "8",
            "--fields",
            "2",
            "--seed",
            "3",
            "-q",
        ])
        .args(["--objectives", "reward,tf", "--plot", "--out"])
        .arg(&out)
        .args(["--size", "3.5,2.8", "--dpi", "200", "--pdf"])
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    for stem in ["sweep_scatter", "pareto"] {
        let (w, h, _, _) = decode_png(&out.join(format!("{stem}.png")));
        assert_eq!((w, h), (700, 560), "{stem}: 3.5 x 2.8 in at 200 dpi");
        let pdf = std::fs::read(out.join(format!("{stem}.pdf"))).unwrap();
        let text = String::from_utf8_lossy(&pdf);
        let media = text.split("/MediaBox [").nth(1).unwrap();
        let pt: Vec<f64> = media
            .split(']')
            .next()
            .unwrap()
            .split(' ')
            .map(|x| x.parse().unwrap())
            .collect();
        // 3.5 x 2.8 in is 252 x 201.6 pt, up to the canvas' whole pixels.
        assert!(
            (pt[2] - 252.0).abs() < 0.5 && (pt[3] - 201.6).abs() < 0.5,
            "{stem}.pdf is {pt:?} pt, not 3.5 x 2.8 in"
        );
    }
    // A page outside the allowed range is a usage error naming the flag.
    let st = crate::support::bin()
        .args(["sweep", "--candidates", "2", "--fields", "1", "--dpi", "5"])
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&st.stderr).contains("--dpi"));
}

#[test]
fn moving_obstacles_are_drawn_where_they_are_in_each_snapshot_and_frame() {
    // Obstacle 1 drives north at 1.5 m/s and stops the flight when it hits UAV1.
    let sc = Scenario::load(&crate::support::scenario_path("moving_crossing.toml")).unwrap();
    let (s, t) = fly_traced(&sc).expect("flight");
    assert!(
        s.t_end > 2.0,
        "the obstacle has time to move ({} s)",
        s.t_end
    );
    let dir = tempfile::tempdir().unwrap();
    figures::flight_figures(
        dir.path(),
        &Flight::new(&sc, &t, &s),
        &FigureOptions::default(),
    )
    .unwrap();
    let grey = style::svg_hex(style::OBSTACLE);
    let els = elements(&read(&dir.path().join("snapshots.svg")));
    let mut bodies: Vec<(f64, f64)> = circles_with(&els, "fill", &grey)
        .iter()
        .map(|e| (e.num("cx"), e.num("cy")))
        .collect();
    bodies.sort_by(|a, b| b.1.total_cmp(&a.1));
    bodies.dedup();
    // Moving north: one body per snapshot in one column (the legend's disc is elsewhere), each
    // above the one before.
    let column = |x: f64| bodies.iter().filter(|b| (b.0 - x).abs() < 1.5).count();
    let start = *bodies
        .iter()
        .max_by_key(|b| column(b.0))
        .expect("obstacle bodies");
    bodies.retain(|b| (b.0 - start.0).abs() < 1.5);
    assert!(bodies.len() >= 3, "one body per snapshot: {bodies:?}");
    assert!(
        bodies.windows(2).all(|w| w[1].1 < w[0].1 - 2.0),
        "{bodies:?}"
    );
    // In the GIF the body's pixels move north from frame to frame (the dashed track stays).
    let (frames, _) = decode_gif(&dir.path().join(figures::ANIMATION));
    let width = {
        let d = gif::DecodeOptions::new()
            .read_info(std::fs::File::open(dir.path().join(figures::ANIMATION)).unwrap())
            .unwrap();
        d.width() as usize
    };
    let mean_row = |img: &[u8]| {
        let (mut sum, mut count) = (0.0, 0.0);
        for (q, px) in img.chunks(4).enumerate() {
            if px[..3] == [style::OBSTACLE.0, style::OBSTACLE.1, style::OBSTACLE.2] {
                sum += (q / width) as f64;
                count += 1.0;
            }
        }
        assert!(count > 0.0, "no obstacle pixel");
        sum / count
    };
    let (first, last) = (mean_row(&frames[0]), mean_row(frames.last().unwrap()));
    assert!(
        last < first - 3.0,
        "obstacle rows: first {first:.1}, last {last:.1}"
    );
}
