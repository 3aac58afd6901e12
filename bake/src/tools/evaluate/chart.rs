//! The evaluation's chart: day luminance error (median, log scale) against
//! the query time and against the bake time, one row of two panels per
//! atmosphere, every point labelled where its label overlaps no other
//! label and no point, the Pareto fronts drawn. One layout in pixels
//! ([`layout`]) drawn twice: as SVG by hand ([`svg`], no font needed) and
//! as PNG with plotters ([`png`], a system TrueType font).

use super::Point;

/// Pixels: the chart's width, one row's height, the title's height.
const WIDTH: f64 = 1200.0;
const ROW_HEIGHT: f64 = 430.0;
const TITLE_HEIGHT: f64 = 34.0;
/// A panel's margins inside its cell, pixels: left (the error ticks),
/// right, top (the row's title), bottom (the cost ticks and the axis name).
const MARGIN: [f64; 4] = [64.0, 18.0, 30.0, 48.0];
/// Label text size, pixels, and the width of one character as a fraction
/// of it (DejaVu Sans' widest digits and lower case are about 0.6 em).
const LABEL_SIZE: f64 = 13.0;
const CHAR_EM: f64 = 0.62;
/// A point's radius, pixels.
const DOT: f64 = 4.0;

const RED: (u8, u8, u8) = (204, 51, 51);
const BLUE: (u8, u8, u8) = (51, 102, 204);
const GREY: (u8, u8, u8) = (110, 110, 110);
const GRID: (u8, u8, u8) = (221, 221, 221);
const BLACK: (u8, u8, u8) = (0, 0, 0);

/// How a text's x is anchored (its y is always the text's vertical centre).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Anchor {
    Start,
    Middle,
    End,
}

/// One thing drawn, in pixels from the top left.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Shape {
    /// A polyline.
    Line {
        points: Vec<(f64, f64)>,
        rgb: (u8, u8, u8),
        width: f64,
    },
    /// A rectangle's outline.
    Frame { x: f64, y: f64, w: f64, h: f64 },
    /// A filled disc.
    Dot { x: f64, y: f64, rgb: (u8, u8, u8) },
    /// Text centred vertically on `y`.
    Text {
        x: f64,
        y: f64,
        text: String,
        size: f64,
        anchor: Anchor,
        rgb: (u8, u8, u8),
    },
}

/// An axis-aligned box, pixels: (x0, y0, x1, y1).
type Bounds = (f64, f64, f64, f64);

fn overlap(a: Bounds, b: Bounds) -> f64 {
    let w = a.2.min(b.2) - a.0.max(b.0);
    let h = a.3.min(b.3) - a.1.max(b.1);
    if w > 0.0 && h > 0.0 { w * h } else { 0.0 }
}

/// The label's box for a text of `chars` characters.
fn label_size(text: &str) -> (f64, f64) {
    (
        text.chars().count() as f64 * LABEL_SIZE * CHAR_EM,
        LABEL_SIZE * 1.25,
    )
}

/// Places each point's label next to it: the first of a list of places
/// (right, left, above and below on either side, then further up and down)
/// whose box lies inside `panel` and overlaps no point and no label placed
/// before; failing that, the place of least overlap, with a leader line to
/// the point when it is not beside it. Returns, per point, the label's box
/// and whether it needs a leader.
fn place_labels(dots: &[(f64, f64)], labels: &[String], panel: Bounds) -> Vec<(Bounds, bool)> {
    let mut taken: Vec<Bounds> = dots
        .iter()
        .map(|&(x, y)| (x - DOT - 1.0, y - DOT - 1.0, x + DOT + 1.0, y + DOT + 1.0))
        .collect();
    // Top to bottom, then left to right: neighbours settle in order.
    let mut order: Vec<usize> = (0..dots.len()).collect();
    order.sort_by(|&a, &b| {
        dots[a]
            .1
            .total_cmp(&dots[b].1)
            .then(dots[a].0.total_cmp(&dots[b].0))
    });
    let mut out = vec![((0.0, 0.0, 0.0, 0.0), false); dots.len()];
    for i in order {
        let (x, y) = dots[i];
        let (w, h) = label_size(&labels[i]);
        let gap = DOT + 3.0;
        // Beside the point first (right, left, above, below), then ever
        // farther away (with a leader line), nearest first.
        let mut places: Vec<(Bounds, bool)> = vec![
            ((x + gap, y - h / 2.0, x + gap + w, y + h / 2.0), false),
            ((x - gap - w, y - h / 2.0, x - gap, y + h / 2.0), false),
            ((x - w / 2.0, y - gap - h, x + w / 2.0, y - gap), false),
            ((x - w / 2.0, y + gap, x + w / 2.0, y + gap + h), false),
            ((x + 2.0, y - gap - h, x + 2.0 + w, y - gap), false),
            ((x + 2.0, y + gap, x + 2.0 + w, y + gap + h), false),
            ((x - 2.0 - w, y - gap - h, x - 2.0, y - gap), false),
            ((x - 2.0 - w, y + gap, x - 2.0, y + gap + h), false),
        ];
        let mut far: Vec<(f64, Bounds)> = Vec::new();
        for k in -10i32..=10 {
            for dx in [gap, gap + 25.0, gap + 50.0, gap + 80.0] {
                let cy = y + k as f64 * (h + 2.0);
                for (x0, x1) in [(x + dx, x + dx + w), (x - dx - w, x - dx)] {
                    let d = (dx * dx + (cy - y) * (cy - y)).sqrt();
                    far.push((d, (x0, cy - h / 2.0, x1, cy + h / 2.0)));
                }
            }
        }
        far.sort_by(|a, b| a.0.total_cmp(&b.0));
        places.extend(far.into_iter().map(|(_, b)| (b, true)));
        let inside =
            |b: &Bounds| b.0 >= panel.0 && b.2 <= panel.2 && b.1 >= panel.1 && b.3 <= panel.3;
        let cost = |b: &Bounds| taken.iter().map(|t| overlap(*b, *t)).sum::<f64>();
        let chosen = places
            .iter()
            .find(|(b, _)| inside(b) && cost(b) == 0.0)
            .copied()
            .unwrap_or_else(|| {
                places
                    .iter()
                    .filter(|(b, _)| inside(b))
                    .min_by(|a, b| cost(&a.0).total_cmp(&cost(&b.0)))
                    .copied()
                    .unwrap_or(places[0])
            });
        // Keep a margin around a placed label.
        let (b, m) = (chosen.0, 2.0);
        taken.push((b.0 - m, b.1 - m, b.2 + m, b.3 + m));
        out[i] = chosen;
    }
    out
}

/// Tick values of a linear axis from 0 to `max`: steps of 1, 2 or 5 × 10ᵏ,
/// about six of them.
fn linear_ticks(max: f64) -> Vec<f64> {
    if max <= 0.0 || !max.is_finite() {
        return vec![0.0];
    }
    let raw = max / 6.0;
    let base = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * base)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * base);
    (0..)
        .map(|k| k as f64 * step)
        .take_while(|v| *v <= max)
        .collect()
}

/// A tick's text: no more digits than the step needs.
fn tick_text(v: f64) -> String {
    if v == 0.0 || v >= 10.0 {
        format!("{v:.0}")
    } else if v >= 1.0 {
        format!("{v:.1}").trim_end_matches(".0").to_string()
    } else {
        format!("{v}")
    }
}

/// The error axis' ticks between 10^lo and 10^hi: 1, 2 and 5 per decade.
fn log_ticks(lo: f64, hi: f64) -> Vec<(f64, bool)> {
    let mut v = Vec::new();
    let mut d = lo.floor();
    while d <= hi {
        for (m, major) in [(1.0, true), (2.0, false), (5.0, false)] {
            let t = m * 10f64.powf(d);
            if t >= 10f64.powf(lo) * 0.9999 && t <= 10f64.powf(hi) * 1.0001 {
                v.push((t, major));
            }
        }
        d += 1.0;
    }
    v
}

/// A percentage's text for the error axis.
fn percent_text(e: f64) -> String {
    let p = 100.0 * e;
    if p >= 1.0 {
        format!("{p:.0} %")
    } else {
        format!("{} %", (p * 1000.0).round() / 1000.0)
    }
}

/// The chart's size (pixels) and shapes.
pub(crate) fn layout(points: &[Point]) -> (f64, f64, Vec<Shape>) {
    let mut atmospheres: Vec<&str> = Vec::new();
    for p in points {
        if !atmospheres.contains(&p.atmosphere.as_str()) {
            atmospheres.push(&p.atmosphere);
        }
    }
    let height = TITLE_HEIGHT + ROW_HEIGHT * atmospheres.len().max(1) as f64;
    let mut shapes = vec![Shape::Text {
        x: WIDTH / 2.0,
        y: TITLE_HEIGHT / 2.0,
        text: "Daytime luminance error against the reference (median, log scale) against query time and bake time; red line: Pareto front, red point: the default".into(),
        size: 14.0,
        anchor: Anchor::Middle,
        rgb: BLACK,
    }];
    type Cost = fn(&Point) -> f64;
    type OnFront = fn(&Point) -> bool;
    let panels: [(&str, Cost, OnFront); 2] = [
        (
            "sky query, ns per call (this machine)",
            |p| p.query_ns,
            |p| p.front_query,
        ),
        ("bake, s (2 cores)", |p| p.bake_seconds, |p| p.front_bake),
    ];
    for (row, atm) in atmospheres.iter().enumerate() {
        let mine: Vec<&Point> = points.iter().filter(|p| p.atmosphere == *atm).collect();
        let errors: Vec<f64> = mine.iter().map(|p| p.day_median.max(1e-4)).collect();
        // The errors' own range, a little widened (whole decades would
        // waste half the panel).
        let least = errors.iter().cloned().fold(f64::INFINITY, f64::min);
        let most = errors.iter().cloned().fold(0.0, f64::max);
        let lo = (least * 0.75).log10();
        let hi = (most * 1.4).log10().max(lo + 0.5);
        let top = TITLE_HEIGHT + row as f64 * ROW_HEIGHT;
        for (k, (axis, cost, on_front)) in panels.iter().enumerate() {
            let cell_x = k as f64 * WIDTH / 2.0;
            let (x0, y0) = (cell_x + MARGIN[0], top + MARGIN[2]);
            let (pw, ph) = (
                WIDTH / 2.0 - MARGIN[0] - MARGIN[1],
                ROW_HEIGHT - MARGIN[2] - MARGIN[3],
            );
            let cmax = mine.iter().map(|p| cost(p)).fold(0.0, f64::max) * 1.1;
            shapes.push(Shape::Text {
                x: x0 + pw / 2.0,
                y: top + MARGIN[2] / 2.0,
                text: format!("{atm}: day median error against {axis}"),
                size: 13.0,
                anchor: Anchor::Middle,
                rgb: BLACK,
            });
            let panel = Panel {
                x0,
                y0,
                w: pw,
                h: ph,
                lo,
                hi,
                cmax,
            };
            panel_axes(&mut shapes, &panel, axis);
            panel_points(&mut shapes, &panel, &mine, *cost, *on_front);
        }
    }
    (WIDTH, height, shapes)
}

/// A panel's plot area (pixels), its error range (log10) and its largest
/// cost.
struct Panel {
    x0: f64,
    y0: f64,
    w: f64,
    h: f64,
    lo: f64,
    hi: f64,
    cmax: f64,
}

impl Panel {
    fn px(&self, c: f64) -> f64 {
        self.x0
            + if self.cmax > 0.0 {
                c / self.cmax * self.w
            } else {
                0.0
            }
    }
    fn py(&self, e: f64) -> f64 {
        self.y0 + (self.hi - e.max(1e-4).log10()) / (self.hi - self.lo) * self.h
    }
}

/// A panel's grid, ticks, axis name and frame.
fn panel_axes(shapes: &mut Vec<Shape>, panel: &Panel, axis: &str) {
    let (x0, y0, pw, ph, lo, hi, cmax) = (
        panel.x0, panel.y0, panel.w, panel.h, panel.lo, panel.hi, panel.cmax,
    );
    let py = |e: f64| panel.py(e);
    let px = |c: f64| panel.px(c);
    for (t, major) in log_ticks(lo, hi) {
        let y = py(t);
        shapes.push(Shape::Line {
            points: vec![(x0, y), (x0 + pw, y)],
            rgb: GRID,
            width: if major { 1.0 } else { 0.5 },
        });
        shapes.push(Shape::Text {
            x: x0 - 5.0,
            y,
            text: percent_text(t),
            size: 12.0,
            anchor: Anchor::End,
            rgb: if major { BLACK } else { GREY },
        });
    }
    for t in linear_ticks(cmax) {
        let x = px(t);
        shapes.push(Shape::Line {
            points: vec![(x, y0 + ph), (x, y0 + ph + 4.0)],
            rgb: BLACK,
            width: 1.0,
        });
        shapes.push(Shape::Text {
            x,
            y: y0 + ph + 13.0,
            text: tick_text(t),
            size: 12.0,
            anchor: Anchor::Middle,
            rgb: BLACK,
        });
    }
    shapes.push(Shape::Text {
        x: x0 + pw / 2.0,
        y: y0 + ph + 33.0,
        text: axis.to_string(),
        size: 13.0,
        anchor: Anchor::Middle,
        rgb: BLACK,
    });
    shapes.push(Shape::Frame {
        x: x0,
        y: y0,
        w: pw,
        h: ph,
    });
}

/// A panel's points, their labels and the Pareto front through them.
fn panel_points(
    shapes: &mut Vec<Shape>,
    panel: &Panel,
    mine: &[&Point],
    cost: fn(&Point) -> f64,
    on_front: fn(&Point) -> bool,
) {
    let (x0, y0, pw, ph) = (panel.x0, panel.y0, panel.w, panel.h);
    let py = |e: f64| panel.py(e);
    let px = |c: f64| panel.px(c);
    let mut front: Vec<&&Point> = mine.iter().filter(|p| on_front(p)).collect();
    front.sort_by(|a, b| cost(a).total_cmp(&cost(b)));
    shapes.push(Shape::Line {
        points: front
            .iter()
            .map(|p| (px(cost(p)), py(p.day_median)))
            .collect(),
        rgb: RED,
        width: 1.5,
    });
    let dots: Vec<(f64, f64)> = mine
        .iter()
        .map(|p| (px(cost(p)), py(p.day_median)))
        .collect();
    let names: Vec<String> = mine.iter().map(|p| p.name.clone()).collect();
    let placed = place_labels(
        &dots,
        &names,
        (x0 + 1.0, y0 + 1.0, x0 + pw - 1.0, y0 + ph - 1.0),
    );
    for (i, p) in mine.iter().enumerate() {
        let (x, y) = dots[i];
        let (b, leader) = placed[i];
        let rgb = if p.name == "default" { RED } else { BLUE };
        if leader {
            let lx = if b.0 > x { b.0 } else { b.2 };
            shapes.push(Shape::Line {
                points: vec![(x, y), (lx, (b.1 + b.3) / 2.0)],
                rgb: GREY,
                width: 0.75,
            });
        }
        shapes.push(Shape::Dot { x, y, rgb });
        shapes.push(Shape::Text {
            x: b.0,
            y: (b.1 + b.3) / 2.0,
            text: p.name.clone(),
            size: LABEL_SIZE,
            anchor: Anchor::Start,
            rgb: BLACK,
        });
    }
}

/// Escapes text for SVG.
fn xml_escape(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The chart as SVG, written by hand.
pub fn svg(points: &[Point]) -> String {
    let (w, h, shapes) = layout(points);
    let colour = |c: (u8, u8, u8)| format!("rgb({},{},{})", c.0, c.1, c.2);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"DejaVu Sans, sans-serif\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    for shape in &shapes {
        s.push_str(&match shape {
            Shape::Line { points, rgb, width } => {
                let p: Vec<String> = points.iter().map(|(x, y)| format!("{x:.1},{y:.1}")).collect();
                format!(
                    "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{width}\"/>\n",
                    p.join(" "),
                    colour(*rgb)
                )
            }
            Shape::Frame { x, y, w, h } => format!(
                "<rect x=\"{x:.1}\" y=\"{y:.1}\" width=\"{w:.1}\" height=\"{h:.1}\" fill=\"none\" stroke=\"black\"/>\n"
            ),
            Shape::Dot { x, y, rgb } => format!(
                "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"{DOT}\" fill=\"{}\"/>\n",
                colour(*rgb)
            ),
            Shape::Text { x, y, text, size, anchor, rgb } => format!(
                "<text x=\"{x:.1}\" y=\"{y:.1}\" font-size=\"{size}\" dominant-baseline=\"central\" text-anchor=\"{}\" fill=\"{}\">{}</text>\n",
                match anchor {
                    Anchor::Start => "start",
                    Anchor::Middle => "middle",
                    Anchor::End => "end",
                },
                colour(*rgb),
                xml_escape(text)
            ),
        });
    }
    s.push_str("</svg>\n");
    s
}

/// The chart as PNG, drawn with plotters from the same layout as [`svg`].
pub fn png(points: &[Point]) -> Result<Vec<u8>, String> {
    use plotters::prelude::*;
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    chart_font()?;
    let (w, h, shapes) = layout(points);
    let (w, h) = (w as u32, h as u32);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    let err = |e: &dyn std::fmt::Debug| format!("drawing the chart: {e:?}");
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let at = |x: f64, y: f64| (x.round() as i32, y.round() as i32);
        for shape in &shapes {
            match shape {
                Shape::Line { points, rgb, width } => {
                    let c = RGBColor(rgb.0, rgb.1, rgb.2);
                    let style = c.stroke_width(width.round().max(1.0) as u32);
                    let p: Vec<(i32, i32)> = points.iter().map(|&(x, y)| at(x, y)).collect();
                    root.draw(&PathElement::new(p, style))
                        .map_err(|e| err(&e))?;
                }
                Shape::Frame { x, y, w, h } => {
                    root.draw(&Rectangle::new(
                        [at(*x, *y), at(x + w, y + h)],
                        BLACK.stroke_width(1),
                    ))
                    .map_err(|e| err(&e))?;
                }
                Shape::Dot { x, y, rgb } => {
                    let c = RGBColor(rgb.0, rgb.1, rgb.2);
                    root.draw(&Circle::new(at(*x, *y), DOT as i32, c.filled()))
                        .map_err(|e| err(&e))?;
                }
                Shape::Text {
                    x,
                    y,
                    text,
                    size,
                    anchor,
                    rgb,
                } => {
                    let c = RGBColor(rgb.0, rgb.1, rgb.2);
                    let h_pos = match anchor {
                        Anchor::Start => HPos::Left,
                        Anchor::Middle => HPos::Center,
                        Anchor::End => HPos::Right,
                    };
                    let style = ("sans-serif", *size)
                        .into_font()
                        .color(&c)
                        .pos(Pos::new(h_pos, VPos::Center));
                    root.draw(&Text::new(text.clone(), at(*x, *y), style))
                        .map_err(|e| err(&e))?;
                }
            }
        }
        root.present().map_err(|e| err(&e))?;
    }
    let mut out = Vec::new();
    image::ImageEncoder::write_image(
        image::codecs::png::PngEncoder::new(&mut out),
        &rgb,
        w,
        h,
        image::ExtendedColorType::Rgb8,
    )
    .map_err(|e| format!("encoding the chart: {e}"))?;
    Ok(out)
}

/// TrueType fonts tried for the PNG chart's text, in order (the
/// `SKYTABLES_CHART_FONT` variable names another).
pub const CHART_FONTS: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];

/// Registers a system TrueType font as plotters' "sans-serif" (once per
/// process); the path used, or why none could be.
fn chart_font() -> Result<&'static str, String> {
    static FONT: std::sync::OnceLock<Result<String, String>> = std::sync::OnceLock::new();
    FONT.get_or_init(|| {
        let env = std::env::var("SKYTABLES_CHART_FONT").ok();
        let candidates: Vec<String> = env
            .into_iter()
            .chain(CHART_FONTS.iter().map(|s| s.to_string()))
            .collect();
        for path in &candidates {
            if let Ok(bytes) = std::fs::read(path) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font(
                    "sans-serif",
                    plotters::style::FontStyle::Normal,
                    bytes,
                )
                .is_ok()
                {
                    return Ok(path.clone());
                }
            }
        }
        Err(format!(
            "no TrueType font for the chart's text (tried {}; set SKYTABLES_CHART_FONT or install fonts-dejavu-core)",
            candidates.join(", ")
        ))
    })
    .as_ref()
    .map(|s| s.as_str())
    .map_err(|e| e.clone())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_overlap_no_label_and_no_point_when_there_is_room() {
        // Ten points in a tight cluster and two apart, in a roomy panel.
        let mut dots: Vec<(f64, f64)> = (0..10)
            .map(|i| (300.0 + 3.0 * i as f64, 200.0 + 2.0 * i as f64))
            .collect();
        dots.push((100.0, 100.0));
        dots.push((500.0, 350.0));
        let labels: Vec<String> = (0..dots.len()).map(|i| format!("setting {i}")).collect();
        let panel = (0.0, 0.0, 600.0, 400.0);
        let placed = place_labels(&dots, &labels, panel);
        for (i, (a, _)) in placed.iter().enumerate() {
            assert!(a.0 >= panel.0 && a.2 <= panel.2 && a.1 >= panel.1 && a.3 <= panel.3);
            for (j, (b, _)) in placed.iter().enumerate() {
                if i != j {
                    assert_eq!(overlap(*a, *b), 0.0, "labels {i} and {j}");
                }
            }
            for (j, &(x, y)) in dots.iter().enumerate() {
                let dot = (x - DOT, y - DOT, x + DOT, y + DOT);
                assert_eq!(overlap(*a, dot), 0.0, "label {i} over point {j}");
            }
        }
        // The lone points keep their labels beside them.
        assert!(!placed[10].1 && !placed[11].1);
    }

    #[test]
    fn axis_ticks_are_round_and_cover_the_range() {
        assert_eq!(linear_ticks(11.0), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        assert_eq!(
            linear_ticks(270.0),
            vec![0.0, 50.0, 100.0, 150.0, 200.0, 250.0]
        );
        let t: Vec<f64> = log_ticks(-3.0, -1.0).iter().map(|t| t.0).collect();
        assert_eq!(t.len(), 7);
        assert!((t[0] - 1e-3).abs() < 1e-12 && (t[6] - 0.1).abs() < 1e-12);
        assert_eq!(percent_text(0.002), "0.2 %");
        assert_eq!(percent_text(0.05), "5 %");
        assert_eq!(tick_text(2.5), "2.5");
    }
}
