//! The time-against-error plot as SVG: two panels (warm step, cold solve), error on a log x
//! axis, time on a log y axis, one curve per scene through its tolerances.

use super::tradeoff::SceneResult;

const PANEL_W: f64 = 430.0;
const PANEL_H: f64 = 330.0;
const MARGIN_L: f64 = 62.0;
const MARGIN_T: f64 = 34.0;
const MARGIN_B: f64 = 46.0;
const GAP: f64 = 40.0;
const LEGEND_H: f64 = 86.0;
/// Errors below this are plotted at it (they are rounding).
pub const ERROR_FLOOR: f64 = 1e-16;
const COLOURS: [&str; 10] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf",
];

struct Axis {
    lo: f64,
    hi: f64,
}

impl Axis {
    /// Decades covering `values` (log10).
    fn covering(values: impl Iterator<Item = f64>) -> Axis {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in values.filter(|v| v.is_finite() && *v > 0.0) {
            lo = lo.min(v.log10().floor());
            hi = hi.max(v.log10().ceil());
        }
        if !lo.is_finite() {
            (lo, hi) = (0.0, 1.0);
        }
        if hi <= lo {
            hi = lo + 1.0;
        }
        Axis { lo, hi }
    }

    fn at(&self, v: f64, length: f64) -> f64 {
        (v.max(1e-300).log10() - self.lo) / (self.hi - self.lo) * length
    }
}

fn panel(
    svg: &mut String,
    x0: f64,
    title: &str,
    results: &[SceneResult],
    pick: &dyn Fn(&super::tradeoff::Point) -> (f64, f64),
) {
    let points = || results.iter().flat_map(|r| r.points.iter().map(pick));
    let xa = Axis::covering(points().map(|(e, _)| e.max(ERROR_FLOOR)));
    let ya = Axis::covering(points().map(|(_, t)| t));
    let (w, h) = (PANEL_W - MARGIN_L - 10.0, PANEL_H - MARGIN_T - MARGIN_B);
    let (left, top) = (x0 + MARGIN_L, MARGIN_T);
    svg.push_str(&format!(
        "<text x=\"{}\" y=\"20\" font-size=\"14\" text-anchor=\"middle\">{title}</text>\n",
        left + w / 2.0
    ));
    svg.push_str(&format!(
        "<rect x=\"{left}\" y=\"{top}\" width=\"{w}\" height=\"{h}\" fill=\"none\" stroke=\"#444\"/>\n"
    ));
    let mut d = xa.lo;
    while d <= xa.hi + 1e-9 {
        let x = left + xa.at(10f64.powf(d), w);
        svg.push_str(&format!(
            "<line x1=\"{x}\" y1=\"{top}\" x2=\"{x}\" y2=\"{}\" stroke=\"#ddd\"/>\
             <text x=\"{x}\" y=\"{}\" font-size=\"10\" text-anchor=\"middle\">1e{d}</text>\n",
            top + h,
            top + h + 14.0
        ));
        d += if xa.hi - xa.lo > 8.0 { 2.0 } else { 1.0 };
    }
    let mut d = ya.lo;
    while d <= ya.hi + 1e-9 {
        let y = top + h - ya.at(10f64.powf(d), h);
        svg.push_str(&format!(
            "<line x1=\"{left}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"#ddd\"/>\
             <text x=\"{}\" y=\"{}\" font-size=\"10\" text-anchor=\"end\">{}</text>\n",
            left + w,
            left - 4.0,
            y + 3.0,
            format_time(10f64.powf(d))
        ));
        d += 1.0;
    }
    svg.push_str(&format!(
        "<text x=\"{}\" y=\"{}\" font-size=\"11\" text-anchor=\"middle\">error against the \
         reference (relative; below {ERROR_FLOOR:.0e} plotted at it)</text>\n",
        left + w / 2.0,
        top + h + 32.0
    ));
    svg.push_str(&format!(
        "<text x=\"{}\" y=\"{}\" font-size=\"11\" text-anchor=\"middle\" \
         transform=\"rotate(-90 {} {})\">median time</text>\n",
        x0 + 14.0,
        top + h / 2.0,
        x0 + 14.0,
        top + h / 2.0
    ));
    for (k, r) in results.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let coords: Vec<(f64, f64)> = r
            .points
            .iter()
            .filter(|p| !p.tolerance.is_default())
            .map(|p| {
                let (e, t) = pick(p);
                (left + xa.at(e.max(ERROR_FLOOR), w), top + h - ya.at(t, h))
            })
            .collect();
        let path: Vec<String> = coords
            .iter()
            .map(|(x, y)| format!("{x:.1},{y:.1}"))
            .collect();
        svg.push_str(&format!(
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"1.5\"/>\n",
            path.join(" ")
        ));
        for (x, y) in &coords {
            svg.push_str(&format!(
                "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"2.5\" fill=\"{colour}\"/>\n"
            ));
        }
        // The defaults: a hollow square.
        for p in r.points.iter().filter(|p| p.tolerance.is_default()) {
            let (e, t) = pick(p);
            let (x, y) = (left + xa.at(e.max(ERROR_FLOOR), w), top + h - ya.at(t, h));
            svg.push_str(&format!(
                "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"8\" height=\"8\" fill=\"none\" \
                 stroke=\"{colour}\" stroke-width=\"1.5\"/>\n",
                x - 4.0,
                y - 4.0
            ));
        }
    }
}

fn format_time(us: f64) -> String {
    if us >= 1000.0 {
        format!("{} ms", us / 1000.0)
    } else if us >= 1.0 {
        format!("{us} us")
    } else {
        format!("{} ns", us * 1000.0)
    }
}

/// The SVG document.
pub fn svg(results: &[SceneResult]) -> String {
    let width = 2.0 * PANEL_W + GAP;
    let height = PANEL_H + LEGEND_H;
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" \
         viewBox=\"0 0 {width} {height}\" font-family=\"sans-serif\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    panel(
        &mut svg,
        0.0,
        "warm step (0.1 m vessel move)",
        results,
        &|p| (p.warm_error, p.warm.median),
    );
    panel(
        &mut svg,
        PANEL_W + GAP,
        "cold solve (from the deck's guesses)",
        results,
        &|p| (p.cold_error, p.cold.median),
    );
    let columns = 4;
    for (k, r) in results.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let x = 20.0 + (k % columns) as f64 * (width - 40.0) / columns as f64;
        let y = PANEL_H + 14.0 + (k / columns) as f64 * 18.0;
        svg.push_str(&format!(
            "<line x1=\"{x}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"{colour}\" \
             stroke-width=\"2\"/><text x=\"{}\" y=\"{}\" font-size=\"11\">{}</text>\n",
            x + 18.0,
            x + 22.0,
            y + 4.0,
            xml_escape(&r.name)
        ));
    }
    svg.push_str(&format!(
        "<text x=\"20\" y=\"{}\" font-size=\"10\">dots: tolerances 1e-4 ... 1e-12 (outer and \
         element); squares: the defaults. Tighter tolerance = further left.</text>\n",
        height - 8.0
    ));
    svg.push_str("</svg>\n");
    svg
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
