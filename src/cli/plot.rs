//! `--plot FILE.svg`: the solved line profiles, side view (x-z) and plan view (x-y), as SVG.

use msqs::deck::NodeKind;
use msqs::equilibrium::Solution;
use msqs::model::System;
use msqs::profile::global_profile;

const PANEL: f64 = 460.0; // drawing area of one panel [px]
const MARGIN: f64 = 60.0; // room for axis labels [px]
const COLORS: [&str; 6] = [
    "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf",
];

/// Maps metres to pixels for one panel, PANEL wide, with equal scales on both axes (its
/// height follows the data, at most PANEL).
struct Frame {
    origin: (f64, f64),
    min: (f64, f64),
    scale: f64,
    height: f64,
}

impl Frame {
    fn new(origin: (f64, f64), min: (f64, f64), max: (f64, f64)) -> Frame {
        let (wide, tall) = ((max.0 - min.0).max(1e-9), (max.1 - min.1).max(1e-9));
        let scale = (PANEL / wide).min(PANEL / tall);
        Frame {
            origin,
            min,
            scale,
            height: (tall * scale).max(120.0),
        }
    }

    fn width(&self) -> f64 {
        PANEL
    }

    fn map(&self, a: f64, b: f64) -> (f64, f64) {
        (
            self.origin.0 + (a - self.min.0) * self.scale,
            self.origin.1 + self.height - (b - self.min.1) * self.scale,
        )
    }
}

fn bounds(points: impl Iterator<Item = (f64, f64)>) -> ((f64, f64), (f64, f64)) {
    let mut min = (f64::INFINITY, f64::INFINITY);
    let mut max = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    for (a, b) in points {
        min = (min.0.min(a), min.1.min(b));
        max = (max.0.max(a), max.1.max(b));
    }
    let pad = 0.05 * (max.0 - min.0).max(max.1 - min.1).max(1.0);
    ((min.0 - pad, min.1 - pad), (max.0 + pad, max.1 + pad))
}

fn polyline(out: &mut String, frame: &Frame, points: &[(f64, f64)], color: &str) {
    let coords: Vec<String> = points
        .iter()
        .map(|&(a, b)| {
            let (x, y) = frame.map(a, b);
            format!("{x:.2},{y:.2}")
        })
        .collect();
    out.push_str(&format!(
        "<polyline fill=\"none\" stroke=\"{color}\" stroke-width=\"1.8\" points=\"{}\"/>\n",
        coords.join(" ")
    ));
}

fn axes(out: &mut String, frame: &Frame, title: &str, labels: (&str, &str)) {
    let (x0, y0) = frame.origin;
    out.push_str(&format!(
        "<rect x=\"{x0}\" y=\"{y0}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"none\" stroke=\"#888\"/>\n\
         <text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"15\">{title}</text>\n\
         <text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"12\">{}</text>\n\
         <text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"12\" transform=\"rotate(-90 {} {})\">{}</text>\n",
        frame.width(),
        frame.height,
        x0 + PANEL / 2.0,
        y0 - 12.0,
        x0 + PANEL / 2.0,
        y0 + frame.height + 40.0,
        labels.0,
        x0 - 45.0,
        y0 + frame.height / 2.0,
        x0 - 45.0,
        y0 + frame.height / 2.0,
        labels.1
    ));
    // Ticks at the corners: the extent of each axis in metres.
    let (w, h) = (frame.width(), frame.height);
    for (value, x, y, anchor) in [
        (frame.min.0, x0, y0 + h + 16.0, "start"),
        (frame.min.0 + w / frame.scale, x0 + w, y0 + h + 16.0, "end"),
        (frame.min.1, x0 - 4.0, y0 + h, "end"),
        (frame.min.1 + h / frame.scale, x0 - 4.0, y0 + 10.0, "end"),
    ] {
        out.push_str(&format!(
            "<text x=\"{x:.1}\" y=\"{y:.1}\" text-anchor=\"{anchor}\" font-size=\"11\">{value:.1}</text>\n"
        ));
    }
}

/// The SVG document for a solved system.
pub fn svg(system: &System, solution: &Solution, title: &str) -> String {
    let profiles: Vec<Vec<[f64; 5]>> = (0..system.elements.len())
        .map(|i| global_profile(system, solution, i, 60))
        .collect();
    let all = || profiles.iter().flatten();
    let depth = system.environment.depth;
    let (side_min, side_max) = bounds(
        all()
            .map(|p| (p[1], p[3]))
            .chain([(all().map(|p| p[1]).fold(0.0, f64::min), -depth)]),
    );
    let (plan_min, plan_max) = bounds(all().map(|p| (p[1], p[2])));
    let side = Frame::new((MARGIN, MARGIN), side_min, side_max);
    let plan = Frame::new((2.0 * MARGIN + PANEL + 20.0, MARGIN), plan_min, plan_max);
    let width = 3.0 * MARGIN + 2.0 * PANEL + 20.0;
    let height = 2.0 * MARGIN + side.height.max(plan.height) + 30.0;
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" \
         font-family=\"sans-serif\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <text x=\"{MARGIN}\" y=\"22\" font-size=\"14\">msqs: {}</text>\n",
        title.replace('&', "&amp;").replace('<', "&lt;")
    );
    axes(&mut out, &side, "side view", ("x [m]", "z [m]"));
    axes(&mut out, &plan, "plan view", ("x [m]", "y [m]"));
    // The seabed in the side view.
    let (sx0, sy) = side.map(side_min.0, -depth);
    let (sx1, _) = side.map(side_max.0, -depth);
    out.push_str(&format!(
        "<line x1=\"{sx0:.2}\" y1=\"{sy:.2}\" x2=\"{sx1:.2}\" y2=\"{sy:.2}\" stroke=\"#a0522d\" stroke-width=\"2\"/>\n"
    ));
    for (i, points) in profiles.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        let xz: Vec<(f64, f64)> = points.iter().map(|p| (p[1], p[3])).collect();
        let xy: Vec<(f64, f64)> = points.iter().map(|p| (p[1], p[2])).collect();
        polyline(&mut out, &side, &xz, color);
        polyline(&mut out, &plan, &xy, color);
    }
    for (i, node) in system.nodes.iter().enumerate() {
        let p = solution.positions[i];
        let fill = match node.kind {
            NodeKind::Fix => "#444",
            NodeKind::Connect => "white",
            NodeKind::Vessel => "#e6b800",
        };
        for (frame, (a, b)) in [(&side, (p[0], p[2])), (&plan, (p[0], p[1]))] {
            let (x, y) = frame.map(a, b);
            out.push_str(&format!(
                "<circle cx=\"{x:.2}\" cy=\"{y:.2}\" r=\"3.5\" fill=\"{fill}\" stroke=\"black\"/>\n\
                 <text x=\"{:.2}\" y=\"{:.2}\" font-size=\"10\">{}</text>\n",
                x + 5.0,
                y - 5.0,
                node.id
            ));
        }
    }
    out.push_str("</svg>\n");
    out
}
