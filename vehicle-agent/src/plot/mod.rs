//! Line plots rendered to PNG bytes with a built-in bitmap font (no system fonts): axes with
//! ticks and labels, several series, a legend and vertical event marks. Pure: it returns bytes
//! and never writes files.

mod font;

use font::{glyph, GLYPH_H, GLYPH_W};

/// An RGB colour.
pub type Rgb = [u8; 3];

/// Why a plot could not be rendered.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("plot has no finite data to draw")]
    NoData,
    #[error("plot size {width}x{height} is too small")]
    TooSmall { width: usize, height: usize },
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

const WHITE: Rgb = [255, 255, 255];
const BLACK: Rgb = [0, 0, 0];
const GRID: Rgb = [225, 225, 225];
const MARK: Rgb = [150, 150, 150];
/// Font pixels are drawn as SCALE x SCALE blocks.
const SCALE: usize = 2;
const CHAR_ADVANCE: usize = (GLYPH_W + 1) * SCALE;
const MARGIN_LEFT: usize = 90;
const MARGIN_RIGHT: usize = 20;
const MARGIN_TOP: usize = 40;
const MARGIN_BOTTOM: usize = 60;

struct Canvas {
    w: usize,
    h: usize,
    px: Vec<u8>,
}

impl Canvas {
    fn new(w: usize, h: usize) -> Self {
        Self {
            w,
            h,
            px: vec![255; w * h * 3],
        }
    }

    fn set(&mut self, x: i64, y: i64, c: Rgb) {
        if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
            let i = (y as usize * self.w + x as usize) * 3;
            self.px[i..i + 3].copy_from_slice(&c);
        }
    }

    fn line(&mut self, (x0, y0): (i64, i64), (x1, y1): (i64, i64), c: Rgb, thick: bool) {
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
        let (mut x, mut y, mut err) = (x0, y0, dx + dy);
        // Bresenham; bounded by the number of pixels between the ends.
        for _ in 0..=(dx - dy + 1) {
            self.set(x, y, c);
            if thick {
                self.set(x + 1, y, c);
                self.set(x, y + 1, c);
            }
            if x == x1 && y == y1 {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }

    fn rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb) {
        for y in y0..=y1 {
            for x in x0..=x1 {
                self.set(x, y, c);
            }
        }
    }

    /// Text with its top-left corner at (x, y); `vertical` draws it bottom-to-top.
    fn text(&mut self, x: i64, y: i64, s: &str, c: Rgb, vertical: bool) {
        for (k, ch) in s.chars().enumerate() {
            let g = glyph(ch);
            for (row, bits) in g.iter().enumerate() {
                for col in 0..GLYPH_W {
                    if bits & (1 << (GLYPH_W - 1 - col)) == 0 {
                        continue;
                    }
                    for a in 0..SCALE {
                        for b in 0..SCALE {
                            let (fx, fy) = (
                                (k * CHAR_ADVANCE + col * SCALE + a) as i64,
                                (row * SCALE + b) as i64,
                            );
                            if vertical {
                                self.set(x + fy, y - fx, c);
                            } else {
                                self.set(x + fx, y + fy, c);
                            }
                        }
                    }
                }
            }
        }
    }
}

fn text_width(s: &str) -> usize {
    s.chars().count() * CHAR_ADVANCE
}

/// Tick positions at a "nice" step (1, 2 or 5 times a power of ten) covering [lo, hi].
fn nice_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    let span = (hi - lo).max(1e-12);
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| span / s <= target as f64)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() * step;
    (0..=target * 2 + 2)
        .map(|i| first + i as f64 * step)
        .take_while(|v| *v <= hi + 1e-9 * span)
        .collect()
}

fn format_tick(v: f64, step: f64) -> String {
    let decimals = if step >= 1.0 {
        0
    } else {
        (-step.log10().floor()) as usize
    };
    format!("{v:.decimals$}")
}

/// Render the plot as PNG bytes.
pub fn render_png(plot: &LinePlot) -> Result<Vec<u8>, PlotError> {
    let (w, h) = (plot.width, plot.height);
    if w < MARGIN_LEFT + MARGIN_RIGHT + 100 || h < MARGIN_TOP + MARGIN_BOTTOM + 100 {
        return Err(PlotError::TooSmall {
            width: w,
            height: h,
        });
    }
    let finite = plot
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| p.0.is_finite() && p.1.is_finite());
    let (mut x_lo, mut x_hi, mut y_lo, mut y_hi) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in finite {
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
    let pad = ((y_hi - y_lo) * 0.08).max(1e-3);
    y_lo -= pad;
    y_hi += pad;

    let mut cv = Canvas::new(w, h);
    let (px0, px1) = (MARGIN_LEFT as f64, (w - MARGIN_RIGHT) as f64);
    let (py0, py1) = (MARGIN_TOP as f64, (h - MARGIN_BOTTOM) as f64);
    let to_px = |x: f64, y: f64| -> (i64, i64) {
        let fx = px0 + (x - x_lo) / (x_hi - x_lo) * (px1 - px0);
        let fy = py1 - (y - y_lo) / (y_hi - y_lo) * (py1 - py0);
        (fx.round() as i64, fy.round() as i64)
    };

    // Grid and ticks.
    let xt = nice_ticks(x_lo, x_hi, 10);
    let yt = nice_ticks(y_lo, y_hi, 8);
    let x_step = if xt.len() > 1 { xt[1] - xt[0] } else { 1.0 };
    let y_step = if yt.len() > 1 { yt[1] - yt[0] } else { 1.0 };
    for &x in &xt {
        let (sx, _) = to_px(x, y_lo);
        cv.line((sx, py0 as i64), (sx, py1 as i64), GRID, false);
        let label = format_tick(x, x_step);
        cv.text(
            sx - text_width(&label) as i64 / 2,
            py1 as i64 + 8,
            &label,
            BLACK,
            false,
        );
    }
    for &y in &yt {
        let (_, sy) = to_px(x_lo, y);
        cv.line((px0 as i64, sy), (px1 as i64, sy), GRID, false);
        let label = format_tick(y, y_step);
        cv.text(
            px0 as i64 - 8 - text_width(&label) as i64,
            sy - (GLYPH_H * SCALE / 2) as i64,
            &label,
            BLACK,
            false,
        );
    }
    // Event marks, dashed.
    for &mx in plot
        .marks_x
        .iter()
        .filter(|m| m.is_finite() && **m >= x_lo && **m <= x_hi)
    {
        let (sx, _) = to_px(mx, y_lo);
        let mut y = py0 as i64;
        while y < py1 as i64 {
            cv.line((sx, y), (sx, (y + 5).min(py1 as i64)), MARK, false);
            y += 10;
        }
    }
    // Series.
    for s in &plot.series {
        let mut prev: Option<(i64, i64)> = None;
        for &(x, y) in &s.points {
            if !(x.is_finite() && y.is_finite()) {
                prev = None;
                continue;
            }
            let p = to_px(x, y);
            if let Some(q) = prev {
                cv.line(q, p, s.color, true);
            }
            prev = Some(p);
        }
    }
    // Axes box.
    let (bx0, by0, bx1, by1) = (px0 as i64, py0 as i64, px1 as i64, py1 as i64);
    cv.line((bx0, by0), (bx1, by0), BLACK, false);
    cv.line((bx0, by1), (bx1, by1), BLACK, false);
    cv.line((bx0, by0), (bx0, by1), BLACK, false);
    cv.line((bx1, by0), (bx1, by1), BLACK, false);
    // Labels.
    cv.text(
        (w as i64 - text_width(&plot.title) as i64) / 2,
        10,
        &plot.title,
        BLACK,
        false,
    );
    let xl = &plot.x_label;
    cv.text(
        (px0 as i64 + px1 as i64 - text_width(xl) as i64) / 2,
        h as i64 - 24,
        xl,
        BLACK,
        false,
    );
    let yl = &plot.y_label;
    cv.text(
        10,
        (py0 as i64 + py1 as i64 + text_width(yl) as i64) / 2,
        yl,
        BLACK,
        true,
    );
    // Legend, top right inside the axes.
    let mut entries: Vec<(String, Rgb)> = plot
        .series
        .iter()
        .map(|s| (s.label.clone(), s.color))
        .collect();
    if !plot.marks_x.is_empty() && !plot.marks_label.is_empty() {
        entries.push((plot.marks_label.clone(), MARK));
    }
    let legend_w = entries
        .iter()
        .map(|(l, _)| text_width(l))
        .max()
        .unwrap_or(0) as i64
        + 40;
    let line_h = (GLYPH_H * SCALE + 6) as i64;
    let (lx, ly) = (bx1 - legend_w - 8, by0 + 8);
    cv.rect(
        lx,
        ly,
        lx + legend_w,
        ly + line_h * entries.len() as i64 + 4,
        WHITE,
    );
    for (k, (label, color)) in entries.iter().enumerate() {
        let y = ly + 4 + k as i64 * line_h;
        cv.line((lx + 4, y + 7), (lx + 28, y + 7), *color, true);
        cv.text(lx + 34, y, label, BLACK, false);
    }
    encode(&cv)
}

fn encode(cv: &Canvas) -> Result<Vec<u8>, PlotError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, cv.w as u32, cv.h as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header()?;
        writer.write_image_data(&cv.px)?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_numbers_inside_the_range() {
        let t = nice_ticks(0.3, 97.0, 10);
        assert_eq!(t.first().copied(), Some(10.0));
        assert!(t
            .iter()
            .all(|v| (v / 10.0).fract().abs() < 1e-9 && *v <= 97.0));
    }

    #[test]
    fn a_plot_renders_to_a_png_of_its_size() {
        let plot = LinePlot {
            title: "test".into(),
            x_label: "time (s)".into(),
            y_label: "depth (m)".into(),
            series: vec![Series {
                label: "a".into(),
                color: [200, 0, 0],
                points: vec![(0.0, 1.0), (10.0, 2.0)],
            }],
            marks_x: vec![5.0],
            marks_label: "mark".into(),
            width: 400,
            height: 300,
        };
        let bytes = render_png(&plot).expect("renders");
        assert_eq!(&bytes[1..4], b"PNG");
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let reader = decoder.read_info().expect("decodes");
        assert_eq!((reader.info().width, reader.info().height), (400, 300));
    }

    #[test]
    fn empty_plots_are_an_error() {
        let plot = LinePlot {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            series: vec![],
            marks_x: vec![],
            marks_label: String::new(),
            width: 400,
            height: 300,
        };
        assert!(matches!(render_png(&plot), Err(PlotError::NoData)));
    }
}
