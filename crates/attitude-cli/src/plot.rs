//! Attitude plots: roll, pitch, yaw and the error angle against time, as PNG or SVG.
//!
//! [`plot_attitude`] draws four stacked panels that share the time axis:
//! roll, pitch and yaw in degrees (ZYX Euler angles, CONVENTIONS.md) for every estimate and the
//! truth, and the error angle `error_angle(q_truth, q_estimate)` in degrees. The truth is drawn as a
//! thick black line under the estimates; estimates get the ten "tab10" colours (cycled beyond ten).
//!
//! - Roll and yaw wrap at ±180°: the line is broken there (it runs to the edge and continues from
//!   the other edge), never drawn as a vertical jump.
//! - Long tracks are decimated per pixel column (first, min, max and last sample of each column), so
//!   10⁶ samples draw in a fraction of a second and spikes stay visible.
//! - The truth is matched to each estimate sample by time: linear interpolation of the quaternion
//!   (sign-aligned, normalized) between its two neighbours. Estimate samples outside the truth's time
//!   span, next to a missing (non-finite) truth sample, or in a truth gap longer than 5 truth
//!   sample intervals (median) get no error value; the error line is broken there.
//! - Non-finite estimate values are skipped (the line is broken).
//!
//! The text is drawn with DejaVu Sans, bundled in the binary (`assets/DejaVuSans.ttf`, Bitstream
//! Vera licence in `assets/DejaVuSans-LICENSE.txt`) and registered with plotters' pure-Rust
//! `ab_glyph` renderer, so no system font library is needed.

use anyhow::{anyhow, bail, ensure};
use attitude::rotation::{error_angle, EulerZyx};
use attitude::Quat;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// One attitude track: a name for the legend, sample times and attitudes `q_nav_body`.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// Name shown in the legend.
    pub name: String,
    /// Sample times, s (non-decreasing for the truth; estimates are drawn in the given order).
    pub t_s: Vec<f64>,
    /// Attitudes `q_nav_body`, one per time (non-finite components mark a missing sample).
    pub q_nav_body: Vec<Quat<f64>>,
}

/// The bundled font (DejaVu Sans 2.37, Bitstream Vera licence).
const FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
/// The family name the font is registered under (plotters' default family).
pub(crate) const FONT: &str = "sans-serif";

/// Registers the bundled font with plotters once per process.
pub(crate) fn ensure_font() -> anyhow::Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    ensure!(ok, "the bundled font could not be loaded");
    Ok(())
}

/// The "tab10" palette (matplotlib / Tableau), distinguishable and colour-blind friendly enough.
pub(crate) const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Image size in pixels.
const WIDTH: u32 = 1400;
const HEIGHT: u32 = 1200;
/// Left label area (y tick labels and axis name) and right margin, pixels.
const Y_LABEL_AREA: u32 = 90;
const RIGHT_MARGIN: u32 = 25;

/// Draws the attitude plot of `estimates` (and `truth`, when given) into `out`: PNG for a `.png`
/// extension, SVG for `.svg` (case-insensitive); any other extension is an error.
///
/// Errors: no track with a sample, a track whose `t_s` and `q_nav_body` lengths differ, a truth
/// whose finite times decrease, no finite time at all, an unknown extension, or a failure to write.
pub fn plot_attitude(
    truth: Option<&Track>,
    estimates: &[Track],
    out: &Path,
    title: &str,
) -> anyhow::Result<()> {
    for tr in truth.iter().copied().chain(estimates.iter()) {
        ensure!(
            tr.t_s.len() == tr.q_nav_body.len(),
            "track '{}': {} times but {} attitudes",
            tr.name,
            tr.t_s.len(),
            tr.q_nav_body.len()
        );
    }
    ensure!(
        truth.is_some_and(|t| !t.t_s.is_empty()) || estimates.iter().any(|e| !e.t_s.is_empty()),
        "nothing to plot: every track is empty"
    );
    if let Some(tr) = truth {
        let mut last = f64::NEG_INFINITY;
        for &t in tr.t_s.iter().filter(|t| t.is_finite()) {
            ensure!(
                t >= last,
                "truth '{}': times must not decrease ({last} then {t})",
                tr.name
            );
            last = t;
        }
    }
    let (t0, t1) = time_range(truth, estimates).ok_or_else(|| anyhow!("no finite time to plot"))?;
    let data = PlotData::new(truth, estimates, t0, t1);

    ensure_font()?;
    match picture_format(out)? {
        Picture::Png => {
            let root = BitMapBackend::new(out, (WIDTH, HEIGHT)).into_drawing_area();
            draw(&root, &data, title)?;
            root.present()
                .map_err(|e| anyhow!("cannot write {}: {e}", out.display()))?;
        }
        Picture::Svg => {
            let root = SVGBackend::new(out, (WIDTH, HEIGHT)).into_drawing_area();
            draw(&root, &data, title)?;
            root.present()
                .map_err(|e| anyhow!("cannot write {}: {e}", out.display()))?;
        }
    }
    Ok(())
}

/// The picture formats of the plots.
pub(crate) enum Picture {
    /// PNG (`.png`).
    Png,
    /// SVG (`.svg`).
    Svg,
}

/// The format of `out` by its extension (case-insensitive); another extension is an error.
pub(crate) fn picture_format(out: &Path) -> anyhow::Result<Picture> {
    let ext = out
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("png") => Ok(Picture::Png),
        Some("svg") => Ok(Picture::Svg),
        _ => bail!(
            "cannot tell the image format of {}: use a .png or .svg extension",
            out.display()
        ),
    }
}

/// The span of all finite times (widened when it is a single instant).
fn time_range(truth: Option<&Track>, estimates: &[Track]) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for tr in truth.into_iter().chain(estimates.iter()) {
        for &t in tr.t_s.iter().filter(|t| t.is_finite()) {
            lo = lo.min(t);
            hi = hi.max(t);
        }
    }
    if lo > hi {
        return None;
    }
    if hi - lo < 1e-9 {
        return Some((lo - 0.5, hi + 0.5));
    }
    Some((lo, hi))
}

/// A polyline in data coordinates `(t, value)`.
type Line = Vec<(f64, f64)>;

/// The decimated lines of one track: `[roll, pitch, yaw, error]`, each a set of polylines.
struct TrackLines {
    name: String,
    panels: [Vec<Line>; 4],
}

struct PlotData {
    t0: f64,
    t1: f64,
    truth: Option<TrackLines>,
    estimates: Vec<TrackLines>,
}

const DEG: f64 = 180.0 / std::f64::consts::PI;

impl PlotData {
    fn new(truth: Option<&Track>, estimates: &[Track], t0: f64, t1: f64) -> Self {
        // Decimate to the plot's pixel columns.
        let columns = (WIDTH - Y_LABEL_AREA - RIGHT_MARGIN) as usize;
        let dec = Decimator { t0, t1, columns };
        let euler_lines = |tr: &Track| -> [Vec<Line>; 3] {
            let mut r = Vec::with_capacity(tr.t_s.len());
            let mut p = Vec::with_capacity(tr.t_s.len());
            let mut y = Vec::with_capacity(tr.t_s.len());
            for (&t, q) in tr.t_s.iter().zip(&tr.q_nav_body) {
                let e = if quat_is_finite(q) {
                    EulerZyx::from_quat(q).to_degrees()
                } else {
                    [f64::NAN; 3]
                };
                r.push((t, e[0]));
                p.push((t, e[1]));
                y.push((t, e[2]));
            }
            [
                dec.lines(&split_lines(&r, true)),
                dec.lines(&split_lines(&p, false)),
                dec.lines(&split_lines(&y, true)),
            ]
        };
        let matcher = truth.map(TruthMatcher::new);
        let truth_lines = truth.map(|tr| {
            let [r, p, y] = euler_lines(tr);
            TrackLines {
                name: tr.name.clone(),
                panels: [r, p, y, Vec::new()],
            }
        });
        let est_lines = estimates
            .iter()
            .map(|tr| {
                let [r, p, y] = euler_lines(tr);
                let err = match &matcher {
                    Some(m) => {
                        let pts: Vec<(f64, f64)> = tr
                            .t_s
                            .iter()
                            .zip(&tr.q_nav_body)
                            .map(|(&t, q)| {
                                let e = match m.at(t) {
                                    Some(qt) if quat_is_finite(q) => error_angle(&qt, q) * DEG,
                                    _ => f64::NAN,
                                };
                                (t, e)
                            })
                            .collect();
                        dec.lines(&split_lines(&pts, false))
                    }
                    None => Vec::new(),
                };
                TrackLines {
                    name: tr.name.clone(),
                    panels: [r, p, y, err],
                }
            })
            .collect();
        Self {
            t0,
            t1,
            truth: truth_lines,
            estimates: est_lines,
        }
    }

    fn all(&self) -> impl Iterator<Item = &TrackLines> {
        self.truth.iter().chain(self.estimates.iter())
    }
}

fn quat_is_finite(q: &Quat<f64>) -> bool {
    q.w.is_finite() && q.i.is_finite() && q.j.is_finite() && q.k.is_finite()
}

/// Splits `(t, v)` samples into polylines at non-finite values and, for an angle that wraps at
/// ±180° (`wraps`), at each wrap: the line runs to the edge and restarts at the opposite edge at the
/// interpolated crossing time.
fn split_lines(pts: &[(f64, f64)], wraps: bool) -> Vec<Line> {
    let mut lines: Vec<Line> = Vec::new();
    let mut cur: Line = Vec::new();
    for &(t, v) in pts {
        if !t.is_finite() || !v.is_finite() {
            if !cur.is_empty() {
                lines.push(std::mem::take(&mut cur));
            }
            continue;
        }
        if let Some(&(tp, vp)) = cur.last() {
            let jump = v - vp;
            if wraps && jump.abs() > 180.0 {
                // Unwrap the new value next to the previous one and find where it crosses ±180.
                let (edge, v_unwrapped) = if jump < 0.0 {
                    (180.0, v + 360.0)
                } else {
                    (-180.0, v - 360.0)
                };
                let f = if (v_unwrapped - vp).abs() > 0.0 {
                    ((edge - vp) / (v_unwrapped - vp)).clamp(0.0, 1.0)
                } else {
                    0.5
                };
                let tc = tp + f * (t - tp);
                cur.push((tc, edge));
                lines.push(std::mem::take(&mut cur));
                cur.push((tc, -edge));
            }
        }
        cur.push((t, v));
    }
    if !cur.is_empty() {
        lines.push(cur);
    }
    lines
}

/// Per-pixel-column decimation (the "M4" scheme: first, min, max, last of each column, in time
/// order), which keeps the drawn shape of a line identical at the plot's resolution.
struct Decimator {
    t0: f64,
    t1: f64,
    columns: usize,
}

impl Decimator {
    fn column(&self, t: f64) -> i64 {
        ((t - self.t0) / (self.t1 - self.t0) * self.columns as f64).floor() as i64
    }

    fn lines(&self, lines: &[Line]) -> Vec<Line> {
        lines.iter().map(|l| self.line(l)).collect()
    }

    fn line(&self, line: &[(f64, f64)]) -> Line {
        if line.len() <= 4 * self.columns {
            return line.to_vec();
        }
        let mut out = Vec::with_capacity(4 * self.columns + 4);
        let mut i = 0;
        while i < line.len() {
            let col = self.column(line[i].0);
            let start = i;
            let (mut imin, mut imax) = (i, i);
            while i < line.len() && self.column(line[i].0) == col {
                if line[i].1 < line[imin].1 {
                    imin = i;
                }
                if line[i].1 > line[imax].1 {
                    imax = i;
                }
                i += 1;
            }
            let end = i - 1;
            let mut idx = [start, imin, imax, end];
            idx.sort_unstable();
            let mut prev = usize::MAX;
            for j in idx {
                if j != prev {
                    out.push(line[j]);
                    prev = j;
                }
            }
        }
        out
    }
}

/// Finds the truth attitude at a time by interpolation between neighbouring truth samples.
struct TruthMatcher<'a> {
    t: Vec<f64>,
    q: Vec<&'a Quat<f64>>,
    max_gap_s: f64,
}

impl<'a> TruthMatcher<'a> {
    fn new(tr: &'a Track) -> Self {
        let (t, q): (Vec<f64>, Vec<&Quat<f64>>) = tr
            .t_s
            .iter()
            .zip(&tr.q_nav_body)
            .filter(|(t, _)| t.is_finite())
            .map(|(&t, q)| (t, q))
            .unzip();
        let mut dts: Vec<f64> = t
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|d| *d > 0.0)
            .collect();
        let max_gap_s = if dts.is_empty() {
            0.0
        } else {
            let mid = dts.len() / 2;
            let (_, m, _) = dts.select_nth_unstable_by(mid, f64::total_cmp);
            5.0 * *m
        };
        Self { t, q, max_gap_s }
    }

    fn at(&self, t: f64) -> Option<Quat<f64>> {
        if !t.is_finite() || self.t.is_empty() {
            return None;
        }
        let tol = 1e-9 * t.abs().max(1.0);
        // First index with time ≥ t − tol.
        let k = self.t.partition_point(|&x| x < t - tol);
        if k < self.t.len() && (self.t[k] - t).abs() <= tol {
            let q = self.q[k];
            return quat_is_finite(q).then_some(*q);
        }
        if k == 0 || k >= self.t.len() {
            return None;
        }
        let (ta, tb) = (self.t[k - 1], self.t[k]);
        if tb - ta > self.max_gap_s {
            return None;
        }
        let (qa, qb) = (self.q[k - 1], self.q[k]);
        if !quat_is_finite(qa) || !quat_is_finite(qb) {
            return None;
        }
        let f = (t - ta) / (tb - ta);
        let a = qa.into_inner();
        let mut b = qb.into_inner();
        if a.dot(&b) < 0.0 {
            b = -b;
        }
        Quat::try_new(a * (1.0 - f) + b * f, 1e-9)
    }
}

/// The y range of a panel: the data's span with 5 % padding, at least 2° wide; roll and yaw are
/// clamped to ±180° (plus a little room), the error starts at 0.
fn y_range(lines: impl Iterator<Item = f64>, panel: usize) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in lines {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return if panel == 3 { (0.0, 1.0) } else { (-1.0, 1.0) };
    }
    if panel == 3 {
        return (0.0, (hi * 1.08).max(1e-3));
    }
    let pad = ((hi - lo) * 0.05).max(1.0);
    let (mut lo, mut hi) = (lo - pad, hi + pad);
    if panel != 1 {
        lo = lo.max(-185.0);
        hi = hi.min(185.0);
    } else {
        lo = lo.max(-92.0);
        hi = hi.min(92.0);
    }
    (lo, hi)
}

/// Tick values in `[lo, hi]`: bold (labelled) ones at a "nice" step (1, 2 or 5 × 10ᵏ, about 6
/// of them; multiples of 45° or 90° for a wrapping angle with a wide range) and light ones halfway.
fn ticks(lo: f64, hi: f64, angle: bool) -> (Vec<f64>, Vec<f64>) {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return (vec![lo], Vec::new());
    }
    let raw = span / 6.0;
    let mut step = if angle && raw > 60.0 {
        90.0
    } else if angle && raw > 25.0 {
        45.0
    } else {
        let mag = 10f64.powf(raw.log10().floor());
        let f = raw / mag;
        mag * if f < 1.5 {
            1.0
        } else if f < 3.5 {
            2.0
        } else if f < 7.5 {
            5.0
        } else {
            10.0
        }
    };
    if !(step.is_finite() && step > 0.0) {
        step = span;
    }
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    let bold: Vec<f64> = (first..=last).map(|k| k as f64 * step).collect();
    let light: Vec<f64> = (first - 1..=last)
        .map(|k| (k as f64 + 0.5) * step)
        .filter(|v| *v >= lo && *v <= hi)
        .collect();
    (bold, light)
}

/// A linear f64 axis with given tick values (plotters' own f64 axis picks its ticks itself).
struct YAxis {
    lo: f64,
    hi: f64,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl Ranged for YAxis {
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let f = (value - self.lo) / (self.hi - self.lo);
        let len = f64::from(limit.1 - limit.0);
        limit.0 + (len * f + 1e-3).floor() as i32
    }

    fn key_points<Hint: plotters::coord::ranged1d::KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// A time tick label: at most one decimal, no trailing `.0`.
fn fmt_time(v: &f64) -> String {
    let s = format!("{v:.1}");
    match s.strip_suffix(".0") {
        Some("-0") => "0".to_string(),
        Some(i) => i.to_string(),
        None => s,
    }
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    data: &PlotData,
    title: &str,
) -> anyhow::Result<()> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing failed: {e}");
    root.fill(&WHITE).map_err(err)?;

    // Title.
    let (title_area, rest) = root.split_vertically(50);
    let title_style = TextStyle::from((FONT, 28).into_font()).color(&BLACK).pos(
        plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Center,
        ),
    );
    title_area
        .draw_text(title, &title_style, ((WIDTH / 2) as i32, 28))
        .map_err(err)?;

    // Legend: entries flow left to right, wrapping into rows.
    let legend_font = TextStyle::from((FONT, 18).into_font()).color(&BLACK);
    let mut entries: Vec<(String, ShapeStyle)> = Vec::new();
    if let Some(t) = &data.truth {
        let name = if t.name.to_ascii_lowercase().contains("truth") {
            t.name.clone()
        } else {
            format!("{} (truth)", t.name)
        };
        entries.push((name, BLACK.stroke_width(4)));
    }
    for (i, e) in data.estimates.iter().enumerate() {
        entries.push((e.name.clone(), PALETTE[i % PALETTE.len()].stroke_width(3)));
    }
    let mut placed = Vec::new();
    let (x_start, x_end) = (Y_LABEL_AREA as i32, (WIDTH - RIGHT_MARGIN) as i32);
    let (mut x, mut row) = (x_start, 0);
    for (name, style) in &entries {
        let (w, _) = rest.estimate_text_size(name, &legend_font).map_err(err)?;
        let width = 40 + 8 + w as i32 + 30;
        if x + width > x_end && x > x_start {
            x = x_start;
            row += 1;
        }
        placed.push((x, row, name, *style));
        x += width;
    }
    let row_h = 26;
    let legend_h = (row + 1) * row_h + 8;
    let (legend_area, panels_area) = rest.split_vertically(legend_h);
    for (x, row, name, style) in placed {
        let y = row * row_h + row_h / 2;
        legend_area
            .draw(&PathElement::new(vec![(x, y), (x + 40, y)], style))
            .map_err(err)?;
        legend_area
            .draw_text(
                name,
                &legend_font.pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Left,
                    plotters::style::text_anchor::VPos::Center,
                )),
                (x + 48, y),
            )
            .map_err(err)?;
    }

    let panel_names = [
        "roll (deg)",
        "pitch (deg)",
        "yaw (deg)",
        "error angle (deg)",
    ];
    let has_truth = data.truth.is_some();
    let n_panels = if has_truth { 4 } else { 3 };
    let panels = panels_area.split_evenly((n_panels, 1));
    for (p, area) in panels.iter().enumerate() {
        let last = p + 1 == n_panels;
        let (ylo, yhi) = y_range(
            data.all()
                .flat_map(|tl| tl.panels[p].iter().flatten().map(|pt| pt.1)),
            p,
        );
        let y_ticks = ticks(ylo, yhi, p == 0 || p == 2);
        let mut chart = ChartBuilder::on(area)
            .margin_right(RIGHT_MARGIN)
            .margin_left(12)
            .margin_top(8)
            .x_label_area_size(if last { 55 } else { 28 })
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(
                data.t0..data.t1,
                YAxis {
                    lo: ylo,
                    hi: yhi,
                    bold: y_ticks.0,
                    light: y_ticks.1,
                },
            )
            .map_err(err)?;
        let y_fmt = |v: &f64| format!("{v:.0}");
        let y_fmt_err = |v: &f64| {
            if yhi < 5.0 {
                format!("{v:.2}")
            } else {
                format!("{v:.0}")
            }
        };
        let mut mesh = chart.configure_mesh();
        mesh.label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .y_desc(panel_names[p])
            .x_labels(12)
            .max_light_lines(2)
            .light_line_style(RGBColor(238, 238, 238))
            .bold_line_style(RGBColor(205, 205, 205))
            .x_label_formatter(&fmt_time);
        if p == 3 {
            mesh.y_label_formatter(&y_fmt_err);
        } else {
            mesh.y_label_formatter(&y_fmt);
        }
        if last {
            mesh.x_desc("time (s)");
        }
        mesh.draw().map_err(err)?;

        if let Some(t) = &data.truth {
            for line in &t.panels[p] {
                chart
                    .draw_series(LineSeries::new(line.iter().copied(), BLACK.stroke_width(4)))
                    .map_err(err)?;
            }
        }
        for (i, e) in data.estimates.iter().enumerate() {
            let style = PALETTE[i % PALETTE.len()].stroke_width(2);
            for line in &e.panels[p] {
                chart
                    .draw_series(LineSeries::new(line.iter().copied(), style))
                    .map_err(err)?;
            }
        }
    }
    Ok(())
}
