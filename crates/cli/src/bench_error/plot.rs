//! `whitted bench error`'s plot: RMSE against time per setting group, with the Pareto front,
//! as SVG (plotters' text) and PNG (labels in whitted-metrics' bitmap font).

use super::{Report, Row};
use glam::Vec3;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;
use whitted_metrics::text;
use whitted_render::{output, Framebuffer};
use whitted_scene::Encoding;

const PLOT_W: u32 = 960;
const PLOT_H: u32 = 640;

/// A text label to draw: the SVG draws it as SVG text, the PNG with the 8x8 bitmap font
/// ([`whitted_metrics::text`]), centred vertically on `y`.
struct Label {
    text: String,
    x: i32,
    y: i32,
    /// -1 left-aligned at x, 0 centred, 1 right-aligned.
    align: i32,
    /// Pixel scale of the bitmap font (the SVG's font size is 11 x scale).
    scale: i32,
}

/// The groups, in legend order, with their colours.
const GROUPS: [(&str, RGBColor); 5] = [
    ("uniform", RGBColor(31, 119, 180)),
    ("adaptive", RGBColor(214, 39, 40)),
    ("max_depth", RGBColor(44, 160, 44)),
    ("depth_threshold", RGBColor(255, 127, 14)),
    ("texture", RGBColor(148, 103, 189)),
];

pub(super) fn write_plots(dir: &Path, report: &Report) -> anyhow::Result<()> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (PLOT_W, PLOT_H)).into_drawing_area();
        let labels = plot(&root, report).map_err(|e| anyhow::anyhow!("plot: {e}"))?;
        for l in labels {
            let pos = match l.align {
                -1 => Pos::new(HPos::Left, VPos::Center),
                0 => Pos::new(HPos::Center, VPos::Center),
                _ => Pos::new(HPos::Right, VPos::Center),
            };
            let style =
                TextStyle::from(("sans-serif", 11.0 * f64::from(l.scale)).into_font()).pos(pos);
            root.draw_text(&l.text, &style, (l.x, l.y))
                .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
        }
        root.present().map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    }
    output::write_bytes_atomic(&dir.join("bench_error.svg"), svg.as_bytes())?;

    let mut rgb = vec![0u8; (PLOT_W * PLOT_H * 3) as usize];
    let labels = {
        let root = BitMapBackend::with_buffer(&mut rgb, (PLOT_W, PLOT_H)).into_drawing_area();
        let labels = plot(&root, report).map_err(|e| anyhow::anyhow!("plot: {e}"))?;
        root.present().map_err(|e| anyhow::anyhow!("plot: {e}"))?;
        labels
    };
    let mut fb = Framebuffer::new(PLOT_W, PLOT_H)?;
    for (c, p) in fb.color.iter_mut().zip(rgb.chunks_exact(3)) {
        *c = Vec3::new(f32::from(p[0]), f32::from(p[1]), f32::from(p[2])) / 255.0;
    }
    for l in &labels {
        let s = l.scale.max(1) as u32;
        let width = i64::from(text::text_width(&l.text, s));
        let x = match l.align {
            -1 => i64::from(l.x),
            0 => i64::from(l.x) - width / 2,
            _ => i64::from(l.x) - width,
        };
        let y = i64::from(l.y) - 4 * i64::from(s);
        text::draw_text(
            &mut fb.color,
            PLOT_W,
            &l.text,
            (x, y),
            s,
            Vec3::ZERO,
            0..i64::from(PLOT_W),
        );
    }
    output::write_color(&dir.join("bench_error.png"), &fb, Encoding::Linear)?;
    Ok(())
}

/// Draws the chart without text (plotters' text would need a font on the bitmap backend) and
/// returns the labels to draw on it.
fn plot<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    report: &Report,
) -> Result<Vec<Label>, String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let pts: Vec<&Row> = report
        .rows
        .iter()
        .filter(|r| r.group != "reference" && r.rmse > 0.0 && r.time_s > 0.0)
        .collect();
    let (mut t0, mut t1, mut e0, mut e1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for r in &pts {
        t0 = t0.min(r.time_s);
        t1 = t1.max(r.time_s);
        e0 = e0.min(r.rmse);
        e1 = e1.max(r.rmse);
    }
    if pts.is_empty() {
        (t0, t1, e0, e1) = (1e-3, 1.0, 1e-3, 1.0);
    }
    // Whole decades around the data.
    let (t0, t1) = (
        10f64.powf((t0 * 0.8).log10().floor()),
        10f64.powf((t1 * 1.25).log10().ceil()),
    );
    let (e0, e1) = (
        10f64.powf((e0 * 0.8).log10().floor()),
        10f64.powf((e1 * 1.25).log10().ceil()),
    );
    let mut chart = ChartBuilder::on(root)
        .margin_top(50)
        .margin_right(200)
        .margin_left(80)
        .margin_bottom(60)
        .build_cartesian_2d((t0..t1).log_scale(), (e0..e1).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(0)
        .y_labels(0)
        .draw()
        .map_err(err)?;
    let mut labels = Vec::new();
    // Decade grid lines with 2 and 5 between, and labels at the decades.
    let grid = RGBColor(225, 225, 225);
    let decades = |lo: f64, hi: f64| {
        let mut v = Vec::new();
        let mut d = lo;
        while d <= hi * 1.0001 {
            for m in [1.0, 2.0, 5.0] {
                if d * m <= hi * 1.0001 {
                    v.push((d * m, m == 1.0));
                }
            }
            d *= 10.0;
        }
        v
    };
    for (x, major) in decades(t0, t1) {
        let c = if major { RGBColor(190, 190, 190) } else { grid };
        chart
            .draw_series(LineSeries::new([(x, e0), (x, e1)], c))
            .map_err(err)?;
        if major {
            let (px, py) = chart.backend_coord(&(x, e0));
            labels.push(Label {
                text: format!("{x}"),
                x: px,
                y: py + 14,
                align: 0,
                scale: 1,
            });
        }
    }
    for (y, major) in decades(e0, e1) {
        let c = if major { RGBColor(190, 190, 190) } else { grid };
        chart
            .draw_series(LineSeries::new([(t0, y), (t1, y)], c))
            .map_err(err)?;
        if major {
            let (px, py) = chart.backend_coord(&(t0, y));
            labels.push(Label {
                text: format!("{y:e}"),
                x: px - 6,
                y: py,
                align: 1,
                scale: 1,
            });
        }
    }
    // The Pareto front, then the points.
    let mut front: Vec<(f64, f64)> = pts
        .iter()
        .filter(|r| r.pareto)
        .map(|r| (r.time_s, r.rmse))
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    chart
        .draw_series(LineSeries::new(front.clone(), BLACK.stroke_width(1)))
        .map_err(err)?;
    chart
        .draw_series(
            front
                .iter()
                .map(|&p| Circle::new(p, 8, BLACK.stroke_width(1))),
        )
        .map_err(err)?;
    for (i, (group, color)) in GROUPS.iter().enumerate() {
        let style = color.filled();
        for r in pts.iter().filter(|r| r.group == *group) {
            let p = (r.time_s, r.rmse);
            match i {
                0 => chart.draw_series([Circle::new(p, 4, style)]),
                1 => chart.draw_series([TriangleMarker::new(p, 6, style)]),
                2 => chart.draw_series([Cross::new(p, 4, color.stroke_width(2))]),
                _ => chart.draw_series([Circle::new(p, 4, color.stroke_width(2))]),
            }
            .map_err(err)?;
        }
        // Legend, right of the chart.
        let (lx, ly) = (PLOT_W as i32 - 185, 70 + 22 * i as i32);
        let pen = match i {
            0 => root.draw(&Circle::new((lx, ly), 4, style)),
            1 => root.draw(&TriangleMarker::new((lx, ly), 6, style)),
            2 => root.draw(&Cross::new((lx, ly), 4, color.stroke_width(2))),
            _ => root.draw(&Circle::new((lx, ly), 4, color.stroke_width(2))),
        };
        pen.map_err(err)?;
        labels.push(Label {
            text: (*group).to_string(),
            x: lx + 12,
            y: ly,
            align: -1,
            scale: 1,
        });
    }
    let ly = 70 + 22 * GROUPS.len() as i32;
    let lx = PLOT_W as i32 - 185;
    root.draw(&Circle::new((lx, ly), 8, BLACK.stroke_width(1)))
        .map_err(err)?;
    labels.push(Label {
        text: "Pareto front".into(),
        x: lx + 12,
        y: ly,
        align: -1,
        scale: 1,
    });
    // Point labels for uniform sampling (the adaptive points are too close to label).
    for r in pts.iter().filter(|r| r.group == "uniform") {
        let (px, py) = chart.backend_coord(&(r.time_s, r.rmse));
        labels.push(Label {
            text: format!("{} spp", r.spp.unwrap_or(0)),
            x: px + 8,
            y: py - 8,
            align: -1,
            scale: 1,
        });
    }
    let (cx, _) = chart.backend_coord(&((t0 * t1).sqrt(), e0));
    labels.push(Label {
        text: format!(
            "RMSE vs time: {} {}x{}, reference {} spp",
            report.scene, report.width, report.height, report.reference_spp
        ),
        x: cx,
        y: 18,
        align: 0,
        scale: 1,
    });
    labels.push(Label {
        text: format!("{}, {}", report.machine, report.date_utc),
        x: cx,
        y: 38,
        align: 0,
        scale: 1,
    });
    labels.push(Label {
        text: format!("render time, s (median of {}, log scale)", report.repeat),
        x: cx,
        y: PLOT_H as i32 - 22,
        align: 0,
        scale: 1,
    });
    labels.push(Label {
        text: "RMSE (log)".into(),
        x: 8,
        y: 38,
        align: -1,
        scale: 1,
    });
    Ok(labels)
}
