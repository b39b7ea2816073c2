//! Line plots rendered to PNG bytes with plotters: axes with ticks and labels, several series, a
//! legend and vertical event marks. Text is drawn with the vendored DejaVu Sans Mono (no system
//! fonts needed). Pure: it returns bytes and never writes files.

use std::sync::OnceLock;

use plotters::prelude::*;

/// An RGB colour.
pub type Rgb = [u8; 3];

/// The font family name the vendored face is registered under.
const FONT: &str = "sans-serif";
/// DejaVu Sans Mono, vendored with its licence in `vehicle-agent/assets/`.
const FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSansMono.ttf");
const MARK: RGBColor = RGBColor(150, 150, 150);
/// Below this size no plot fits its axes, labels and legend, px.
const MIN_WIDTH_PX: usize = 210;
const MIN_HEIGHT_PX: usize = 200;
/// Share of the data's height added above and below, so lines do not touch the axes.
const Y_PAD_FRACTION: f64 = 0.08;

/// Why a plot could not be rendered.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("plot has no finite data to draw")]
    NoData,
    #[error("plot size {width}x{height} is too small")]
    TooSmall { width: usize, height: usize },
    #[error("the plot's font could not be loaded")]
    Font,
    #[error("drawing the plot failed: {0}")]
    Draw(String),
    #[error("PNG encoding failed: {0}")]
    Encode(#[from] png::EncodingError),
}

/// One line of data.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub color: Rgb,
    pub points: Vec<(f64, f64)>,
}

/// A plot: title, axis labels, series and vertical marks (e.g. waypoint changes).
#[derive(Debug, Clone, PartialEq)]
pub struct LinePlot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// x positions of vertical dashed marks, and their legend label.
    pub marks_x: Vec<f64>,
    pub marks_label: String,
    pub width: usize,
    pub height: usize,
}

/// Registers the vendored font once per process (plotters keeps fonts in a global table).
fn font_registered() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

/// The finite data's x and y ranges, x widened when flat and y padded.
fn data_ranges(plot: &LinePlot) -> Result<(std::ops::Range<f64>, std::ops::Range<f64>), PlotError> {
    let (mut x_lo, mut x_hi, mut y_lo, mut y_hi) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in plot
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| p.0.is_finite() && p.1.is_finite())
    {
        x_lo = x_lo.min(x);
        x_hi = x_hi.max(x);
        y_lo = y_lo.min(y);
        y_hi = y_hi.max(y);
    }
    if !x_lo.is_finite() || !y_lo.is_finite() {
        return Err(PlotError::NoData);
    }
    if x_hi - x_lo < 1e-9 {
        x_hi = x_lo + 1.0;
    }
    let pad = ((y_hi - y_lo) * Y_PAD_FRACTION).max(1e-3);
    Ok((x_lo..x_hi, (y_lo - pad)..(y_hi + pad)))
}

/// The finite runs of a series: a non-finite point breaks the line.
fn finite_runs(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    points
        .split(|(x, y)| !(x.is_finite() && y.is_finite()))
        .filter(|run| !run.is_empty())
        .map(<[(f64, f64)]>::to_vec)
        .collect()
}

fn draw_error(e: impl std::fmt::Display) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// Render the plot as PNG bytes.
pub fn render_png(plot: &LinePlot) -> Result<Vec<u8>, PlotError> {
    let (w, h) = (plot.width, plot.height);
    if w < MIN_WIDTH_PX || h < MIN_HEIGHT_PX {
        return Err(PlotError::TooSmall {
            width: w,
            height: h,
        });
    }
    let (x_range, y_range) = data_ranges(plot)?;
    font_registered()?;
    let mut rgb = vec![255u8; w * h * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w as u32, h as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&plot.title, (FONT, 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(x_range.clone(), y_range.clone())
            .map_err(draw_error)?;
        chart
            .configure_mesh()
            .x_desc(&plot.x_label)
            .y_desc(&plot.y_label)
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 15))
            .light_line_style(RGBColor(240, 240, 240))
            .draw()
            .map_err(draw_error)?;
        let marks: Vec<f64> = plot
            .marks_x
            .iter()
            .copied()
            .filter(|m| m.is_finite() && x_range.contains(m))
            .collect();
        for (k, &mx) in marks.iter().enumerate() {
            let series = chart
                .draw_series(DashedLineSeries::new(
                    [(mx, y_range.start), (mx, y_range.end)],
                    5,
                    5,
                    MARK.stroke_width(1),
                ))
                .map_err(draw_error)?;
            if k == 0 && !plot.marks_label.is_empty() {
                series
                    .label(&plot.marks_label)
                    .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], MARK));
            }
        }
        for s in &plot.series {
            let color = RGBColor(s.color[0], s.color[1], s.color[2]);
            for (k, run) in finite_runs(&s.points).into_iter().enumerate() {
                let series = chart
                    .draw_series(LineSeries::new(run, color.stroke_width(2)))
                    .map_err(draw_error)?;
                if k == 0 {
                    series.label(&s.label).legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2))
                    });
                }
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font((FONT, 13))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()
            .map_err(draw_error)?;
        root.present().map_err(draw_error)?;
    }
    encode(w, h, &rgb)
}

fn encode(w: usize, h: usize, rgb: &[u8]) -> Result<Vec<u8>, PlotError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w as u32, h as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header()?;
        writer.write_image_data(rgb)?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plot(series: Vec<Series>) -> LinePlot {
        LinePlot {
            title: "test".into(),
            x_label: "time (s)".into(),
            y_label: "depth (m)".into(),
            series,
            marks_x: vec![5.0],
            marks_label: "mark".into(),
            width: 400,
            height: 300,
        }
    }

    fn decode(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().expect("decodes");
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).expect("a frame");
        (info.width, info.height, buf)
    }

    #[test]
    fn a_plot_renders_to_a_png_of_its_size_with_its_series_in_its_colour() {
        let red = [200, 0, 0];
        let p = plot(vec![Series {
            label: "a".into(),
            color: red,
            points: vec![(0.0, 1.0), (10.0, 2.0)],
        }]);
        let bytes = render_png(&p).expect("renders");
        assert_eq!(&bytes[1..4], b"PNG");
        let (w, h, px) = decode(&bytes);
        assert_eq!((w, h), (400, 300));
        let red_px = px.chunks(3).filter(|c| c == &red).count();
        assert!(red_px > 100, "the series is drawn: {red_px} red pixels");
        let dark_px = px.chunks(3).filter(|c| c.iter().all(|v| *v < 60)).count();
        assert!(
            dark_px > 500,
            "axes and text are drawn: {dark_px} dark pixels"
        );
    }

    #[test]
    fn non_finite_points_break_a_line_and_do_not_fail_it() {
        let runs = finite_runs(&[(0.0, 1.0), (1.0, f64::NAN), (2.0, 2.0), (3.0, 3.0)]);
        assert_eq!(runs, vec![vec![(0.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]);
        let p = plot(vec![Series {
            label: "a".into(),
            color: [0, 0, 200],
            points: vec![(0.0, 1.0), (1.0, f64::INFINITY), (2.0, 2.0), (3.0, 3.0)],
        }]);
        assert!(render_png(&p).is_ok());
    }

    #[test]
    fn empty_and_tiny_plots_are_errors() {
        assert!(matches!(render_png(&plot(vec![])), Err(PlotError::NoData)));
        let mut tiny = plot(vec![Series {
            label: "a".into(),
            color: [0, 0, 0],
            points: vec![(0.0, 0.0), (1.0, 1.0)],
        }]);
        tiny.width = 50;
        assert!(matches!(
            render_png(&tiny),
            Err(PlotError::TooSmall { width: 50, .. })
        ));
    }
}
