//! The evaluation's success-vs-tries figure as a PNG (plotters, bitmap backend): one panel per
//! articulation type, one line per scorer, tries on a log axis as in the paper's figure. Text
//! uses the embedded DejaVu Sans, so no system font is needed. Returns the PNG's bytes.

use crate::error::{Error, Result};
use plotters::prelude::*;

const FONT: &[u8] = include_bytes!("../../../../assets/fonts/DejaVuSans.ttf");

/// One line: its panel (articulation type), its legend (scorer) and the fraction of the type's
/// objects solved within k = 1, 2, … tries.
pub struct Series<'a> {
    pub panel: &'a str,
    pub name: &'a str,
    pub values: &'a [f64],
}

/// Colours of the scorers, in the order they first appear.
const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn plot_error(e: impl std::fmt::Display) -> Error {
    Error::output(format!("drawing the plot: {e}"))
}

/// The curves in `panels` order, 2 panels per row, `width` × `height` pixels.
pub fn success_curves_png(title: &str, panels: &[&str], series: &[Series], width: u32, height: u32) -> Result<Vec<u8>> {
    // The bytes are the embedded file, known to parse (tested); a failure leaves text out.
    register_font();
    let mut names: Vec<&str> = Vec::new();
    for s in series {
        if !names.contains(&s.name) {
            names.push(s.name);
        }
    }
    let kmax = (series.iter().map(|s| s.values.len()).max().unwrap_or(1) + 1) as f64;
    let mut buf = vec![255u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let root = root.titled(title, ("sans-serif", 24)).map_err(plot_error)?;
        let rows = panels.len().div_ceil(2).max(1);
        let areas = root.split_evenly((rows, 2));
        for (area, panel) in areas.iter().zip(panels) {
            let mut chart = ChartBuilder::on(area)
                .caption(panel.replace('_', " "), ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(50)
                .build_cartesian_2d((1f64..kmax).log_scale(), 0f64..1f64)
                .map_err(plot_error)?;
            chart
                .configure_mesh()
                .x_desc("tries (candidates decoded), log scale")
                .y_desc("fraction of objects solved")
                .x_label_formatter(&|x| format!("{x:.0}"))
                .label_style(("sans-serif", 14))
                .draw()
                .map_err(plot_error)?;
            for s in series.iter().filter(|s| s.panel == *panel) {
                let k = names.iter().position(|n| *n == s.name).unwrap_or(0);
                let c = COLORS[k % COLORS.len()];
                // Earlier scorers drawn wider, so curves that coincide stay visible as nested lines.
                let width = 2 + 2 * (names.len() - 1 - k) as u32;
                // A step function: solved within k tries holds from k to k + 1.
                let pts = s.values.iter().enumerate().flat_map(|(k, &v)| [((k + 1) as f64, v), ((k + 2) as f64, v)]);
                chart
                    .draw_series(LineSeries::new(pts, c.stroke_width(width)))
                    .map_err(plot_error)?
                    .label(s.name)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(width)));
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 15))
                .draw()
                .map_err(plot_error)?;
        }
        root.present().map_err(plot_error)?;
    }
    encode_png(buf, width, height)
}

fn register_font() {
    use std::sync::Once;
    static FONT_ONCE: Once = Once::new();
    FONT_ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

fn encode_png(buf: Vec<u8>, width: u32, height: u32) -> Result<Vec<u8>> {
    let img = image::RgbImage::from_raw(width, height, buf).ok_or_else(|| plot_error("buffer size"))?;
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).map_err(plot_error)?;
    Ok(png)
}

/// Lines of y (a fraction, 0–1) over x, with markers: e.g. drawers solved vs annotation noise.
pub fn fraction_lines_png(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    lines: &[(&str, Vec<(f64, f64)>)],
    width: u32,
    height: u32,
) -> Result<Vec<u8>> {
    register_font();
    let xmax = lines.iter().flat_map(|(_, p)| p.iter().map(|q| q.0)).fold(1.0, f64::max);
    let mut buf = vec![255u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0f64..xmax * 1.02, 0f64..1.02f64)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(plot_error)?;
        for (k, (name, pts)) in lines.iter().enumerate() {
            let c = COLORS[k % COLORS.len()];
            let w = 2 + 2 * (lines.len() - 1 - k) as u32;
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(w)))
                .map_err(plot_error)?
                .label(*name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(w)));
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled()))).map_err(plot_error)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .draw()
            .map_err(plot_error)?;
        root.present().map_err(plot_error)?;
    }
    encode_png(buf, width, height)
}

/// One panel of `log_x_panels_png`: its title and lines (legend, points), drawn with markers.
pub struct Panel<'a> {
    pub title: String,
    pub lines: Vec<(&'a str, Vec<(f64, f64)>)>,
}

/// The axes of `log_x_panels_png`: the figure's title, the axis names, the x range (log
/// scale) and an x value drawn as a grey vertical line (e.g. the method's tolerance).
pub struct LogAxes<'a> {
    pub title: &'a str,
    pub x_desc: &'a str,
    pub y_desc: &'a str,
    pub range: (f64, f64),
    pub mark: Option<f64>,
}

/// Panels of fractions (0–1) over a log x axis, 2 panels per row, `width` × `height` pixels.
pub fn log_x_panels_png(axes: &LogAxes, panels: &[Panel], (width, height): (u32, u32)) -> Result<Vec<u8>> {
    let LogAxes { title, x_desc, y_desc, range: (x0, x1), mark } = *axes;
    register_font();
    let mut buf = vec![255u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let root = root.titled(title, ("sans-serif", 22)).map_err(plot_error)?;
        let rows = panels.len().div_ceil(2).max(1);
        for (area, panel) in root.split_evenly((rows, 2)).iter().zip(panels) {
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(50)
                .build_cartesian_2d((x0..x1).log_scale(), 0f64..1.02f64)
                .map_err(plot_error)?;
            chart
                .configure_mesh()
                .x_desc(x_desc)
                .y_desc(y_desc)
                .x_label_formatter(&|x| format!("{x}"))
                .label_style(("sans-serif", 14))
                .draw()
                .map_err(plot_error)?;
            if let Some(m) = mark {
                chart
                    .draw_series(LineSeries::new([(m, 0.0), (m, 1.02)], RGBColor(170, 170, 170).stroke_width(1)))
                    .map_err(plot_error)?;
            }
            for (k, (name, pts)) in panel.lines.iter().enumerate() {
                let c = COLORS[k % COLORS.len()];
                let w = 2 + (panel.lines.len() - 1 - k) as u32;
                let pts: Vec<(f64, f64)> = pts.iter().copied().filter(|p| p.1.is_finite()).collect();
                chart
                    .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(w)))
                    .map_err(plot_error)?
                    .label(*name)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(w)));
                chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, c.filled()))).map_err(plot_error)?;
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .draw()
                .map_err(plot_error)?;
        }
        root.present().map_err(plot_error)?;
    }
    encode_png(buf, width, height)
}
