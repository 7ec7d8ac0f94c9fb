//! The paper's figures, drawn with plotters into PNG files.
//!
//! Each drawing function only draws what a function of [`super::data`]
//! computed (tested against the data there):
//! - fig. 6, the demonstrations on the map: [`demonstrations`];
//! - figs. 7–10, per variable the GMM's 2σ ellipses over the data and the GMR
//!   mean with a ±2σ band ([`super::data::component_ellipses`],
//!   [`super::data::gmr_band`]): [`variable_figure`];
//! - fig. 11, expected vs actual path of the tracking experiment: [`tracking_paths`];
//! - fig. 12, computed vs recorded u_x, u_y, ω after DTW
//!   ([`super::data::velocity_series`]): [`velocities`];
//! - the evaluation overview, the runs on the map coloured by outcome: [`eval_overview`].
//!
//! Text uses DejaVu Sans, embedded in the binary (`assets/DejaVuSans.ttf`,
//! licence in `assets/LICENSE-DejaVu.txt`) and registered with plotters once,
//! so figures do not depend on the fonts of the machine.
//!
//! Each function also returns a [`Figure`]: what it drew, panel by panel
//! (title, axis labels and ranges, and per series its mark, colour, number
//! of points and extent), with the world→pixel transform of each panel. The
//! charts are built from these values and every series is drawn from the
//! points its description was made from, so the description cannot drift
//! from the picture; tests check it against the data and the PNG's pixels.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use base::file::FileError;
use gmm_core::GaussianMixture;
use image::ImageEncoder;
use nalgebra::DMatrix;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use sim2d::map::{Map, Shape};

use crate::error::{ControlError, Result};
use crate::eval::RunResult;
use crate::eval::tracking_experiment::TrackingRun;

use super::data::{component_ellipses, fig_err, gmr_band, linspace, thick_path, velocity_series};

/// The drawing error of the bitmap backend.
type DErr = DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>;

const FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

fn register_font() -> Result<()> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE
        .get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok {
        Ok(())
    } else {
        Err(fig_err(
            "font",
            "the embedded DejaVu Sans could not be parsed",
        ))
    }
}

fn draw_err<E: std::error::Error + Send + Sync>(
    path: &Path,
) -> impl Fn(DrawingAreaErrorKind<E>) -> ControlError + '_ {
    move |e| fig_err(&path.display().to_string(), e)
}

/// A closed interval `[lo, hi]` of world values (an axis range, or the
/// extent of a series' points).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Interval {
    /// The interval `[lo, hi]`.
    pub fn new(lo: f64, hi: f64) -> Self {
        Self { lo, hi }
    }

    /// Whether `v` lies in the interval (ends included).
    pub fn contains(&self, v: f64) -> bool {
        self.lo <= v && v <= self.hi
    }

    /// Whether all of `other` lies in the interval.
    pub fn covers(&self, other: &Interval) -> bool {
        self.contains(other.lo) && self.contains(other.hi)
    }

    /// The smallest interval holding every value of `vs` (`None` when there
    /// is none, or a value is not finite).
    fn of(vs: impl Iterator<Item = f64>) -> Option<Self> {
        let mut out: Option<Self> = None;
        for v in vs {
            if !v.is_finite() {
                return None;
            }
            out = Some(match out {
                None => Self::new(v, v),
                Some(i) => Self::new(i.lo.min(v), i.hi.max(v)),
            });
        }
        out
    }
}

/// A colour as drawn: RGB and opacity (1 opaque, 0 invisible).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Colour {
    /// Red, green, blue.
    pub rgb: [u8; 3],
    /// Opacity in [0, 1].
    pub alpha: f64,
}

impl Colour {
    /// The pixel this colour leaves when drawn once over the pixel `under`,
    /// with the bitmap backend's blending: opacity rounded down to 1/256,
    /// each channel moved from `under` towards the colour by that fraction
    /// (rounded towards `under`); opaque from 255/256 on.
    pub fn over(&self, under: [u8; 3]) -> [u8; 3] {
        if self.alpha >= 1.0 - 1.0 / 256.0 {
            return self.rgb;
        }
        let a = (self.alpha.max(0.0) * 256.0).floor() as u64;
        let mut out = under;
        for (o, &n) in out.iter_mut().zip(&self.rgb) {
            if n > *o {
                *o += (u64::from(n - *o) * a / 256) as u8;
            } else {
                *o -= (u64::from(*o - n) * a / 256) as u8;
            }
        }
        out
    }

    /// The pixel this colour leaves when drawn once on the white background.
    pub fn over_white(&self) -> [u8; 3] {
        self.over([255; 3])
    }

    fn from_plotters(c: &impl Color) -> Self {
        let (r, g, b) = c.rgb();
        Self {
            rgb: [r, g, b],
            alpha: c.alpha(),
        }
    }

    fn plotters(&self) -> RGBAColor {
        RGBAColor(self.rgb[0], self.rgb[1], self.rgb[2], self.alpha)
    }
}

/// How a series' points are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// A polyline through the points, `width_px` wide.
    Line {
        /// Stroke width (pixels).
        width_px: u32,
    },
    /// Each consecutive pair of points as its own segment, `width_px` wide
    /// (a thick polyline's mitres shoot off where a track turns back).
    Segments {
        /// Stroke width (pixels).
        width_px: u32,
    },
    /// The polygon through the points, filled.
    Area,
    /// A filled dot of `radius_px` at each point.
    Dots {
        /// Dot radius (pixels).
        radius_px: u32,
    },
    /// The outline of the axis-aligned rectangle with two opposite corners
    /// at the (two) points, `width_px` wide.
    Rectangle {
        /// Stroke width (pixels).
        width_px: u32,
    },
}

/// One thing drawn in a panel: a line, an area, dots or a rectangle.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// What it shows (e.g. "demonstration 1", "GMR mean", "obstacle 0").
    pub label: String,
    /// Whether the label is in the panel's legend.
    pub in_legend: bool,
    /// How the points are drawn.
    pub mark: Mark,
    /// The colour drawn with.
    pub colour: Colour,
    /// Number of points drawn.
    pub n_points: usize,
    /// Extent of the points' x (`None` without points or with a non-finite one).
    pub x_extent: Option<Interval>,
    /// Extent of the points' y (`None` without points or with a non-finite one).
    pub y_extent: Option<Interval>,
}

/// One chart of a figure: its caption, axes and series.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// The caption above the chart.
    pub title: String,
    /// The x axis label (variable and unit, e.g. "t (s)").
    pub x_label: String,
    /// The y axis label (variable and unit, e.g. "x (m)").
    pub y_label: String,
    /// The x axis range (world units).
    pub x_range: Interval,
    /// The y axis range (world units).
    pub y_range: Interval,
    /// Pixel columns of `x_range.lo` and `x_range.hi` in the image.
    pub x_px: [i32; 2],
    /// Pixel rows of `y_range.lo` and `y_range.hi` in the image (the first
    /// is the larger: rows grow downwards).
    pub y_px: [i32; 2],
    /// What is drawn, in drawing order (later over earlier).
    pub series: Vec<Series>,
}

impl Panel {
    fn new(title: String, x_label: &str, y_label: &str, x: Interval, y: Interval) -> Self {
        Self {
            title,
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_range: x,
            y_range: y,
            x_px: [0, 0],
            y_px: [0, 0],
            series: Vec::new(),
        }
    }

    /// The pixel (column, row) of the image at which the world point
    /// `(x, y)` is drawn: the chart's own linear map (plotters' rounding
    /// included) from the axis ranges onto [`Panel::x_px`] and [`Panel::y_px`].
    pub fn pixel(&self, x: f64, y: f64) -> (i32, i32) {
        (
            to_px(x, self.x_range, self.x_px),
            to_px(y, self.y_range, self.y_px),
        )
    }

    /// The series whose label starts with `prefix`, in drawing order.
    pub fn series_labelled<'s>(&'s self, prefix: &'s str) -> impl Iterator<Item = &'s Series> {
        self.series
            .iter()
            .filter(move |s| s.label.starts_with(prefix))
    }
}

/// plotters' `RangedCoordf64::map`, so that [`Panel::pixel`] lands on the
/// very pixel the chart drew.
fn to_px(v: f64, range: Interval, px: [i32; 2]) -> i32 {
    if range.hi == range.lo {
        return (px[1] - px[0]) / 2;
    }
    let logic = (v - range.lo) / (range.hi - range.lo);
    let len = px[1] - px[0];
    if len == 0 {
        return px[1];
    }
    if logic.is_infinite() {
        return if logic.is_sign_positive() {
            px[1]
        } else {
            px[0]
        };
    }
    if len > 0 {
        px[0] + (f64::from(len) * logic + 1e-3).floor() as i32
    } else {
        px[0] + (f64::from(len) * logic - 1e-3).ceil() as i32
    }
}

/// What a drawing function drew into its PNG file.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The PNG file written.
    pub path: PathBuf,
    /// Width and height of the image (pixels).
    pub size_px: (u32, u32),
    /// The title over all panels, if the figure has one.
    pub title: Option<String>,
    /// The charts, row by row.
    pub panels: Vec<Panel>,
}

type Chart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// The sizes of a chart's frame (pixels) and whether it has a fine grid.
struct Frame {
    caption: u32,
    x_labels: u32,
    y_labels: u32,
    fine_grid: bool,
}

/// The chart of `panel` on `area`: caption, axis ranges and labels all
/// from `panel`, whose pixel corners are then read back from the chart.
fn chart_on<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    panel: &mut Panel,
    frame: &Frame,
) -> std::result::Result<Chart<'a, 'b>, DErr>
where
    'b: 'a,
{
    let (x, y) = (panel.x_range, panel.y_range);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FAMILY, frame.caption))
        .margin(8)
        .x_label_area_size(frame.x_labels)
        .y_label_area_size(frame.y_labels)
        .build_cartesian_2d(x.lo..x.hi, y.lo..y.hi)?;
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(&panel.x_label)
        .y_desc(&panel.y_label)
        .label_style((FAMILY, 12));
    if !frame.fine_grid {
        mesh.light_line_style(WHITE.mix(0.0));
    }
    mesh.draw()?;
    let (x0, y0) = chart.backend_coord(&(x.lo, y.lo));
    let (x1, y1) = chart.backend_coord(&(x.hi, y.hi));
    panel.x_px = [x0, x1];
    panel.y_px = [y0, y1];
    Ok(chart)
}

/// Draws `pts` with `mark` and `colour` and records the series in `panel`.
fn add(
    chart: &mut Chart<'_, '_>,
    panel: &mut Panel,
    label: impl Into<String>,
    mark: Mark,
    colour: Colour,
    pts: Vec<(f64, f64)>,
) -> std::result::Result<(), DErr> {
    let series = Series {
        label: label.into(),
        in_legend: false,
        mark,
        colour,
        n_points: pts.len(),
        x_extent: Interval::of(pts.iter().map(|p| p.0)),
        y_extent: Interval::of(pts.iter().map(|p| p.1)),
    };
    let c = series.colour.plotters();
    match series.mark {
        Mark::Line { width_px } => {
            chart.draw_series(LineSeries::new(pts, c.stroke_width(width_px)))?;
        }
        Mark::Segments { width_px } => {
            for w in pts.windows(2) {
                chart.draw_series(std::iter::once(PathElement::new(
                    w.to_vec(),
                    c.stroke_width(width_px),
                )))?;
            }
        }
        Mark::Area => {
            chart.draw_series(std::iter::once(Polygon::new(pts, c.filled())))?;
        }
        Mark::Dots { radius_px } => {
            chart.draw_series(
                pts.into_iter()
                    .map(|p| Circle::new(p, radius_px, c.filled())),
            )?;
        }
        Mark::Rectangle { width_px } => {
            if let [a, b] = pts[..] {
                chart.draw_series(std::iter::once(Rectangle::new(
                    [a, b],
                    c.stroke_width(width_px),
                )))?;
            }
        }
    }
    panel.series.push(series);
    Ok(())
}

/// [`add`] for a line that is also named in the panel's legend.
fn add_legend_line(
    chart: &mut Chart<'_, '_>,
    panel: &mut Panel,
    label: &str,
    width_px: u32,
    colour: Colour,
    pts: Vec<(f64, f64)>,
) -> std::result::Result<(), DErr> {
    let c = colour.plotters();
    let style = c.stroke_width(width_px);
    let series = Series {
        label: label.into(),
        in_legend: true,
        mark: Mark::Line { width_px },
        colour,
        n_points: pts.len(),
        x_extent: Interval::of(pts.iter().map(|p| p.0)),
        y_extent: Interval::of(pts.iter().map(|p| p.1)),
    };
    chart
        .draw_series(LineSeries::new(pts, style))?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
    panel.series.push(series);
    Ok(())
}

fn map_outline(shape: &Shape) -> Vec<(f64, f64)> {
    match shape {
        Shape::Box([x0, y0, x1, y1]) => vec![(*x0, *y0), (*x1, *y0), (*x1, *y1), (*x0, *y1)],
        Shape::Circle([cx, cy, r]) => (0..48)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / 48.0;
                (cx + r * a.cos(), cy + r * a.sin())
            })
            .collect(),
        Shape::Polygon(pts) => pts.iter().map(|p| (p[0], p[1])).collect(),
    }
}

const MAP_FRAME: Frame = Frame {
    caption: 18,
    x_labels: 30,
    y_labels: 36,
    fine_grid: false,
};

/// The map's chart (axes exactly the map's extent) with the map drawn.
fn map_chart<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    map: &Map,
    title: String,
) -> std::result::Result<(Chart<'a, 'b>, Panel), DErr>
where
    'b: 'a,
{
    let mut panel = Panel::new(
        title,
        "x (m)",
        "y (m)",
        Interval::new(0.0, map.size[0]),
        Interval::new(0.0, map.size[1]),
    );
    let mut chart = chart_on(area, &mut panel, &MAP_FRAME)?;
    draw_map(&mut chart, &mut panel, map)?;
    Ok((chart, panel))
}

/// The colour obstacles are filled with.
pub const OBSTACLE: Colour = Colour {
    rgb: [120, 120, 120],
    alpha: 1.0,
};

fn draw_map(
    chart: &mut Chart<'_, '_>,
    panel: &mut Panel,
    map: &Map,
) -> std::result::Result<(), DErr> {
    for (i, o) in map.obstacles.iter().enumerate() {
        add(
            chart,
            panel,
            format!("obstacle {i}"),
            Mark::Area,
            OBSTACLE,
            map_outline(&o.shape),
        )?;
    }
    let purple = RGBColor(150, 80, 200);
    for (i, m) in map.moving.iter().enumerate() {
        let mut track: Vec<(f64, f64)> = m.path.iter().map(|p| (p[0], p[1])).collect();
        if let Some(&first) = track.first() {
            track.push(first);
        }
        add(
            chart,
            panel,
            format!("moving obstacle {i} track"),
            Mark::Segments { width_px: 2 },
            Colour::from_plotters(&purple),
            track,
        )?;
        let at = m.path[0];
        add(
            chart,
            panel,
            format!("moving obstacle {i}"),
            Mark::Area,
            Colour::from_plotters(&purple.mix(0.5)),
            map_outline(&m.shape.translated(at[0], at[1])),
        )?;
    }
    let r = map.start;
    add(
        chart,
        panel,
        "start region",
        Mark::Rectangle { width_px: 1 },
        Colour::from_plotters(&RGBColor(30, 120, 200)),
        vec![(r.x[0], r.y[0]), (r.x[1], r.y[1])],
    )?;
    add(
        chart,
        panel,
        "goal",
        Mark::Dots { radius_px: 6 },
        Colour::from_plotters(&RGBColor(220, 40, 40)),
        vec![(map.goal[0], map.goal[1])],
    )
}

/// A white `size` image drawn on by `draw` and written to `path`; what
/// `draw` returns (the panels it drew).
fn render<T>(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<T>,
) -> Result<T> {
    let mut buf = vec![0; size.0 as usize * size.1 as usize * 3];
    let out = {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err(path))?;
        let out = draw(&root)?;
        root.present().map_err(draw_err(path))?;
        out
    };
    write_png(path, size, &buf)?;
    Ok(out)
}

/// [`render`] of a whole figure: the panels `draw` returns, with the
/// file, size and title they were drawn with.
fn render_figure(
    path: &Path,
    size_px: (u32, u32),
    title: Option<String>,
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<Vec<Panel>>,
) -> Result<Figure> {
    let panels = render(path, size_px, draw)?;
    Ok(Figure {
        path: path.to_path_buf(),
        size_px,
        title,
        panels,
    })
}

/// Encodes the RGB pixels `rgb` of a `size` figure as PNG and writes them to
/// `path` atomically: a full disk or a missing permission is then a
/// [`ControlError::File`] naming the path, not a drawing error.
fn write_png(path: &Path, size: (u32, u32), rgb: &[u8]) -> Result<()> {
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(rgb, size.0, size.1, image::ColorType::Rgb8)
        .map_err(|e| fig_err(&path.display().to_string(), e))?;
    Ok(base::file::write_atomic(path, &png)?)
}

fn create_parent(path: &Path) -> Result<()> {
    register_font()?;
    if let Some(p) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(p).map_err(|source| FileError::Io {
            path: p.to_path_buf(),
            action: "create the folder",
            source,
        })?;
    }
    Ok(())
}

fn px(map: &Map, scale: f64) -> (u32, u32) {
    (
        (map.size[0] * scale) as u32 + 60,
        (map.size[1] * scale) as u32 + 70,
    )
}

/// Fig. 6: the demonstrations' paths on the map (series "demonstration
/// {i}", each the [`thick_path`] of `paths[i]`).
pub fn demonstrations(path: &Path, map: &Map, paths: &[Vec<[f64; 2]>]) -> Result<Figure> {
    create_parent(path)?;
    let size_px = px(map, 120.0);
    render_figure(path, size_px, None, |root| {
        let title = format!("{}: {} demonstrations", map.name, paths.len());
        let panel = (|| {
            let (mut chart, mut panel) = map_chart(root, map, title)?;
            for (i, p) in paths.iter().enumerate() {
                let colour = Colour::from_plotters(&Palette99::pick(i).mix(0.9));
                add(
                    &mut chart,
                    &mut panel,
                    format!("demonstration {i}"),
                    Mark::Line { width_px: 2 },
                    colour,
                    thick_path(p),
                )?;
            }
            Ok(panel)
        })()
        .map_err(draw_err(path))?;
        Ok(vec![panel])
    })
}

/// Figs. 7–10: for the variable `name` (data columns: t, then its
/// components, named in `components`, which are the y axis labels), a row
/// per component: the data ("data") with the GMM's 2σ ellipses ("ellipse
/// {k}", one per component of `gmm`), and the data with the GMR ±2σ band
/// ("GMR ±2σ band", upper edge then lower edge) and mean ("GMR mean") on
/// 200 evenly spaced t over [0, max t]. The t axis spans the data and the
/// ellipses, the other the data, the ellipses and the band.
pub fn variable_figure(
    path: &Path,
    name: &str,
    components: &[&str],
    data: &DMatrix<f64>,
    gmm: &GaussianMixture,
) -> Result<Figure> {
    if data.ncols() != components.len() + 1 || gmm.n_features() != data.ncols() {
        return Err(ControlError::InvalidArgument {
            name: "data",
            reason: format!(
                "{} columns, {} component names and a {}-feature model: need t + one column per component",
                data.ncols(),
                components.len(),
                gmm.n_features()
            ),
        });
    }
    create_parent(path)?;
    let rows = components.len();
    let size_px = (1100, 340 * rows as u32);
    render_figure(path, size_px, None, |root| {
        let areas = root.split_evenly((rows, 2));
        let t_max = data.column(0).max();
        let ts = linspace(0.0, t_max, 200);
        let frame = Frame {
            caption: 15,
            x_labels: 30,
            y_labels: 50,
            fine_grid: true,
        };
        let grey = Colour::from_plotters(&RGBColor(90, 90, 90).mix(0.35));
        let mut panels = Vec::with_capacity(2 * rows);
        for (d, comp) in components.iter().enumerate() {
            let dim = d + 1;
            let col = data.column(dim);
            let band = gmr_band(gmm, dim, &ts)?;
            let ellipses = component_ellipses(gmm, dim)?;
            let mut lo = col.min();
            let mut hi = col.max();
            // The t axis spans the data and the whole ellipses (a component
            // near the start reaches below t = 0), so none is cut off.
            let (mut t_lo, mut t_hi) = (data.column(0).min().min(0.0), t_max);
            for e in &ellipses {
                for p in e {
                    lo = lo.min(p[1]);
                    hi = hi.max(p[1]);
                    t_lo = t_lo.min(p[0]);
                    t_hi = t_hi.max(p[0]);
                }
            }
            for b in &band {
                lo = lo.min(b.mean - 2.0 * b.sd);
                hi = hi.max(b.mean + 2.0 * b.sd);
            }
            let pad = 0.05 * (hi - lo).max(1e-6);
            let y_range = Interval::new(lo - pad, hi + pad);
            let x_range = Interval::new(t_lo, t_hi.max(t_lo + 1e-6));
            let points: Vec<(f64, f64)> = (0..data.nrows())
                .map(|i| (data[(i, 0)], data[(i, dim)]))
                .collect();
            for (j, area) in areas[2 * d..2 * d + 2].iter().enumerate() {
                let title = if j == 0 {
                    format!(
                        "{name}: GMM (K = {}), 2σ ellipses — {comp}",
                        gmm.n_components()
                    )
                } else {
                    format!("{name}: GMR mean ± 2σ — {comp}")
                };
                let mut panel = Panel::new(title, "t (s)", comp, x_range, y_range);
                (|| {
                    let mut chart = chart_on(area, &mut panel, &frame)?;
                    add(
                        &mut chart,
                        &mut panel,
                        "data",
                        Mark::Dots { radius_px: 1 },
                        grey,
                        points.clone(),
                    )?;
                    if j == 0 {
                        for (k, e) in ellipses.iter().enumerate() {
                            add(
                                &mut chart,
                                &mut panel,
                                format!("ellipse {k}"),
                                Mark::Line { width_px: 2 },
                                Colour::from_plotters(&Palette99::pick(k)),
                                e.iter().map(|p| (p[0], p[1])).collect(),
                            )?;
                        }
                    } else {
                        let mut poly: Vec<(f64, f64)> =
                            band.iter().map(|b| (b.t, b.mean + 2.0 * b.sd)).collect();
                        poly.extend(band.iter().rev().map(|b| (b.t, b.mean - 2.0 * b.sd)));
                        add(
                            &mut chart,
                            &mut panel,
                            "GMR ±2σ band",
                            Mark::Area,
                            Colour::from_plotters(&RGBColor(30, 120, 200).mix(0.3)),
                            poly,
                        )?;
                        add(
                            &mut chart,
                            &mut panel,
                            "GMR mean",
                            Mark::Line { width_px: 2 },
                            Colour::from_plotters(&RGBColor(20, 60, 160)),
                            band.iter().map(|b| (b.t, b.mean)).collect(),
                        )?;
                    }
                    Ok(())
                })()
                .map_err(draw_err(path))?;
                panels.push(panel);
            }
        }
        Ok(panels)
    })
}

/// Fig. 11: expected (the desired trajectory) and actual path of a
/// tracking run, on the map (series "expected (desired trajectory)" and
/// "actual", each a [`thick_path`]), titled `title` and the run's path RMSE
/// (say in `title` which run it is: the model's own or the replay check).
pub fn tracking_paths(path: &Path, map: &Map, title: &str, run: &TrackingRun) -> Result<Figure> {
    create_parent(path)?;
    let size_px = px(map, 120.0);
    render_figure(path, size_px, None, |root| {
        let title = format!("{title} — path RMSE {:.3} m", run.metrics.path_rmse_m);
        let panel = (|| {
            let (mut chart, mut panel) = map_chart(root, map, title)?;
            add_legend_line(
                &mut chart,
                &mut panel,
                "expected (desired trajectory)",
                3,
                Colour::from_plotters(&RGBColor(20, 60, 160)),
                thick_path(&run.expected),
            )?;
            add_legend_line(
                &mut chart,
                &mut panel,
                "actual",
                2,
                Colour::from_plotters(&RGBColor(230, 120, 20)),
                thick_path(&run.actual),
            )?;
            chart
                .configure_series_labels()
                .label_font((FAMILY, 13))
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()?;
            Ok(panel)
        })()
        .map_err(draw_err(path))?;
        Ok(vec![panel])
    })
}

/// Fig. 12: computed vs recorded u_x, u_y and ω after DTW, against the
/// alignment step: three panels (u_x with the recorded v, u_y with 0, ω
/// with the recorded ω), each with the series "computed (policy)" and
/// `recorded` (what the run's reference commands are, e.g. "recorded
/// (demonstration)") of [`velocity_series`].
pub fn velocities(path: &Path, title: &str, recorded: &str, run: &TrackingRun) -> Result<Figure> {
    create_parent(path)?;
    let series = velocity_series(run);
    let size_px = (900, 780);
    render_figure(path, size_px, None, |root| {
        let areas = root.split_evenly((3, 1));
        let names = [
            ("u_x vs recorded v (m/s)", "u_x, v (m/s)"),
            ("u_y (m/s)", "u_y (m/s)"),
            ("ω vs recorded ω (rad/s)", "ω (rad/s)"),
        ];
        let corr = [run.metrics.corr_v, None, run.metrics.corr_omega];
        let frame = Frame {
            caption: 15,
            x_labels: 28,
            y_labels: 50,
            fine_grid: true,
        };
        let mut panels = Vec::with_capacity(3);
        for ((area, s), ((name, y_label), c)) in
            areas.iter().zip(&series).zip(names.iter().zip(corr))
        {
            let (mut lo, mut hi) = (-0.1f64, 0.1f64);
            for p in s {
                lo = lo.min(p[0]).min(p[1]);
                hi = hi.max(p[0]).max(p[1]);
            }
            let pad = 0.05 * (hi - lo);
            let caption = match c {
                Some(c) => format!("{title}: {name}, correlation after DTW {c:.3}"),
                None => format!("{title}: {name}"),
            };
            let mut panel = Panel::new(
                caption,
                "DTW alignment step",
                y_label,
                Interval::new(0.0, (s.len().max(2) - 1) as f64),
                Interval::new(lo - pad, hi + pad),
            );
            (|| {
                let mut chart = chart_on(area, &mut panel, &frame)?;
                add_legend_line(
                    &mut chart,
                    &mut panel,
                    "computed (policy)",
                    2,
                    Colour::from_plotters(&RGBColor(20, 60, 160)),
                    s.iter()
                        .enumerate()
                        .map(|(i, p)| (i as f64, p[0]))
                        .collect(),
                )?;
                add_legend_line(
                    &mut chart,
                    &mut panel,
                    recorded,
                    2,
                    Colour::from_plotters(&RGBColor(230, 120, 20)),
                    s.iter()
                        .enumerate()
                        .map(|(i, p)| (i as f64, p[1]))
                        .collect(),
                )?;
                chart
                    .configure_series_labels()
                    .label_font((FAMILY, 12))
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .draw()
            })()
            .map_err(draw_err(path))?;
            panels.push(panel);
        }
        Ok(panels)
    })
}

/// The colour of a run by outcome: green reached, red collided, orange timed
/// out, grey refused.
pub fn outcome_colour(r: &RunResult) -> RGBColor {
    match crate::eval::report::outcome_name(r) {
        "reached" => RGBColor(40, 160, 60),
        "collided" => RGBColor(220, 30, 30),
        "timed_out" => RGBColor(240, 150, 0),
        _ => RGBColor(140, 140, 140),
    }
}

/// The evaluation overview: one panel per case (with runs), every run's
/// path on the case's first map, coloured by outcome; moved goals as dots,
/// moved obstacles as outlines. Per run `i` the series are "run {i} moved
/// obstacle {j}" (each obstacle that differs from the first run's), "run
/// {i} goal" (if moved), "run {i} path" and "run {i} start".
pub fn eval_overview(
    path: &Path,
    title: &str,
    cases: &[(String, Vec<RunResult>)],
) -> Result<Figure> {
    let Some(first) = cases.iter().find_map(|(_, r)| r.first()) else {
        return Err(ControlError::InvalidArgument {
            name: "cases",
            reason: "no run to draw".into(),
        });
    };
    create_parent(path)?;
    let map0 = &first.setup.map;
    let cols = cases.len().min(3);
    let rows = cases.len().div_ceil(cols);
    let (w, h) = px(map0, 75.0);
    let size_px = (w * cols as u32, h * rows as u32 + 40);
    render_figure(path, size_px, Some(title.to_string()), |root| {
        let root = root.titled(title, (FAMILY, 16)).map_err(draw_err(path))?;
        let areas = root.split_evenly((rows, cols));
        let mut panels = Vec::with_capacity(cases.len());
        for ((name, runs), area) in cases.iter().zip(areas.iter()) {
            let Some(r0) = runs.first() else { continue };
            let ok = runs.iter().filter(|r| r.metrics.success).count();
            let caption = format!("{name}: {ok}/{} succeeded", runs.len());
            let panel = (|| {
                let (mut chart, mut panel) = map_chart(area, &r0.setup.map, caption)?;
                for (i, r) in runs.iter().enumerate() {
                    let moved = r.setup.map.obstacles.iter().zip(&r0.setup.map.obstacles);
                    for (j, (o, base)) in moved.enumerate() {
                        if o != base {
                            let mut outline = map_outline(&o.shape);
                            outline.push(outline[0]);
                            add(
                                &mut chart,
                                &mut panel,
                                format!("run {i} moved obstacle {j}"),
                                Mark::Line { width_px: 1 },
                                Colour::from_plotters(&RGBColor(60, 60, 60).mix(0.4)),
                                outline,
                            )?;
                        }
                    }
                    if r.setup.map.goal != r0.setup.map.goal {
                        let g = r.setup.map.goal;
                        add(
                            &mut chart,
                            &mut panel,
                            format!("run {i} goal"),
                            Mark::Dots { radius_px: 3 },
                            Colour::from_plotters(&RGBColor(220, 40, 40).mix(0.6)),
                            vec![(g[0], g[1])],
                        )?;
                    }
                    let colour = outcome_colour(r);
                    add(
                        &mut chart,
                        &mut panel,
                        format!("run {i} path"),
                        Mark::Line { width_px: 1 },
                        Colour::from_plotters(&colour.mix(0.7)),
                        r.path.iter().map(|p| (p[0], p[1])).collect(),
                    )?;
                    let s = r.setup.start;
                    add(
                        &mut chart,
                        &mut panel,
                        format!("run {i} start"),
                        Mark::Dots { radius_px: 2 },
                        Colour::from_plotters(&colour),
                        vec![(s.x, s.y)],
                    )?;
                }
                Ok(panel)
            })()
            .map_err(draw_err(path))?;
            panels.push(panel);
        }
        Ok(panels)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`Panel::pixel`] is the chart's own world→pixel map.
    #[test]
    fn panel_pixels_are_the_charts() {
        register_font().unwrap();
        let mut buf = vec![0u8; 3 * 400 * 300];
        let root = BitMapBackend::with_buffer(&mut buf, (400, 300)).into_drawing_area();
        let areas = root.split_evenly((1, 2));
        let mut panel = Panel::new(
            "t".into(),
            "x (m)",
            "y (m)",
            Interval::new(-1.5, 7.5),
            Interval::new(0.25, 5.0),
        );
        let chart = chart_on(&areas[1], &mut panel, &MAP_FRAME).unwrap();
        for i in 0..=40 {
            for j in 0..=40 {
                let x = -1.5 + 9.0 * f64::from(i) / 40.0;
                let y = 0.25 + 4.75 * f64::from(j) / 40.0;
                assert_eq!(
                    panel.pixel(x, y),
                    chart.backend_coord(&(x, y)),
                    "({x}, {y})"
                );
            }
        }
        assert!(panel.x_px[0] > 200 && panel.x_px[1] < 400);
        assert!(panel.y_px[0] > panel.y_px[1]);
    }

    #[test]
    fn colours_blend_like_the_backend() {
        let c = Colour::from_plotters(&RGBColor(30, 120, 200).mix(0.3));
        for under in [[255u8; 3], [10, 130, 250]] {
            let mut buf = under.to_vec();
            let root = BitMapBackend::with_buffer(&mut buf, (1, 1)).into_drawing_area();
            root.draw_pixel((0, 0), &c.plotters()).unwrap();
            drop(root);
            assert_eq!(c.over(under), [buf[0], buf[1], buf[2]], "over {under:?}");
            assert_ne!(c.over(under), c.rgb);
        }
        assert_eq!(OBSTACLE.over_white(), OBSTACLE.rgb);
    }
}
