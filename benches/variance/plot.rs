//! The charts, drawn with plotters into PNG and SVG: relMSE against render time on log–log
//! axes (one panel per scene, one line per strategy, a line of slope −1), and the efficiency
//! of each strategy relative to the balance heuristic (one bar per scene, log axis).
//!
//! Text needs a system font (plotters' `ttf` feature, through fontconfig). If drawing a PNG
//! with text fails, it is drawn again without any text and a note is printed; `--no-png-text`
//! asks for that directly. SVG charts always carry their text.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::error::Error;
use std::path::Path;

type PlotResult = std::result::Result<(), Box<dyn Error>>;

/// Colours by strategy index (the "tab10" palette), the same in every chart.
const COLORS: [RGBColor; 10] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0x8c, 0x56, 0x4b),
    RGBColor(0xe3, 0x77, 0xc2),
    RGBColor(0x7f, 0x7f, 0x7f),
    RGBColor(0xbc, 0xbd, 0x22),
    RGBColor(0x17, 0xbe, 0xcf),
];

/// The colour of strategy number `i`.
pub fn color(i: usize) -> RGBColor {
    COLORS[i % COLORS.len()]
}

/// One strategy's convergence: (seconds, relMSE) medians at increasing spp.
pub struct Curve {
    /// Strategy id.
    pub label: String,
    /// Index into the palette.
    pub color: usize,
    /// (median seconds, median relMSE), by increasing spp.
    pub points: Vec<(f64, f64)>,
}

/// One panel of the convergence chart.
pub struct Panel {
    /// Title (scene and resolution).
    pub title: String,
    /// The strategies' curves.
    pub curves: Vec<Curve>,
    /// The curve through whose last point the slope −1 line is drawn.
    pub anchor: usize,
}

/// One bar: the median and the range over seeds.
#[derive(Clone, Copy, Debug)]
pub struct Bar {
    /// Median over seeds.
    pub median: f64,
    /// Smallest value over seeds.
    pub min: f64,
    /// Largest value over seeds.
    pub max: f64,
}

/// Bars of the efficiency chart: per strategy, one bar per scene (None: not run).
pub struct Bars {
    /// Strategy ids, left to right.
    pub strategies: Vec<String>,
    /// (scene id, efficiency relative to balance per strategy).
    pub scenes: Vec<(String, Vec<Option<Bar>>)>,
}

/// A chart that can be drawn on any backend, with or without text.
trait Chart {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, text: bool) -> PlotResult
    where
        DB::ErrorType: 'static;
}

/// Draws `chart` into `base.png` and `base.svg`; retries the PNG without text if the first
/// attempt fails (no usable font), or draws it without text directly if `png_text` is false.
fn both(base: &Path, size: (u32, u32), png_text: bool, chart: &impl Chart) -> PlotResult {
    let png = base.with_extension("png");
    let svg = base.with_extension("svg");
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        chart.draw(&root, true)?;
        root.present()?;
    }
    let attempt = |text: bool| -> PlotResult {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        chart.draw(&root, text)?;
        root.present()?;
        Ok(())
    };
    if png_text {
        if let Err(e) = attempt(true) {
            eprintln!(
                "variance: {}: drawing with text failed ({e}); drawing without text",
                png.display()
            );
            attempt(false)?;
        }
    } else {
        attempt(false)?;
    }
    Ok(())
}

/// Log-axis bounds around `values` (positive ones), widened by a factor `pad` on each side.
fn log_bounds(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo.is_finite() && hi > 0.0 {
        (lo / pad, hi * pad)
    } else {
        (0.1, 10.0)
    }
}

/// Formats an axis value of a log axis compactly (1e-3, 0.01, 0.1, 1, 10, 1e3).
fn log_label(v: &f64) -> String {
    if *v >= 0.01 && *v < 1000.0 {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        format!("{v:.0e}")
    }
}

/// Width of the legend column of the convergence chart, in pixels.
const LEGEND_WIDTH: u32 = 190;

fn draw_convergence<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[Panel],
    text: bool,
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (width, _) = root.dim_in_pixel();
    let (charts, legend) = root.split_horizontally(width.saturating_sub(LEGEND_WIDTH));
    let areas = charts.split_evenly((1, panels.len().max(1)));
    let dashed = ShapeStyle::from(&BLACK.mix(0.6)).stroke_width(1);
    for (area, panel) in areas.iter().zip(panels) {
        let all = || panel.curves.iter().flat_map(|c| c.points.iter());
        let (x0, x1) = log_bounds(all().map(|p| p.0), 1.3);
        let (y0, y1) = log_bounds(all().map(|p| p.1), 1.6);
        let mut builder = ChartBuilder::on(area);
        builder.margin(12);
        if text {
            builder
                .caption(&panel.title, ("sans-serif", 20))
                .x_label_area_size(42)
                .y_label_area_size(62);
        } else {
            builder.x_label_area_size(0).y_label_area_size(0);
        }
        let mut chart = builder.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
        let mut mesh = chart.configure_mesh();
        mesh.light_line_style(RGBColor(235, 235, 235));
        if text {
            mesh.x_desc("render time (s)")
                .y_desc("relMSE")
                .x_label_formatter(&log_label)
                .y_label_formatter(&log_label)
                .label_style(("sans-serif", 14));
        } else {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw()?;

        // The slope −1 line (MSE ∝ 1/time) through the anchor curve's last point.
        if let Some(&(ax, ay)) = panel.curves.get(panel.anchor).and_then(|c| c.points.last()) {
            let line = [(x0, ay * ax / x0), (x1, ay * ax / x1)];
            chart.draw_series(DashedLineSeries::new(line, 6, 4, dashed))?;
        }
        for curve in &panel.curves {
            let c = color(curve.color);
            let style = ShapeStyle::from(&c).stroke_width(2);
            chart.draw_series(LineSeries::new(curve.points.iter().copied(), style))?;
            chart.draw_series(curve.points.iter().map(|p| Circle::new(*p, 3, c.filled())))?;
        }
    }

    // One legend for all panels (a strategy has the same colour everywhere).
    let mut entries: Vec<(&str, usize)> = Vec::new();
    for curve in panels.iter().flat_map(|p| &p.curves) {
        if !entries.iter().any(|e| e.0 == curve.label) {
            entries.push((curve.label.as_str(), curve.color));
        }
    }
    entries.sort_by_key(|e| e.1);
    let font = ("sans-serif", 14).into_font().color(&BLACK);
    for (i, (label, c)) in entries.iter().enumerate() {
        let y = 60 + 24 * i as i32;
        let style = ShapeStyle::from(&color(*c)).stroke_width(3);
        legend.draw(&PathElement::new(vec![(8, y), (36, y)], style))?;
        if text {
            legend.draw(&Text::new(*label, (44, y - 8), font.clone()))?;
        }
    }
    let y = 60 + 24 * entries.len() as i32;
    legend.draw(&PathElement::new(vec![(8, y), (18, y)], dashed))?;
    legend.draw(&PathElement::new(vec![(24, y), (36, y)], dashed))?;
    if text {
        legend.draw(&Text::new("slope −1", (44, y - 8), font.clone()))?;
        legend.draw(&Text::new("(relMSE ∝ 1/time)", (44, y + 8), font))?;
    }
    Ok(())
}

struct Convergence<'a>(&'a [Panel]);

impl Chart for Convergence<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, text: bool) -> PlotResult
    where
        DB::ErrorType: 'static,
    {
        draw_convergence(root, self.0, text)
    }
}

/// Draws `base.png` and `base.svg`: relMSE against time, one panel per scene.
pub fn convergence(base: &Path, panels: &[Panel], png_text: bool) -> PlotResult {
    let size = (540 * panels.len().max(1) as u32 + LEGEND_WIDTH, 520);
    both(base, size, png_text, &Convergence(panels))
}

fn draw_efficiency<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    bars: &Bars,
    text: bool,
) -> PlotResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let n = bars.strategies.len();
    let values = || {
        bars.scenes
            .iter()
            .flat_map(|(_, v)| v.iter().flatten().flat_map(|b| [b.min, b.max]))
    };
    let (lo, hi) = log_bounds(values().chain([1.0]), 1.8);
    let hi = hi * 4.0; // room for the legend
    let mut builder = ChartBuilder::on(root);
    builder.margin(14);
    if text {
        builder
            .caption(
                "efficiency 1/(relMSE × time) relative to the balance heuristic",
                ("sans-serif", 20),
            )
            .x_label_area_size(34)
            .y_label_area_size(62);
    } else {
        builder.x_label_area_size(0).y_label_area_size(0);
    }
    let mut chart = builder.build_cartesian_2d(0f64..n as f64, (lo..hi).log_scale())?;
    let mut mesh = chart.configure_mesh();
    mesh.disable_x_mesh()
        .x_labels(0)
        .light_line_style(RGBColor(235, 235, 235));
    if text {
        mesh.y_desc("efficiency / balance's")
            .y_label_formatter(&log_label)
            .label_style(("sans-serif", 14));
    } else {
        mesh.y_labels(0);
    }
    mesh.draw()?;

    let k = bars.scenes.len().max(1) as f64;
    let width = 0.8 / k;
    for (s, (scene, values)) in bars.scenes.iter().enumerate() {
        let c = color(s);
        let rects = values.iter().enumerate().filter_map(|(i, v)| {
            let v = (*v)?.median;
            let x = i as f64 + 0.1 + s as f64 * width;
            let (a, b) = if v >= 1.0 { (1.0, v) } else { (v, 1.0) };
            Some(Rectangle::new([(x, a), (x + width * 0.92, b)], c.filled()))
        });
        let series = chart.draw_series(rects)?;
        if text {
            series
                .label(scene.as_str())
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], c.filled()));
        }
        // The range over seeds.
        chart.draw_series(values.iter().enumerate().filter_map(|(i, v)| {
            let v = (*v)?;
            let x = i as f64 + 0.1 + (s as f64 + 0.46) * width;
            Some(PathElement::new(
                vec![(x, v.min), (x, v.max)],
                BLACK.mix(0.7).stroke_width(1),
            ))
        }))?;
        if text {
            chart.draw_series(values.iter().enumerate().filter_map(|(i, v)| {
                let b = (*v)?;
                let x = i as f64 + 0.1 + (s as f64 + 0.5) * width;
                let y = if b.median >= 1.0 {
                    b.max.max(b.median) * 1.12
                } else {
                    b.min.min(b.median) / 1.12
                };
                let v = b.median;
                let label = if (0.01..10.0).contains(&v) {
                    format!("{v:.2}")
                } else {
                    format!("{v:.1e}")
                };
                let pos = if v >= 1.0 {
                    Pos::new(HPos::Center, VPos::Bottom)
                } else {
                    Pos::new(HPos::Center, VPos::Top)
                };
                Some(Text::new(
                    label,
                    (x, y),
                    ("sans-serif", 11).into_font().color(&BLACK).pos(pos),
                ))
            }))?;
        }
    }
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(0.0, 1.0), (n as f64, 1.0)],
        BLACK.stroke_width(1),
    )))?;
    if text {
        // Category labels under the axis, placed in the root's pixel coordinates.
        let style = ("sans-serif", 14)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Top));
        for (i, name) in bars.strategies.iter().enumerate() {
            let (px, py) = chart.backend_coord(&(i as f64 + 0.5, lo));
            root.draw(&Text::new(name.as_str(), (px, py + 8), style.clone()))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font(("sans-serif", 14))
            .draw()?;
    }
    Ok(())
}

impl Chart for Bars {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, text: bool) -> PlotResult
    where
        DB::ErrorType: 'static,
    {
        draw_efficiency(root, self, text)
    }
}

/// Draws `base.png` and `base.svg`: the efficiency bars.
pub fn efficiency(base: &Path, bars: &Bars, png_text: bool) -> PlotResult {
    let size = (110 * bars.strategies.len().max(4) as u32, 520);
    both(base, size, png_text, bars)
}
