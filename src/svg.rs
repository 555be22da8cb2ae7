//! A small SVG plot writer: linear and log axes, ticks, labels, legend, markers, lines and error
//! bars (vertical, horizontal and the diagonal bars of the onset diagram).
//!
//! Hand-written rather than drawn with plotters because the report's browser test, and scripts
//! that read the plots, need structure in the SVG: each series is a `<g class="series"
//! data-series="…" data-origin="…" data-points="N">` and each data point an element of class
//! `point` carrying its values. plotters emits anonymous paths and text and cannot tag them, and
//! post-processing its output would mean guessing which path belongs to which series. Diagonal
//! error bars are not among plotters' element types either. Every plot can also write the CSV of
//! exactly the series it draws, so the numbers behind a figure are always beside it.

use std::fmt::Write as _;

/// How an axis maps values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    Linear,
    Log,
}

/// One axis.
#[derive(Debug, Clone)]
pub struct Axis {
    /// Label shown on the plot, with units (`impact speed U (m/s)`).
    pub label: String,
    /// Column name in the CSV, with units (`impact_speed_m_s`).
    pub csv_name: String,
    pub scale: Scale,
    /// Fixed range; `None` fits the data with a margin.
    pub range: Option<(f64, f64)>,
}

impl Axis {
    pub fn new(label: &str, csv_name: &str, scale: Scale) -> Self {
        Axis { label: label.into(), csv_name: csv_name.into(), scale, range: None }
    }
    pub fn with_range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some((lo, hi));
        self
    }
}

/// Marker shapes, so series differ by more than colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    Circle,
    Square,
    Triangle,
    TriangleDown,
    Diamond,
    Cross,
    /// No visible marker (a curve or a reference line); the point element is still there.
    None,
}

/// One data point with optional error bars.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub x_err: Option<(f64, f64)>,
    pub y_err: Option<(f64, f64)>,
    /// A diagonal error bar from one end to the other, (x, y) each.
    pub diagonal: Option<((f64, f64), (f64, f64))>,
    /// Shown as a tooltip and written in the CSV.
    pub label: String,
}

impl Point {
    pub fn xy(x: f64, y: f64) -> Self {
        Point { x, y, ..Default::default() }
    }
    pub fn labelled(mut self, label: impl Into<String>) -> Self {
        self.label = label.into();
        self
    }
}

/// A named set of points drawn alike.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Where the data come from: `measured`, `synthetic-camera analysis`, `simulated`, `fit`,
    /// `reference`. Shown in the legend and written in the SVG and the CSV.
    pub origin: String,
    pub color: String,
    pub marker: Marker,
    /// Join the points with a line (in the order given).
    pub line: bool,
    pub dashed: bool,
    pub filled: bool,
    /// Write each point's label beside it on the plot (not only in its tooltip).
    pub annotate: bool,
    pub points: Vec<Point>,
}

impl Series {
    pub fn new(name: impl Into<String>, origin: impl Into<String>, color: &str) -> Self {
        Series {
            name: name.into(),
            origin: origin.into(),
            color: color.into(),
            marker: Marker::Circle,
            line: false,
            dashed: false,
            filled: true,
            annotate: false,
            points: vec![],
        }
    }
    /// Name every point on the plot by its label.
    pub fn annotated(mut self) -> Self {
        self.annotate = true;
        self
    }
    pub fn marker(mut self, m: Marker) -> Self {
        self.marker = m;
        self
    }
    pub fn line(mut self, dashed: bool) -> Self {
        self.line = true;
        self.dashed = dashed;
        self
    }
    pub fn hollow(mut self) -> Self {
        self.filled = false;
        self
    }
    pub fn points(mut self, p: Vec<Point>) -> Self {
        self.points = p;
        self
    }
}

/// A plot: axes and series, drawn to SVG text.
#[derive(Debug, Clone)]
pub struct Plot {
    /// Stable identifier (`state_diagram`), used for file names and `data-plot`.
    pub id: String,
    pub title: String,
    pub x: Axis,
    pub y: Axis,
    pub series: Vec<Series>,
    pub width: f64,
    pub height: f64,
}

/// Data values to SVG user units for one drawn [`Plot`]: per axis its scale, its value range and
/// the pixel positions of the range's ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mapping {
    x: (Scale, (f64, f64), (f64, f64)),
    y: (Scale, (f64, f64), (f64, f64)),
}

impl Mapping {
    fn map((scale, (lo, hi), (a, b)): (Scale, (f64, f64), (f64, f64)), v: f64) -> f64 {
        let t = match scale {
            Scale::Linear => (v - lo) / (hi - lo),
            Scale::Log => (v.log10() - lo.log10()) / (hi.log10() - lo.log10()),
        };
        a + t * (b - a)
    }

    /// The x position of value `v`.
    pub fn x_px(&self, v: f64) -> f64 {
        Self::map(self.x, v)
    }

    /// The y position of value `v`.
    pub fn y_px(&self, v: f64) -> f64 {
        Self::map(self.y, v)
    }

    /// The y positions of the value range's ends (bottom, top).
    pub fn y_ends_px(&self) -> (f64, f64) {
        self.y.2
    }
}

/// A colour cycle that stays distinguishable for the colour-blind (Okabe–Ito).
pub const PALETTE: [&str; 8] =
    ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442"];

const MARGIN_LEFT: f64 = 80.0;
const MARGIN_TOP: f64 = 40.0;
/// The width of a bold Helvetica character, in em, on average and a little over: what a
/// title's width is estimated by (an SVG cannot measure its text).
const TITLE_EM: f64 = 0.6;

/// The estimated width of a title's line at `font` px.
fn title_width(s: &str, font: f64) -> f64 {
    s.chars().count() as f64 * font * TITLE_EM
}
const MARGIN_BOTTOM: f64 = 60.0;
const LEGEND_WIDTH: f64 = 260.0;

impl Plot {
    pub fn new(id: &str, title: &str, x: Axis, y: Axis) -> Self {
        Plot { id: id.into(), title: title.into(), x, y, series: vec![], width: 900.0, height: 520.0 }
    }

    /// The title in lines that fit the plot's width, and their font size: one line at 17 px
    /// when it fits, else up to two at 14 px, else as many as it takes at 12 px.
    fn title_lines(&self) -> (Vec<String>, f64) {
        let avail = self.width - 20.0;
        if title_width(&self.title, 17.0) <= avail {
            return (vec![self.title.clone()], 17.0);
        }
        for font in [14.0, 12.0] {
            let per_line = (avail / (font * TITLE_EM)).floor() as usize;
            let lines = wrap(&self.title, per_line.max(10));
            if lines.len() <= 2 || font == 12.0 {
                return (lines, font);
            }
        }
        unreachable!()
    }

    /// The top of the plot area: below the title's lines.
    fn top(&self) -> f64 {
        let (lines, font) = self.title_lines();
        MARGIN_TOP.max(24.0 + font * 1.25 * (lines.len() as f64 - 1.0) + 12.0)
    }

    /// Whether a point can be drawn on these axes (finite, positive on log axes).
    fn drawable(&self, p: &Point) -> bool {
        ok(self.x.scale, p.x) && ok(self.y.scale, p.y)
    }

    /// Number of drawable points per series, as the SVG will carry them.
    pub fn drawn_points(&self) -> Vec<usize> {
        self.series.iter().map(|s| s.points.iter().filter(|p| self.drawable(p)).count()).collect()
    }

    fn data_range(&self, axis_x: bool) -> (f64, f64) {
        let (axis, mut lo, mut hi) =
            (if axis_x { &self.x } else { &self.y }, f64::INFINITY, f64::NEG_INFINITY);
        if let Some(r) = axis.range {
            return r;
        }
        let mut push = |v: f64| {
            if ok(axis.scale, v) {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        };
        for s in &self.series {
            for p in s.points.iter().filter(|p| self.drawable(p)) {
                let (v, err) = if axis_x { (p.x, p.x_err) } else { (p.y, p.y_err) };
                push(v);
                if let Some((a, b)) = err {
                    push(a);
                    push(b);
                }
                if let Some(((x1, y1), (x2, y2))) = p.diagonal {
                    if axis_x {
                        push(x1);
                        push(x2);
                    } else {
                        push(y1);
                        push(y2);
                    }
                }
            }
        }
        if !lo.is_finite() {
            return if axis.scale == Scale::Log { (0.1, 10.0) } else { (0.0, 1.0) };
        }
        match axis.scale {
            Scale::Log => {
                let (l, h) = (lo.log10(), hi.log10());
                let pad = ((h - l) * 0.06).max(0.15);
                (10f64.powf(l - pad), 10f64.powf(h + pad))
            }
            Scale::Linear => {
                if lo == hi {
                    let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
                    (lo - d, hi + d)
                } else {
                    let pad = (hi - lo) * 0.06;
                    (lo - pad, hi + pad)
                }
            }
        }
    }

    /// Where data values land in the SVG (its user units, as `to_svg` draws them), for marks
    /// a page adds on top of the plot.
    pub fn mapping(&self) -> Mapping {
        Mapping {
            x: (self.x.scale, self.data_range(true), (MARGIN_LEFT, self.width - LEGEND_WIDTH)),
            y: (self.y.scale, self.data_range(false), (self.height - MARGIN_BOTTOM, self.top())),
        }
    }

    /// The SVG text.
    pub fn to_svg(&self) -> String {
        let (w, h) = (self.width, self.height);
        let (px0, px1) = (MARGIN_LEFT, w - LEGEND_WIDTH);
        let (py0, py1) = (self.top(), h - MARGIN_BOTTOM);
        let m = self.mapping();
        let ((xlo, xhi), (ylo, yhi)) = (m.x.1, m.y.1);
        let mx = |v: f64| m.x_px(v);
        let my = |v: f64| m.y_px(v);
        let clip = format!("clip-{}", self.id);
        let mut s = String::new();
        let _ = write!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" class="plot" data-plot="{id}" viewBox="0 0 {w} {h}" width="{w}" height="{h}" font-family="Helvetica, Arial, sans-serif" font-size="14">"#,
            id = esc(&self.id)
        );
        let _ = write!(s, r#"<title>{}</title>"#, esc(&self.title));
        let _ = write!(s, r#"<rect x="0" y="0" width="{w}" height="{h}" fill="white"/>"#);
        let _ = write!(
            s,
            r#"<defs><clipPath id="{clip}"><rect x="{px0}" y="{py0}" width="{}" height="{}"/></clipPath></defs>"#,
            px1 - px0,
            py1 - py0
        );
        let (lines, font) = self.title_lines();
        // One line that fits over the plot area sits above it; longer titles span the width.
        let centre = if lines.len() == 1 && title_width(&lines[0], font) <= px1 - px0 {
            (px0 + px1) / 2.0
        } else {
            w / 2.0
        };
        for (i, line) in lines.iter().enumerate() {
            let _ = write!(
                s,
                r#"<text class="title" x="{centre}" y="{:.1}" text-anchor="middle" font-size="{font}" font-weight="bold">{}</text>"#,
                24.0 + font * 1.25 * i as f64 - if lines.len() > 1 { 4.0 } else { 0.0 },
                esc(line)
            );
        }
        // Axes, grid, ticks.
        let _ = write!(s, r#"<g class="axes">"#);
        for (v, major) in ticks(self.x.scale, xlo, xhi) {
            let x = mx(v);
            let (len, col) = if major { (7.0, "#dddddd") } else { (4.0, "#f0f0f0") };
            let _ = write!(s, r#"<line x1="{x:.2}" y1="{py0}" x2="{x:.2}" y2="{py1}" stroke="{col}"/>"#);
            let _ = write!(
                s,
                r#"<line x1="{x:.2}" y1="{py1}" x2="{x:.2}" y2="{:.2}" stroke="black"/>"#,
                py1 + len
            );
            if major {
                let _ = write!(
                    s,
                    r#"<text x="{x:.2}" y="{:.2}" text-anchor="middle">{}</text>"#,
                    py1 + 22.0,
                    tick_label(v)
                );
            }
        }
        for (v, major) in ticks(self.y.scale, ylo, yhi) {
            let y = my(v);
            let (len, col) = if major { (7.0, "#dddddd") } else { (4.0, "#f0f0f0") };
            let _ = write!(s, r#"<line x1="{px0}" y1="{y:.2}" x2="{px1}" y2="{y:.2}" stroke="{col}"/>"#);
            let _ = write!(
                s,
                r#"<line x1="{:.2}" y1="{y:.2}" x2="{px0}" y2="{y:.2}" stroke="black"/>"#,
                px0 - len
            );
            if major {
                let _ = write!(
                    s,
                    r#"<text x="{:.2}" y="{:.2}" text-anchor="end">{}</text>"#,
                    px0 - 10.0,
                    y + 5.0,
                    tick_label(v)
                );
            }
        }
        let _ = write!(
            s,
            r#"<rect x="{px0}" y="{py0}" width="{}" height="{}" fill="none" stroke="black"/>"#,
            px1 - px0,
            py1 - py0
        );
        let _ = write!(
            s,
            r#"<text class="xlabel" x="{}" y="{}" text-anchor="middle" font-size="15">{}</text>"#,
            (px0 + px1) / 2.0,
            h - 14.0,
            esc(&self.x.label)
        );
        let _ = write!(
            s,
            r#"<text class="ylabel" x="18" y="{y}" text-anchor="middle" font-size="15" transform="rotate(-90 18 {y})">{}</text>"#,
            esc(&self.y.label),
            y = (py0 + py1) / 2.0
        );
        let _ = write!(s, "</g>");
        // Series.
        for ser in &self.series {
            let pts: Vec<&Point> = ser.points.iter().filter(|p| self.drawable(p)).collect();
            let _ = write!(
                s,
                r#"<g class="series" data-series="{}" data-origin="{}" data-points="{}" data-dropped="{}" clip-path="url(#{clip})">"#,
                esc(&ser.name),
                esc(&ser.origin),
                pts.len(),
                ser.points.len() - pts.len()
            );
            let dash = if ser.dashed { r#" stroke-dasharray="7 5""# } else { "" };
            if ser.line && pts.len() > 1 {
                let d: Vec<String> = pts.iter().map(|p| format!("{:.2},{:.2}", mx(p.x), my(p.y))).collect();
                let _ = write!(
                    s,
                    r#"<polyline class="curve" points="{}" fill="none" stroke="{}" stroke-width="2"{dash}/>"#,
                    d.join(" "),
                    ser.color
                );
            }
            for p in &pts {
                let bar = |s: &mut String, x1: f64, y1: f64, x2: f64, y2: f64| {
                    let _ = write!(
                        s,
                        r#"<line class="errorbar" x1="{x1:.2}" y1="{y1:.2}" x2="{x2:.2}" y2="{y2:.2}" stroke="{}" stroke-width="1.5"/>"#,
                        ser.color
                    );
                };
                if let Some((lo, hi)) = p.y_err {
                    if ok(self.y.scale, lo) && ok(self.y.scale, hi) {
                        let x = mx(p.x);
                        bar(&mut s, x, my(lo), x, my(hi));
                        bar(&mut s, x - 4.0, my(lo), x + 4.0, my(lo));
                        bar(&mut s, x - 4.0, my(hi), x + 4.0, my(hi));
                    }
                }
                if let Some((lo, hi)) = p.x_err {
                    if ok(self.x.scale, lo) && ok(self.x.scale, hi) {
                        let y = my(p.y);
                        bar(&mut s, mx(lo), y, mx(hi), y);
                    }
                }
                if let Some(((x1, y1), (x2, y2))) = p.diagonal {
                    if [
                        ok(self.x.scale, x1),
                        ok(self.x.scale, x2),
                        ok(self.y.scale, y1),
                        ok(self.y.scale, y2),
                    ]
                    .iter()
                    .all(|b| *b)
                    {
                        bar(&mut s, mx(x1), my(y1), mx(x2), my(y2));
                        for (x, y) in [(x1, y1), (x2, y2)] {
                            let _ = write!(
                                s,
                                r#"<circle class="errorbar-end" cx="{:.2}" cy="{:.2}" r="2.5" fill="{}"/>"#,
                                mx(x),
                                my(y),
                                ser.color
                            );
                        }
                    }
                }
                let title = if p.label.is_empty() {
                    format!("{}: ({}, {})", ser.name, num(p.x), num(p.y))
                } else {
                    format!("{}: {} ({}, {})", ser.name, p.label, num(p.x), num(p.y))
                };
                let _ = write!(
                    s,
                    "{}",
                    marker_svg(ser.marker, mx(p.x), my(p.y), &ser.color, ser.filled, p, &esc(&title))
                );
            }
            let _ = write!(s, "</g>");
        }
        point_labels(&mut s, self, &mx, &my, (px0, px1, py0, py1));
        // Legend, outside the plot area so it never hides data.
        let lx = px1 + 18.0;
        let _ = write!(s, r#"<g class="legend">"#);
        let mut ly = py0 + 8.0;
        for ser in &self.series {
            let dash = if ser.dashed { r#" stroke-dasharray="7 5""# } else { "" };
            if ser.line || ser.marker == Marker::None {
                let _ = write!(
                    s,
                    r#"<line x1="{lx}" y1="{ly}" x2="{}" y2="{ly}" stroke="{}" stroke-width="2"{dash}/>"#,
                    lx + 26.0,
                    ser.color
                );
            }
            if ser.marker != Marker::None {
                let _ = write!(
                    s,
                    "{}",
                    marker_shape(ser.marker, lx + 13.0, ly, &ser.color, ser.filled, "legend-marker", "")
                );
            }
            let lines = wrap(&format!("{} [{}]", ser.name, ser.origin), 30);
            for (i, l) in lines.iter().enumerate() {
                let _ = write!(
                    s,
                    r#"<text x="{}" y="{}" font-size="13">{}</text>"#,
                    lx + 34.0,
                    ly + 4.5 + 15.0 * i as f64,
                    esc(l)
                );
            }
            ly += 15.0 * lines.len() as f64 + 8.0;
        }
        let _ = write!(s, "</g></svg>");
        s
    }

    /// The CSV of every series as drawn: one row per point (including those a log axis could
    /// not draw), with the axes' column names.
    pub fn to_csv(&self) -> String {
        let (x, y) = (&self.x.csv_name, &self.y.csv_name);
        let mut out = format!("series,origin,{x},{y},{x}_low,{x}_high,{y}_low,{y}_high,label\n");
        let f = |v: Option<f64>| v.map(num_csv).unwrap_or_default();
        for ser in &self.series {
            for p in &ser.points {
                let (xl, xh) = match (p.x_err, p.diagonal) {
                    (Some((a, b)), _) => (Some(a), Some(b)),
                    (None, Some(((x1, _), (x2, _)))) => (Some(x1), Some(x2)),
                    _ => (None, None),
                };
                let (yl, yh) = match (p.y_err, p.diagonal) {
                    (Some((a, b)), _) => (Some(a), Some(b)),
                    (None, Some(((_, y1), (_, y2)))) => (Some(y1), Some(y2)),
                    _ => (None, None),
                };
                let _ = writeln!(
                    out,
                    "{},{},{},{},{},{},{},{},{}",
                    csv_field(&ser.name),
                    csv_field(&ser.origin),
                    num_csv(p.x),
                    num_csv(p.y),
                    f(xl),
                    f(xh),
                    f(yl),
                    f(yh),
                    csv_field(&p.label)
                );
            }
        }
        out
    }
}

/// Plots one above the other in one SVG (each keeps its own axes, series and legend).
pub fn stacked(plots: &[Plot]) -> String {
    let width = plots.iter().map(|p| p.width).fold(0.0, f64::max);
    let height: f64 = plots.iter().map(|p| p.height).sum();
    let mut s = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {width} {height}" width="{width}" height="{height}">"#
    );
    let mut top = 0.0;
    for p in plots {
        let _ = write!(s, r#"<g transform="translate(0,{top})">{}</g>"#, p.to_svg());
        top += p.height;
    }
    s.push_str("</svg>\n");
    s
}

/// The font size of point labels (px) and the estimated width of their characters (em).
const LABEL_FONT: f64 = 10.0;
const LABEL_EM: f64 = 0.56;

/// The labels of annotated series' points, each beside its point where it overlaps no other
/// label and stays inside the plot area: right, left, above, below, then further out. Points
/// that land within 4 px of each other share one label, a line per point.
fn point_labels(
    s: &mut String,
    plot: &Plot,
    mx: &dyn Fn(f64) -> f64,
    my: &dyn Fn(f64) -> f64,
    (px0, px1, py0, py1): (f64, f64, f64, f64),
) {
    let mut groups: Vec<(f64, f64, Vec<String>)> = vec![];
    for ser in plot.series.iter().filter(|s| s.annotate) {
        for p in ser.points.iter().filter(|p| plot.drawable(p) && !p.label.is_empty()) {
            let (x, y) = (mx(p.x), my(p.y));
            match groups.iter_mut().find(|g| (g.0 - x).abs() < 4.0 && (g.1 - y).abs() < 4.0) {
                Some(g) if !g.2.contains(&p.label) => g.2.push(p.label.clone()),
                Some(_) => {}
                None => groups.push((x, y, vec![p.label.clone()])),
            }
        }
    }
    if groups.is_empty() {
        return;
    }
    let lh = LABEL_FONT * 1.15;
    // Placed boxes (x0, y0, x1, y1); the markers count as taken.
    let mut taken: Vec<(f64, f64, f64, f64)> =
        groups.iter().map(|g| (g.0 - 6.0, g.1 - 6.0, g.0 + 6.0, g.1 + 6.0)).collect();
    let _ = write!(s, r##"<g class="point-labels" font-size="{LABEL_FONT}" fill="#333333">"##);
    for (x, y, lines) in &groups {
        let w = lines.iter().map(|l| l.chars().count()).max().unwrap_or(0) as f64 * LABEL_FONT * LABEL_EM;
        let h = lh * lines.len() as f64;
        let mut candidates = vec![
            (x + 8.0, y - h / 2.0),
            (x - 8.0 - w, y - h / 2.0),
            (x - w / 2.0, y - 8.0 - h),
            (x - w / 2.0, y + 8.0),
        ];
        for k in 1..=6 {
            let d = k as f64 * lh;
            candidates.extend([(x + 8.0, y - h / 2.0 - d), (x + 8.0, y - h / 2.0 + d)]);
            candidates.extend([(x - 8.0 - w, y - h / 2.0 - d), (x - 8.0 - w, y - h / 2.0 + d)]);
        }
        let inside =
            |(a, b): (f64, f64)| a >= px0 + 2.0 && a + w <= px1 - 2.0 && b >= py0 + 2.0 && b + h <= py1 - 2.0;
        let free =
            |(a, b): (f64, f64)| !taken.iter().any(|t| a < t.2 && a + w > t.0 && b < t.3 && b + h > t.1);
        let k = candidates
            .iter()
            .position(|&c| inside(c) && free(c))
            .or_else(|| candidates.iter().position(|&c| inside(c)))
            .unwrap_or(0);
        let at = candidates[k];
        taken.push((at.0, at.1, at.0 + w, at.1 + h));
        // A label moved away from its point is tied to it by a thin line.
        if k >= 4 {
            let lx = if at.0 > *x { at.0 - 1.0 } else { at.0 + w + 1.0 };
            let _ = write!(
                s,
                r##"<line class="label-leader" x1="{x:.1}" y1="{y:.1}" x2="{lx:.1}" y2="{:.1}" stroke="#999999" stroke-width="0.6"/>"##,
                at.1 + h / 2.0
            );
        }
        let _ =
            write!(s, r#"<text class="point-label" x="{:.1}" y="{:.1}">"#, at.0, at.1 + LABEL_FONT * 0.85);
        for (i, l) in lines.iter().enumerate() {
            let _ = write!(
                s,
                r#"<tspan x="{:.1}" dy="{}">{}</tspan>"#,
                at.0,
                if i == 0 { 0.0 } else { lh },
                esc(l)
            );
        }
        let _ = write!(s, "</text>");
    }
    let _ = write!(s, "</g>");
}

fn ok(scale: Scale, v: f64) -> bool {
    v.is_finite() && (scale == Scale::Linear || v > 0.0)
}

fn marker_svg(m: Marker, x: f64, y: f64, color: &str, filled: bool, p: &Point, title: &str) -> String {
    let data = format!(r#" data-x="{}" data-y="{}""#, num_csv(p.x), num_csv(p.y));
    let shape = marker_shape(m, x, y, color, filled, "point", &data);
    // Put the tooltip inside the shape element.
    match shape.rfind("/>") {
        Some(i) => format!("{}><title>{title}</title></{}>", &shape[..i], element_name(&shape)),
        None => shape,
    }
}

fn element_name(shape: &str) -> &str {
    shape[1..].split([' ', '/']).next().unwrap_or("g")
}

fn marker_shape(m: Marker, x: f64, y: f64, color: &str, filled: bool, class: &str, data: &str) -> String {
    let fill = if filled { color } else { "white" };
    let r = 5.5;
    let st = format!(r#"fill="{fill}" stroke="{color}" stroke-width="1.6""#);
    match m {
        Marker::Circle => format!(r#"<circle class="{class}"{data} cx="{x:.2}" cy="{y:.2}" r="{r}" {st}/>"#),
        Marker::None => {
            format!(r#"<circle class="{class}"{data} cx="{x:.2}" cy="{y:.2}" r="0" fill="{color}"/>"#)
        }
        Marker::Square => format!(
            r#"<rect class="{class}"{data} x="{:.2}" y="{:.2}" width="{}" height="{}" {st}/>"#,
            x - r,
            y - r,
            2.0 * r,
            2.0 * r
        ),
        Marker::Triangle | Marker::TriangleDown | Marker::Diamond | Marker::Cross => {
            let k = r * 1.25;
            let pts = match m {
                Marker::Triangle => vec![(x, y - k), (x + k, y + k * 0.8), (x - k, y + k * 0.8)],
                Marker::TriangleDown => vec![(x, y + k), (x + k, y - k * 0.8), (x - k, y - k * 0.8)],
                Marker::Diamond => vec![(x, y - k), (x + k, y), (x, y + k), (x - k, y)],
                _ => {
                    let a = r * 0.35;
                    vec![
                        (x - r, y - r + a),
                        (x - r + a, y - r),
                        (x, y - a),
                        (x + r - a, y - r),
                        (x + r, y - r + a),
                        (x + a, y),
                        (x + r, y + r - a),
                        (x + r - a, y + r),
                        (x, y + a),
                        (x - r + a, y + r),
                        (x - r, y + r - a),
                        (x - a, y),
                    ]
                }
            };
            let d: Vec<String> = pts.iter().map(|(a, b)| format!("{a:.2},{b:.2}")).collect();
            format!(r#"<polygon class="{class}"{data} points="{}" {st}/>"#, d.join(" "))
        }
    }
}

/// Tick positions: (value, major). Log axes: decades major, 2…9 minor (decades only when the
/// range spans many). Linear: 1–2–5 steps.
fn ticks(scale: Scale, lo: f64, hi: f64) -> Vec<(f64, bool)> {
    let mut out = vec![];
    match scale {
        Scale::Log => {
            let (a, b) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
            let decades = b - a;
            for e in a..=b {
                let base = 10f64.powi(e);
                if base >= lo * (1.0 - 1e-9) && base <= hi * (1.0 + 1e-9) {
                    out.push((base, true));
                }
                if decades <= 6 {
                    for m in 2..10 {
                        let v = base * m as f64;
                        if v > lo && v < hi {
                            // With under two decades, label the 2 and 5 too.
                            out.push((v, decades <= 2 && (m == 2 || m == 5)));
                        }
                    }
                }
            }
            if out.iter().filter(|t| t.1).count() < 2 {
                for t in out.iter_mut() {
                    t.1 = true;
                }
            }
        }
        Scale::Linear => {
            let raw = (hi - lo) / 6.0;
            let mag = 10f64.powf(raw.log10().floor());
            let step =
                [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag);
            let mut v = (lo / step).ceil() * step;
            while v <= hi + step * 1e-9 {
                out.push((if v.abs() < step * 1e-9 { 0.0 } else { v }, true));
                v += step;
            }
        }
    }
    out
}

fn tick_label(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-4..1e5).contains(&a) {
        let s = format!("{v:.6}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        let e = a.log10().floor() as i32;
        let m = v / 10f64.powi(e);
        if (m - m.round()).abs() < 1e-9 && m.round() == 1.0 {
            format!("1e{e}")
        } else {
            format!("{}e{e}", (m * 100.0).round() / 100.0)
        }
    }
}

/// Five significant figures, trailing zeros dropped, for tooltips and labels.
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    crate::readable::short(v, 5)
}

/// Full precision for CSV, empty for non-finite.
pub fn num_csv(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

/// Quote a CSV field when needed.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Escape text for XML.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn wrap(s: &str, width: usize) -> Vec<String> {
    let mut lines = vec![];
    let mut cur = String::new();
    for word in s.split(' ') {
        if !cur.is_empty() && cur.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut cur));
        }
        if !cur.is_empty() {
            cur.push(' ');
        }
        cur.push_str(word);
    }
    if !cur.is_empty() {
        lines.push(cur);
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Plot {
        let mut p = Plot::new(
            "t",
            "A <test>",
            Axis::new("St", "stokes", Scale::Log),
            Axis::new("We_p", "particle_weber", Scale::Log),
        );
        p.series.push(Series::new("a", "measured", PALETTE[0]).points(vec![
            Point::xy(1.0, 10.0),
            Point::xy(-1.0, 5.0),
            Point { x: 3.0, y: 20.0, diagonal: Some(((2.0, 9.0), (4.0, 36.0))), ..Default::default() },
        ]));
        p.series.push(
            Series::new("b, fit", "fit", PALETTE[1])
                .marker(Marker::None)
                .line(true)
                .points(vec![Point::xy(1.0, 1.0), Point::xy(10.0, 100.0)]),
        );
        p
    }

    #[test]
    fn svg_tags_series_and_points_and_drops_what_a_log_axis_cannot_draw() {
        let p = sample();
        let svg = p.to_svg();
        assert_eq!(p.drawn_points(), vec![2, 2]);
        assert!(svg.contains(r#"data-series="a" data-origin="measured" data-points="2" data-dropped="1""#));
        assert_eq!(svg.matches(r#"class="point""#).count(), 4);
        assert_eq!(svg.matches(r#"class="series""#).count(), 2);
        assert!(svg.contains("A &lt;test&gt;"));
        assert!(svg.contains(r#"class="errorbar""#));
    }

    #[test]
    fn csv_has_every_point_and_the_diagonal_ends() {
        let csv = sample().to_csv();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], "series,origin,stokes,particle_weber,stokes_low,stokes_high,particle_weber_low,particle_weber_high,label");
        assert_eq!(lines.len(), 1 + 5);
        assert_eq!(lines[3], "a,measured,3,20,2,4,9,36,");
        assert!(lines[4].starts_with("\"b, fit\",fit,1,1"));
    }

    #[test]
    fn log_ticks_are_decades_and_linear_ticks_are_round() {
        let t = ticks(Scale::Log, 0.05, 500.0);
        let majors: Vec<f64> = t.iter().filter(|t| t.1).map(|t| t.0).collect();
        assert_eq!(majors, vec![0.1, 1.0, 10.0, 100.0]);
        let t = ticks(Scale::Linear, 0.0, 1.0);
        let v: Vec<f64> = t.iter().map(|t| t.0).collect();
        assert_eq!(v.len(), 6);
        assert!((v[1] - 0.2).abs() < 1e-12);
        assert_eq!(tick_label(0.001), "0.001");
        assert_eq!(tick_label(1e-5), "1e-5");
        assert_eq!(tick_label(2000.0), "2000");
    }
}
