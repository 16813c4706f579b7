//! The Allan-deviation plot of `attitude noise --plot`: one log-log panel per sensor (gyroscope,
//! accelerometer), a curve per axis with its 1σ error bars (light where the fits do not use
//! it, fewer than ~6.5 independent clusters), and the noise terms read off it as
//! thin lines in the axis's colour: white noise `N/√τ` and rate random walk `K·√(τ/3)` (dashed;
//! dotted when only an upper bound), the bias-instability floor `0.664·B` (dashed, short).

use crate::cmd::noise::{NoiseReport, SensorNoise};
use crate::plot::{ensure_font, picture_format, Picture, FONT, PALETTE};
use anyhow::{anyhow, Result};
use attitude::noise::{BIAS_INSTABILITY_FACTOR, MAX_FIT_REL_ERROR};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

const WIDTH: u32 = 1400;
const HEIGHT: u32 = 720;

/// Draws the report's curves into `out` (`.png` or `.svg`).
pub fn plot_allan(r: &NoiseReport, out: &Path, title: &str) -> Result<()> {
    ensure_font()?;
    match picture_format(out)? {
        Picture::Png => {
            let root = BitMapBackend::new(out, (WIDTH, HEIGHT)).into_drawing_area();
            draw(&root, r, title)?;
            root.present()
                .map_err(|e| anyhow!("cannot write {}: {e}", out.display()))?;
        }
        Picture::Svg => {
            let root = SVGBackend::new(out, (WIDTH, HEIGHT)).into_drawing_area();
            draw(&root, r, title)?;
            root.present()
                .map_err(|e| anyhow!("cannot write {}: {e}", out.display()))?;
        }
    }
    Ok(())
}

/// `1e-3`-style tick labels.
fn sci(v: &f64) -> String {
    let e = v.log10().round();
    if (v / 10f64.powf(e) - 1.0).abs() < 1e-6 {
        format!("1e{e}")
    } else {
        format!("{v:.0e}")
    }
}

/// The data's span (finite, positive), widened to whole decades.
fn decades(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    if lo > hi {
        return (1e-3, 1.0);
    }
    (
        10f64.powf(lo.log10().floor()),
        10f64.powf(hi.log10().ceil().max(lo.log10().floor() + 1.0)),
    )
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    r: &NoiseReport,
    title: &str,
) -> Result<()> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing failed: {e}");
    root.fill(&WHITE).map_err(err)?;
    let (title_area, rest) = root.split_vertically(50);
    let title_style = TextStyle::from((FONT, 26).into_font()).color(&BLACK).pos(
        plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Center,
        ),
    );
    title_area
        .draw_text(title, &title_style, ((WIDTH / 2) as i32, 26))
        .map_err(err)?;
    let panels = rest.split_evenly((1, r.sensors.len().max(1)));
    for (sn, area) in r.sensors.iter().zip(panels.iter()) {
        panel(area, sn).map_err(|e| anyhow!("drawing failed: {e}"))?;
    }
    Ok(())
}

fn panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, sn: &SensorNoise) -> Result<()> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{e}");
    let pts = || sn.curves.iter().flatten().filter(|p| p.adev.is_finite());
    let (t0, t1) = decades(pts().map(|p| p.tau_s));
    let (y0, y1) = decades(pts().flat_map(|p| {
        [
            p.adev * (1.0 - p.rel_error.min(0.9)),
            p.adev * (1.0 + p.rel_error),
        ]
    }));
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("{} ({})", sn.sensor.name(), sn.sensor.unit()),
            (FONT, 22),
        )
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d((t0..t1).log_scale(), (y0..y1).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .x_desc("τ (s)")
        .y_desc(format!("Allan deviation ({})", sn.sensor.unit()))
        .x_label_formatter(&sci)
        .y_label_formatter(&sci)
        .light_line_style(RGBColor(238, 238, 238))
        .bold_line_style(RGBColor(205, 205, 205))
        .draw()
        .map_err(err)?;
    for (i, (curve, terms)) in sn.curves.iter().zip(&sn.terms).enumerate() {
        let color = PALETTE[i];
        let c: Vec<(f64, f64)> = curve
            .iter()
            .filter(|p| p.adev.is_finite() && p.adev > 0.0)
            .map(|p| (p.tau_s, p.adev))
            .collect();
        // The points the fits do not use (fewer than ~6.5 independent clusters) are drawn light.
        let n_fit = curve
            .iter()
            .filter(|p| p.adev.is_finite() && p.adev > 0.0)
            .take_while(|p| p.rel_error <= MAX_FIT_REL_ERROR)
            .count();
        let tail = &c[n_fit.saturating_sub(1)..];
        chart
            .draw_series(LineSeries::new(
                tail.iter().copied(),
                color.mix(0.35).stroke_width(2),
            ))
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(
                c[..n_fit].iter().copied(),
                color.stroke_width(2),
            ))
            .map_err(err)?
            .label(["x", "y", "z"][i])
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 30, y)], color.stroke_width(3))
            });
        for p in curve
            .iter()
            .filter(|p| p.adev.is_finite() && p.rel_error.is_finite())
        {
            let lo = (p.adev * (1.0 - p.rel_error)).max(y0);
            let hi = (p.adev * (1.0 + p.rel_error)).min(y1);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(p.tau_s, lo), (p.tau_s, hi)],
                    color.mix(0.35).stroke_width(1),
                )))
                .map_err(err)?;
        }
        let (a, b) = (c.first().map_or(t0, |p| p.0), c.last().map_or(t1, |p| p.0));
        let line = |f: &dyn Fn(f64) -> f64| -> Vec<(f64, f64)> {
            (0..=40)
                .map(|k| a * (b / a).powf(k as f64 / 40.0))
                .map(|t| (t, f(t)))
                .filter(|(_, v)| *v >= y0 && *v <= y1)
                .collect()
        };
        let thin = color.stroke_width(1);
        if let Some(w) = terms.white {
            let n = w.coefficient;
            chart
                .draw_series(DashedLineSeries::new(line(&|t| n / t.sqrt()), 8, 5, thin))
                .map_err(err)?;
        }
        if let Some(k) = terms.random_walk {
            let kk = k.coefficient;
            let pts = line(&|t| kk * (t / 3.0).sqrt());
            if k.upper_bound {
                chart
                    .draw_series(DashedLineSeries::new(pts, 2, 5, thin))
                    .map_err(err)?;
            } else {
                chart
                    .draw_series(DashedLineSeries::new(pts, 8, 5, thin))
                    .map_err(err)?;
            }
        }
        if let Some(m) = terms.bias_instability {
            let floor = m.bias_instability * BIAS_INSTABILITY_FACTOR;
            let seg = vec![(m.tau_s / 4.0, floor), (m.tau_s * 4.0, floor)];
            chart
                .draw_series(DashedLineSeries::new(seg, 3, 3, thin))
                .map_err(err)?;
        }
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 16))
        .background_style(WHITE.mix(0.8))
        .border_style(RGBColor(205, 205, 205))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)?;
    Ok(())
}
