//! Every static figure, at a journal column's 3.5 x 2.8 in and at its default size, keeps its
//! text on the canvas and apart: each `<text>` box of the SVG (measured with the figures' own
//! embedded font) lies inside the canvas and overlaps no other text box.

use std::path::Path;
use swarmfield::report::figures::text_width;

/// A text box in SVG pixels: (x0, y0, x1, y1) and the text.
#[derive(Debug)]
struct TextBox {
    b: (f64, f64, f64, f64),
    text: String,
}

fn attr<'a>(tag: &'a str, k: &str) -> Option<&'a str> {
    let key = format!(" {k}=\"");
    let at = tag.find(&key)? + key.len();
    let end = tag[at..].find('"')?;
    Some(&tag[at..at + end])
}

/// The boxes of every `<text>` element plotters wrote. Its vertical anchors are `dy` offsets
/// from `y` to the baseline; the box runs from 0.76 em above the baseline to 0.24 em below (the
/// ascent and descent plotters lays text out with). `rotate(270, x, y)` turns a box about
/// (x, y).
fn text_boxes(svg: &str) -> Vec<TextBox> {
    let mut out = Vec::new();
    for part in svg.split("<text").skip(1) {
        let (tag, rest) = part.split_once('>').expect("a closed tag");
        let text = rest.split("</text>").next().unwrap_or("").trim();
        let text = text
            .replace("&lt;", "<")
            .replace("&gt;", ">")
            .replace("&quot;", "\"")
            .replace("&amp;", "&");
        if text.is_empty() {
            continue;
        }
        let num = |k: &str| attr(tag, k).and_then(|v| v.parse::<f64>().ok());
        let (x, y, px) = (
            num("x").unwrap(),
            num("y").unwrap(),
            num("font-size").unwrap(),
        );
        let w = text_width(&text, px);
        let baseline = match attr(tag, "dy") {
            Some(d) if d.ends_with("em") => {
                y + d.trim_end_matches("em").parse::<f64>().unwrap() * px
            }
            // plotters' ex is half an em.
            Some(d) if d.ends_with("ex") => {
                y + d.trim_end_matches("ex").parse::<f64>().unwrap() * px * 0.5
            }
            _ => y,
        };
        let x0 = match attr(tag, "text-anchor") {
            Some("middle") => x - w / 2.0,
            Some("end") => x - w,
            _ => x,
        };
        let (mut b0, mut b1) = ((x0, baseline - 0.76 * px), (x0 + w, baseline + 0.24 * px));
        if let Some(t) = attr(tag, "transform") {
            assert!(t.starts_with("rotate(270"), "unexpected transform {t}");
            // (dx, dy) about the centre turns into (dy, -dx).
            let turn = |(px_, py_): (f64, f64)| (x + (py_ - y), y - (px_ - x));
            let (a, c) = (turn(b0), turn(b1));
            b0 = (a.0.min(c.0), a.1.min(c.1));
            b1 = (a.0.max(c.0), a.1.max(c.1));
        }
        out.push(TextBox {
            b: (b0.0, b0.1, b1.0, b1.1),
            text,
        });
    }
    out
}

fn canvas(svg: &str) -> (f64, f64) {
    let tag = svg.split('>').next().unwrap();
    (
        attr(tag, "width").unwrap().parse().unwrap(),
        attr(tag, "height").unwrap().parse().unwrap(),
    )
}

/// Every text box of `file` inside the canvas and apart (0.5 px of slack for rounding).
fn check(file: &Path, problems: &mut Vec<String>) {
    let svg = crate::support::read_text(file);
    let (w, h) = canvas(&svg);
    let boxes = text_boxes(&svg);
    assert!(!boxes.is_empty(), "{}: no text", file.display());
    const SLACK: f64 = 0.5;
    let name = file.display();
    for t in &boxes {
        let b = t.b;
        if b.0 < -SLACK || b.1 < -SLACK || b.2 > w + SLACK || b.3 > h + SLACK {
            problems.push(format!(
                "{name}: `{}` leaves the {w} x {h} canvas: {b:?}",
                t.text
            ));
        }
        if t.text.contains(" more") && t.text.starts_with("...") {
            problems.push(format!("{name}: the legend is cut: `{}`", t.text));
        }
    }
    for (i, a) in boxes.iter().enumerate() {
        for c in &boxes[i + 1..] {
            let (p, q) = (a.b, c.b);
            let overlap_x = p.2.min(q.2) - p.0.max(q.0);
            let overlap_y = p.3.min(q.3) - p.1.max(q.1);
            if overlap_x > SLACK && overlap_y > SLACK {
                problems.push(format!(
                    "{name}: `{}` {p:?} overlaps `{}` {q:?}",
                    a.text, c.text
                ));
            }
        }
    }
}

/// The eight-UAV ring with noise, 10 % loss and a moving obstacle: the legends' longest case.
fn disturbed_ring(dir: &Path) -> std::path::PathBuf {
    let base = crate::support::read_text(&crate::support::scenario_path("octet_ring.toml"));
    let text = format!(
        "{base}\n[[obstacle]]\ncenter = [19.0, -10.0]\nvelocity = [0.0, 0.8]\n\n\
         [disturbance.sensing]\nposition_sigma = 0.05\n\n[disturbance.comm]\nloss = 0.1\n"
    );
    let p = dir.join("ring.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn run(args: &[&str], out: &Path, page: &[&str]) {
    let st = crate::support::bin()
        .args(args)
        .arg("--out")
        .arg(out)
        .args(page)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{args:?} {page:?}: {}",
        String::from_utf8_lossy(&st.stderr)
    );
}

#[test]
fn every_figure_keeps_its_text_on_the_canvas_and_apart_at_both_sizes() {
    let dir = tempfile::tempdir().unwrap();
    let ring = disturbed_ring(dir.path());
    let ring = ring.to_str().unwrap();
    let mut problems = Vec::new();
    let pages: [(&str, &[&str]); 2] = [
        ("column", &["--size", "3.5,2.8", "--font-pt", "8"]),
        ("default", &[]),
    ];
    for (name, page) in pages {
        let out = dir.path().join(name);
        let flights = [
            (ring, "ring"),
            ("scenarios/moving_crossing.toml", "crossing"),
            ("scenarios/paper_known.toml", "paper"),
        ];
        for (sc, tag) in flights {
            let sc = if sc.starts_with("scenarios/") {
                crate::support::scenario_path(sc.trim_start_matches("scenarios/"))
                    .to_string_lossy()
                    .into_owned()
            } else {
                sc.to_string()
            };
            let o = out.join(tag);
            run(&["run", &sc, "--plot", "--no-gif"], &o, page);
            for stem in ["path_map", "snapshots", "velocity", "spacing"] {
                check(&o.join(format!("{stem}.svg")), &mut problems);
            }
        }
        let o = out.join("sweep");
        run(
            &[
                "sweep",
                "--candidates",
                "12",
                "--fields",
                "2",
                "--seed",
                "3",
                "-q",
                "--objectives",
                "reward,effort,tf",
                "--plot",
            ],
            &o,
            page,
        );
        for stem in ["sweep_scatter", "pareto"] {
            check(&o.join(format!("{stem}.svg")), &mut problems);
        }
        let o = out.join("robustness");
        run(
            &[
                "robustness",
                "--vary",
                "comm.loss=0,0.2",
                "--fields",
                "2",
                "--controller",
                "iapf-optimal",
                "--controller",
                "apf",
                "-q",
            ],
            &o,
            page,
        );
        let figs: Vec<_> = std::fs::read_dir(&o)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "svg"))
            .collect();
        assert!(!figs.is_empty(), "robustness drew no figure");
        for f in figs {
            check(&f, &mut problems);
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn text_boxes_read_anchors_and_rotation() {
    let svg = r##"<svg width="100" height="50"><text x="50" y="10" dy="0.76em" text-anchor="middle" font-size="10">ab</text>
<text x="20" y="40" dy="0.5ex" text-anchor="end" font-size="10" transform="rotate(270, 20, 40)">a rotated label</text></svg>"##;
    let b = text_boxes(svg);
    let w = text_width("ab", 10.0);
    assert!(
        (8.0..16.0).contains(&w),
        "two letters at 10 px are {w} px wide"
    );
    assert!((b[0].b.0 - (50.0 - w / 2.0)).abs() < 1e-9 && (b[0].b.1 - 10.0).abs() < 1e-9);
    // Rotated a quarter turn anticlockwise, the text reads upwards and ends at its anchor
    // (20, 40): its box is narrow and tall, below y = 40.
    let r = b[1].b;
    assert!(r.2 - r.0 < r.3 - r.1, "{r:?}");
    let w = text_width("a rotated label", 10.0);
    assert!(
        (r.1 - 40.0).abs() < 1e-9 && (r.3 - 40.0 - w).abs() < 1e-9,
        "{r:?}"
    );
}
