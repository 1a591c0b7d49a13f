//! Plots as SVG, written directly: stacked panels of time series with axes, ticks and a
//! legend. No plotting dependency is needed for line charts.

use std::fmt::Write;

pub struct Series<'a> {
    pub label: &'a str,
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub color: &'a str,
    /// SVG stroke-dasharray (e.g. "6,3" for a reference), or "" for a solid line.
    pub dash: &'a str,
}

/// A horizontal line across a panel (a limit), labelled at its right end.
pub struct Level {
    pub y: f64,
    pub label: String,
}

pub struct Panel<'a> {
    pub title: String,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: Vec<Series<'a>>,
    pub levels: Vec<Level>,
}

const WIDTH: f64 = 1100.0;
const LEFT: f64 = 78.0;
const RIGHT: f64 = 22.0;
const GAP: f64 = 84.0;
const PANEL_HEIGHT: f64 = 170.0;
/// Panel title and legend row above each plot box; tick labels and x-label below.
const PANEL_HEAD: f64 = 40.0;
const PANEL_FOOT: f64 = 48.0;
const FONT: f64 = 12.0;

/// A rough width of a text in the sans-serif font at `size` px (average glyph 0.56 em).
fn text_width(s: &str, size: f64) -> f64 {
    s.chars().count() as f64 * size * 0.56
}

/// Splits a text into lines no wider than `width` at `size` px, at spaces.
fn wrap(s: &str, width: f64, size: f64) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in s.split(' ') {
        match lines.last_mut() {
            Some(l) if text_width(&format!("{l} {word}"), size) <= width => {
                l.push(' ');
                l.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = (hi - lo).max(1e-300);
    let raw = span / n as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * step {
        out.push(if t.abs() < 1e-12 * step { 0.0 } else { t });
        t += step;
    }
    out
}

fn fmt_tick(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e4 || v.abs() < 1e-3 {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// At most `max_points` per series: min/max decimation keeps peaks visible.
fn decimate(x: &[f64], y: &[f64], max_points: usize) -> Vec<(f64, f64)> {
    if x.len() <= max_points {
        return x.iter().copied().zip(y.iter().copied()).collect();
    }
    let bucket = x.len().div_ceil(max_points / 2);
    let mut out = Vec::with_capacity(max_points + 2);
    for chunk in (0..x.len()).collect::<Vec<_>>().chunks(bucket) {
        let (mut lo, mut hi) = (chunk[0], chunk[0]);
        for &i in chunk {
            if y[i] < y[lo] {
                lo = i;
            }
            if y[i] > y[hi] {
                hi = i;
            }
        }
        let (a, b) = if lo < hi { (lo, hi) } else { (hi, lo) };
        out.push((x[a], y[a]));
        out.push((x[b], y[b]));
    }
    out
}

/// Panels in a grid of `columns` columns, each with its own x-axis label; the legend of
/// a panel is a row between its title and its plot box, so it never covers a curve.
pub fn render(title: &str, columns: usize, panels: &[Panel]) -> String {
    let columns = columns.max(1);
    let rows = panels.len().div_ceil(columns);
    let title_lines = wrap(title, WIDTH - 40.0, 15.0);
    let top = 14.0 + 19.0 * title_lines.len() as f64;
    let cell_w = (WIDTH - GAP * (columns as f64 - 1.0)) / columns as f64;
    let pw = cell_w - LEFT - RIGHT;
    let row_h = PANEL_HEAD + PANEL_HEIGHT + PANEL_FOOT;
    let height = top + rows as f64 * row_h + 6.0;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{height}" viewBox="0 0 {WIDTH} {height}" font-family="sans-serif" font-size="{FONT}">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    for (i, line) in title_lines.iter().enumerate() {
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" font-size="15" text-anchor="middle">{}</text>"#,
            WIDTH / 2.0,
            20.0 + 19.0 * i as f64,
            escape(line)
        );
    }
    for (p, panel) in panels.iter().enumerate() {
        let x0 = (p % columns) as f64 * (cell_w + GAP);
        let y0 = top + (p / columns) as f64 * row_h;
        let (left, box_top, ph) = (x0 + LEFT, y0 + PANEL_HEAD, PANEL_HEIGHT);
        let all_x = panel.series.iter().flat_map(|s| s.x.iter().copied());
        let all_y = panel
            .series
            .iter()
            .flat_map(|s| s.y.iter().copied())
            .chain(panel.levels.iter().map(|l| l.y))
            .filter(|v| v.is_finite());
        let (xmin, xmax) = all_x.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        let (mut ymin, mut ymax) = all_y.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        if ymax.partial_cmp(&ymin) != Some(std::cmp::Ordering::Greater) {
            ymin -= 1.0;
            ymax += 1.0;
        }
        let pad = 0.06 * (ymax - ymin);
        let (ymin, ymax) = (ymin - pad, ymax + pad);
        let sx = |x: f64| left + (x - xmin) / (xmax - xmin).max(1e-300) * pw;
        let sy = |y: f64| box_top + (ymax - y) / (ymax - ymin) * ph;
        let _ = writeln!(
            s,
            r#"<text x="{left}" y="{}" font-size="13" font-weight="bold">{}</text>"#,
            y0 + 13.0,
            escape(&panel.title)
        );
        // Legend row, right-aligned above the box; wraps to the left edge if it must.
        let entries: Vec<(f64, &Series)> =
            panel.series.iter().map(|se| (34.0 + text_width(se.label, FONT), se)).collect();
        let mut lx = left + pw - entries.iter().map(|e| e.0).sum::<f64>();
        lx = lx.max(left);
        let ly = y0 + 30.0;
        for (w, se) in entries {
            let _ = writeln!(
                s,
                r#"<line x1="{lx:.1}" x2="{:.1}" y1="{ly}" y2="{ly}" stroke="{}" stroke-width="2" stroke-dasharray="{}"/>"#,
                lx + 22.0,
                se.color,
                se.dash
            );
            let _ = writeln!(s, r#"<text x="{:.1}" y="{}">{}</text>"#, lx + 26.0, ly + 4.0, escape(se.label));
            lx += w;
        }
        let _ = writeln!(
            s,
            r##"<rect x="{left}" y="{box_top}" width="{pw:.1}" height="{ph}" fill="none" stroke="#444"/>"##
        );
        for t in nice_ticks(ymin, ymax, 5) {
            let y = sy(t);
            let _ = writeln!(s, r##"<line x1="{left}" x2="{:.1}" y1="{y:.1}" y2="{y:.1}" stroke="#ddd"/>"##, left + pw);
            let _ =
                writeln!(s, r#"<text x="{}" y="{:.1}" text-anchor="end">{}</text>"#, left - 5.0, y + 4.0, fmt_tick(t));
        }
        for t in nice_ticks(xmin, xmax, if columns > 1 { 6 } else { 10 }) {
            let x = sx(t);
            let _ =
                writeln!(s, r##"<line x1="{x:.1}" x2="{x:.1}" y1="{box_top}" y2="{}" stroke="#eee"/>"##, box_top + ph);
            let _ = writeln!(
                s,
                r#"<text x="{x:.1}" y="{}" text-anchor="middle">{}</text>"#,
                box_top + ph + 15.0,
                fmt_tick(t)
            );
        }
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{}" text-anchor="middle">{}</text>"#,
            left + pw / 2.0,
            box_top + ph + 32.0,
            escape(panel.x_label)
        );
        let (yl_x, yl_y) = (x0 + 16.0, box_top + ph / 2.0);
        let _ = writeln!(
            s,
            r#"<text x="{yl_x}" y="{yl_y:.1}" transform="rotate(-90 {yl_x} {yl_y:.1})" text-anchor="middle">{}</text>"#,
            escape(panel.y_label)
        );
        for level in &panel.levels {
            let y = sy(level.y);
            let _ = writeln!(
                s,
                r##"<line x1="{left}" x2="{:.1}" y1="{y:.1}" y2="{y:.1}" stroke="#000" stroke-width="1" stroke-dasharray="2,3"/>"##,
                left + pw
            );
            let below = level.y > 0.5 * (ymin + ymax);
            let _ = writeln!(
                s,
                r##"<text x="{:.1}" y="{:.1}" text-anchor="end" font-size="11" fill="#333">{}</text>"##,
                left + pw - 4.0,
                if below { y + 12.0 } else { y - 4.0 },
                escape(&level.label)
            );
        }
        let _ = writeln!(
            s,
            r#"<clipPath id="c{p}"><rect x="{left}" y="{box_top}" width="{pw:.1}" height="{ph}"/></clipPath>"#
        );
        for series in &panel.series {
            let pts = decimate(series.x, series.y, 2000);
            let mut d = String::new();
            for (i, (x, y)) in pts.iter().enumerate() {
                let _ = write!(d, "{}{:.1},{:.1}", if i == 0 { "M" } else { " L" }, sx(*x), sy(*y));
            }
            let _ = writeln!(
                s,
                r#"<path d="{d}" fill="none" stroke="{}" stroke-width="1.4" stroke-dasharray="{}" clip-path="url(#c{p})"/>"#,
                series.color, series.dash
            );
        }
    }
    s.push_str("</svg>\n");
    s
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_titles_wrap_within_the_figure() {
        let title = "fig6-observer-mismatch: b-axis: phi_L 0 -> 6 deg, 10 s hold, back to 0; m_L = 800 kg; with and without observer (the paper's Fig. 6), and more words to wrap";
        let lines = wrap(title, WIDTH - 40.0, 15.0);
        assert!(lines.len() >= 2, "{lines:?}");
        assert!(lines.iter().all(|l| text_width(l, 15.0) <= WIDTH - 40.0), "{lines:?}");
        assert_eq!(lines.join(" "), title);
    }

    #[test]
    fn legends_lie_above_the_plot_box_and_every_panel_has_its_x_label() {
        let x = [0.0, 1.0, 2.0];
        let y = [0.0, 1.0, 0.5];
        let series = || vec![Series { label: "a long legend entry", x: &x, y: &y, color: "#000", dash: "" }];
        let panels = [
            Panel {
                title: "one".into(),
                x_label: "first x (s)",
                y_label: "y",
                series: series(),
                levels: vec![Level { y: 2.0, label: "limit".into() }],
            },
            Panel { title: "two".into(), x_label: "second x (m)", y_label: "y", series: series(), levels: Vec::new() },
        ];
        let svg = render("t", 2, &panels);
        assert!(svg.contains("first x (s)") && svg.contains("second x (m)") && svg.contains(">limit<"));
        // Legend text rows sit above the top of their plot box.
        let box_top: f64 = svg
            .split(r#"<rect x=""#)
            .nth(2)
            .and_then(|r| r.split(r#"y=""#).nth(1))
            .and_then(|r| r.split('"').next())
            .unwrap()
            .parse()
            .unwrap();
        let legend_y: f64 = svg
            .split(">a long legend entry<")
            .next()
            .unwrap()
            .rsplit(r#"y=""#)
            .next()
            .unwrap()
            .split('"')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(legend_y < box_top, "legend at {legend_y}, box from {box_top}");
    }
}
