//! Plots as SVG, written directly: stacked panels of time series with axes, ticks and a
//! legend. No plotting dependency is needed for line charts.

use std::fmt::Write;

pub struct Series<'a> {
    pub label: &'a str,
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub color: &'a str,
}

pub struct Panel<'a> {
    pub title: String,
    pub y_label: &'a str,
    pub series: Vec<Series<'a>>,
}

const WIDTH: f64 = 900.0;
const PANEL_HEIGHT: f64 = 220.0;
const LEFT: f64 = 80.0;
const RIGHT: f64 = 20.0;
const TOP: f64 = 30.0;
const BOTTOM: f64 = 40.0;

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

pub fn render(title: &str, x_label: &str, panels: &[Panel]) -> String {
    let height = TOP + panels.len() as f64 * (PANEL_HEIGHT + BOTTOM) + 10.0;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{height}" viewBox="0 0 {WIDTH} {height}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(s, r#"<text x="{}" y="20" font-size="15" text-anchor="middle">{}</text>"#, WIDTH / 2.0, escape(title));
    for (p, panel) in panels.iter().enumerate() {
        let y0 = TOP + p as f64 * (PANEL_HEIGHT + BOTTOM) + 10.0;
        let (pw, ph) = (WIDTH - LEFT - RIGHT, PANEL_HEIGHT - 20.0);
        let all_x = panel.series.iter().flat_map(|s| s.x.iter().copied());
        let all_y = panel.series.iter().flat_map(|s| s.y.iter().copied()).filter(|v| v.is_finite());
        let (xmin, xmax) = all_x.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        let (mut ymin, mut ymax) = all_y.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        if !(ymax > ymin) {
            ymin -= 1.0;
            ymax += 1.0;
        }
        let pad = 0.05 * (ymax - ymin);
        let (ymin, ymax) = (ymin - pad, ymax + pad);
        let sx = |x: f64| LEFT + (x - xmin) / (xmax - xmin).max(1e-300) * pw;
        let sy = |y: f64| y0 + 20.0 + (ymax - y) / (ymax - ymin) * ph;
        let _ = writeln!(s, r#"<text x="{LEFT}" y="{}" font-size="13">{}</text>"#, y0 + 12.0, escape(&panel.title));
        let _ = writeln!(s, r##"<rect x="{LEFT}" y="{}" width="{pw}" height="{ph}" fill="none" stroke="#444"/>"##, y0 + 20.0);
        for t in nice_ticks(ymin, ymax, 5) {
            let y = sy(t);
            let _ = writeln!(s, r##"<line x1="{LEFT}" x2="{}" y1="{y:.1}" y2="{y:.1}" stroke="#ddd"/>"##, LEFT + pw);
            let _ = writeln!(s, r#"<text x="{}" y="{:.1}" text-anchor="end">{}</text>"#, LEFT - 5.0, y + 4.0, fmt_tick(t));
        }
        for t in nice_ticks(xmin, xmax, 10) {
            let x = sx(t);
            let _ = writeln!(s, r##"<line x1="{x:.1}" x2="{x:.1}" y1="{}" y2="{}" stroke="#eee"/>"##, y0 + 20.0, y0 + 20.0 + ph);
            let _ = writeln!(s, r#"<text x="{x:.1}" y="{}" text-anchor="middle">{}</text>"#, y0 + 35.0 + ph, fmt_tick(t));
        }
        let _ = writeln!(
            s,
            r#"<text x="18" y="{:.1}" transform="rotate(-90 18 {:.1})" text-anchor="middle">{}</text>"#,
            y0 + 20.0 + ph / 2.0,
            y0 + 20.0 + ph / 2.0,
            escape(panel.y_label)
        );
        for (k, series) in panel.series.iter().enumerate() {
            let pts = decimate(series.x, series.y, 2000);
            let mut d = String::new();
            for (i, (x, y)) in pts.iter().enumerate() {
                let _ = write!(d, "{}{:.1},{:.1}", if i == 0 { "M" } else { " L" }, sx(*x), sy(*y));
            }
            let _ = writeln!(s, r#"<path d="{d}" fill="none" stroke="{}" stroke-width="1.3"/>"#, series.color);
            let lx = LEFT + pw - 180.0;
            let ly = y0 + 36.0 + 16.0 * k as f64;
            let _ = writeln!(s, r#"<line x1="{lx}" x2="{}" y1="{ly}" y2="{ly}" stroke="{}" stroke-width="2"/>"#, lx + 20.0, series.color);
            let _ = writeln!(s, r#"<text x="{}" y="{}">{}</text>"#, lx + 25.0, ly + 4.0, escape(series.label));
        }
    }
    let _ = writeln!(s, r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#, WIDTH / 2.0, height - 4.0, escape(x_label));
    s.push_str("</svg>\n");
    s
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}
