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

use std::path::Path;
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

type MapChart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn map_chart<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    map: &Map,
    title: &str,
) -> std::result::Result<MapChart<'a, 'b>, DErr>
where
    'b: 'a,
{
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FAMILY, 18))
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(36)
        .build_cartesian_2d(0.0..map.size[0], 0.0..map.size[1])?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style((FAMILY, 12))
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    draw_map(&mut chart, map)?;
    Ok(chart)
}

fn draw_map(chart: &mut MapChart<'_, '_>, map: &Map) -> std::result::Result<(), DErr> {
    for o in &map.obstacles {
        chart.draw_series(std::iter::once(Polygon::new(
            map_outline(&o.shape),
            RGBColor(120, 120, 120).filled(),
        )))?;
    }
    for m in &map.moving {
        // Segment by segment: plotters joins a thick polyline with mitres,
        // which shoot off to infinity where the shuttle track turns back.
        let n = m.path.len();
        for i in 0..n {
            let (a, b) = (m.path[i], m.path[(i + 1) % n]);
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(a[0], a[1]), (b[0], b[1])],
                RGBColor(150, 80, 200).stroke_width(2),
            )))?;
        }
        let at = m.path[0];
        let outline: Vec<(f64, f64)> = map_outline(&m.shape.translated(at[0], at[1]));
        chart.draw_series(std::iter::once(Polygon::new(
            outline,
            RGBColor(150, 80, 200).mix(0.5).filled(),
        )))?;
    }
    let r = map.start;
    chart.draw_series(std::iter::once(Rectangle::new(
        [(r.x[0], r.y[0]), (r.x[1], r.y[1])],
        RGBColor(30, 120, 200).stroke_width(1),
    )))?;
    chart.draw_series(std::iter::once(Circle::new(
        (map.goal[0], map.goal[1]),
        6,
        RGBColor(220, 40, 40).filled(),
    )))?;
    Ok(())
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

/// Fig. 6: the demonstrations' paths on the map.
pub fn demonstrations(path: &Path, map: &Map, paths: &[Vec<[f64; 2]>]) -> Result<()> {
    create_parent(path)?;
    let size = px(map, 120.0);
    let mut buf = vec![0; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err(path))?;
        let mut chart = map_chart(
            &root,
            map,
            &format!("{}: {} demonstrations", map.name, paths.len()),
        )
        .map_err(draw_err(path))?;
        for (i, p) in paths.iter().enumerate() {
            let colour = Palette99::pick(i).mix(0.9);
            chart
                .draw_series(LineSeries::new(thick_path(p), colour.stroke_width(2)))
                .map_err(draw_err(path))?;
        }
        root.present().map_err(draw_err(path))?;
    }
    write_png(path, size, &buf)
}

/// Figs. 7–10: for the variable `name` (data columns: t, then its
/// components, named in `components`), a row per component: the data with
/// the GMM's 2σ ellipses, and the data with the GMR mean and ±2σ band.
pub fn variable_figure(
    path: &Path,
    name: &str,
    components: &[&str],
    data: &DMatrix<f64>,
    gmm: &GaussianMixture,
) -> Result<()> {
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
    let size = (1100, 340 * rows as u32);
    let mut buf = vec![0; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err(path))?;
        let panels = root.split_evenly((rows, 2));
        let t_max = data.column(0).max();
        let ts = linspace(0.0, t_max, 200);
        for (d, comp) in components.iter().enumerate() {
            let dim = d + 1;
            let col = data.column(dim);
            let band = gmr_band(gmm, dim, &ts)?;
            let ellipses = component_ellipses(gmm, dim)?;
            let mut lo = col.min();
            let mut hi = col.max();
            for e in &ellipses {
                for p in e {
                    lo = lo.min(p[1]);
                    hi = hi.max(p[1]);
                }
            }
            for b in &band {
                lo = lo.min(b.mean - 2.0 * b.sd);
                hi = hi.max(b.mean + 2.0 * b.sd);
            }
            let pad = 0.05 * (hi - lo).max(1e-6);
            let (lo, hi) = (lo - pad, hi + pad);
            for (j, panel) in panels[2 * d..2 * d + 2].iter().enumerate() {
                let title = if j == 0 {
                    format!(
                        "{name}: GMM (K = {}), 2σ ellipses — {comp}",
                        gmm.n_components()
                    )
                } else {
                    format!("{name}: GMR mean ± 2σ — {comp}")
                };
                let mut chart = ChartBuilder::on(panel)
                    .caption(title, (FAMILY, 15))
                    .margin(8)
                    .x_label_area_size(30)
                    .y_label_area_size(50)
                    .build_cartesian_2d(0.0..t_max.max(1e-6), lo..hi)
                    .map_err(draw_err(path))?;
                chart
                    .configure_mesh()
                    .x_desc("t (s)")
                    .y_desc(*comp)
                    .label_style((FAMILY, 12))
                    .draw()
                    .map_err(draw_err(path))?;
                chart
                    .draw_series((0..data.nrows()).map(|i| {
                        Circle::new(
                            (data[(i, 0)], data[(i, dim)]),
                            1,
                            RGBColor(90, 90, 90).mix(0.35).filled(),
                        )
                    }))
                    .map_err(draw_err(path))?;
                if j == 0 {
                    for (k, e) in ellipses.iter().enumerate() {
                        chart
                            .draw_series(LineSeries::new(
                                e.iter().map(|p| (p[0], p[1])),
                                Palette99::pick(k).stroke_width(2),
                            ))
                            .map_err(draw_err(path))?;
                    }
                } else {
                    let mut poly: Vec<(f64, f64)> =
                        band.iter().map(|b| (b.t, b.mean + 2.0 * b.sd)).collect();
                    poly.extend(band.iter().rev().map(|b| (b.t, b.mean - 2.0 * b.sd)));
                    chart
                        .draw_series(std::iter::once(Polygon::new(
                            poly,
                            RGBColor(30, 120, 200).mix(0.3).filled(),
                        )))
                        .map_err(draw_err(path))?;
                    chart
                        .draw_series(LineSeries::new(
                            band.iter().map(|b| (b.t, b.mean)),
                            RGBColor(20, 60, 160).stroke_width(2),
                        ))
                        .map_err(draw_err(path))?;
                }
            }
        }
        root.present().map_err(draw_err(path))?;
    }
    write_png(path, size, &buf)
}

/// Fig. 11: expected (the desired trajectory) and actual path of the tracking experiment.
pub fn tracking_paths(path: &Path, map: &Map, run: &TrackingRun) -> Result<()> {
    create_parent(path)?;
    let size = px(map, 120.0);
    let mut buf = vec![0; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err(path))?;
        let title = format!(
            "{}: tracking {} — path RMSE {:.3} m",
            map.name, run.metrics.demo, run.metrics.path_rmse_m
        );
        let mut chart = map_chart(&root, map, &title).map_err(draw_err(path))?;
        let exp = RGBColor(20, 60, 160);
        let act = RGBColor(230, 120, 20);
        chart
            .draw_series(LineSeries::new(
                thick_path(&run.expected),
                exp.stroke_width(3),
            ))
            .map_err(draw_err(path))?
            .label("expected (desired trajectory)")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], exp.stroke_width(3)));
        chart
            .draw_series(LineSeries::new(
                thick_path(&run.actual),
                act.stroke_width(2),
            ))
            .map_err(draw_err(path))?
            .label("actual")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], act.stroke_width(2)));
        chart
            .configure_series_labels()
            .label_font((FAMILY, 13))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(draw_err(path))?;
        root.present().map_err(draw_err(path))?;
    }
    write_png(path, size, &buf)
}

/// Fig. 12: computed vs recorded u_x, u_y and ω after DTW, against the
/// alignment step.
pub fn velocities(path: &Path, title: &str, run: &TrackingRun) -> Result<()> {
    create_parent(path)?;
    let series = velocity_series(run);
    let size = (900, 780);
    let mut buf = vec![0; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err(path))?;
        let panels = root.split_evenly((3, 1));
        let names = [
            "u_x vs recorded v (m/s)",
            "u_y (m/s)",
            "ω vs recorded ω (rad/s)",
        ];
        let corr = [run.metrics.corr_v, None, run.metrics.corr_omega];
        for ((panel, s), (name, c)) in panels.iter().zip(&series).zip(names.iter().zip(corr)) {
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
            let mut chart = ChartBuilder::on(panel)
                .caption(caption, (FAMILY, 15))
                .margin(8)
                .x_label_area_size(28)
                .y_label_area_size(50)
                .build_cartesian_2d(0.0..(s.len().max(2) - 1) as f64, (lo - pad)..(hi + pad))
                .map_err(draw_err(path))?;
            chart
                .configure_mesh()
                .x_desc("DTW alignment step")
                .label_style((FAMILY, 12))
                .draw()
                .map_err(draw_err(path))?;
            let comp = RGBColor(20, 60, 160);
            let rec = RGBColor(230, 120, 20);
            chart
                .draw_series(LineSeries::new(
                    s.iter().enumerate().map(|(i, p)| (i as f64, p[0])),
                    comp.stroke_width(2),
                ))
                .map_err(draw_err(path))?
                .label("computed (policy)")
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], comp.stroke_width(2))
                });
            chart
                .draw_series(LineSeries::new(
                    s.iter().enumerate().map(|(i, p)| (i as f64, p[1])),
                    rec.stroke_width(2),
                ))
                .map_err(draw_err(path))?
                .label("recorded (demonstration)")
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], rec.stroke_width(2))
                });
            chart
                .configure_series_labels()
                .label_font((FAMILY, 12))
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(draw_err(path))?;
        }
        root.present().map_err(draw_err(path))?;
    }
    write_png(path, size, &buf)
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

/// The evaluation overview: one panel per case, every run's path on the
/// case's first map, coloured by outcome; moved goals as dots, moved
/// obstacles as outlines.
pub fn eval_overview(path: &Path, title: &str, cases: &[(String, Vec<RunResult>)]) -> Result<()> {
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
    let size = (w * cols as u32, h * rows as u32 + 40);
    let mut buf = vec![0; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err(path))?;
        let root = root.titled(title, (FAMILY, 16)).map_err(draw_err(path))?;
        let panels = root.split_evenly((rows, cols));
        for ((name, runs), panel) in cases.iter().zip(panels.iter()) {
            let Some(r0) = runs.first() else { continue };
            let ok = runs.iter().filter(|r| r.success).count();
            let caption = format!("{name}: {ok}/{} succeeded", runs.len());
            let mut chart = map_chart(panel, &r0.setup.map, &caption).map_err(draw_err(path))?;
            for r in runs {
                for (o, base) in r.setup.map.obstacles.iter().zip(&r0.setup.map.obstacles) {
                    if o != base {
                        let mut outline = map_outline(&o.shape);
                        outline.push(outline[0]);
                        chart
                            .draw_series(LineSeries::new(outline, RGBColor(60, 60, 60).mix(0.4)))
                            .map_err(draw_err(path))?;
                    }
                }
                if r.setup.map.goal != r0.setup.map.goal {
                    let g = r.setup.map.goal;
                    chart
                        .draw_series(std::iter::once(Circle::new(
                            (g[0], g[1]),
                            3,
                            RGBColor(220, 40, 40).mix(0.6).filled(),
                        )))
                        .map_err(draw_err(path))?;
                }
                let colour = outcome_colour(r);
                chart
                    .draw_series(LineSeries::new(
                        r.path.iter().map(|p| (p[0], p[1])),
                        colour.mix(0.7).stroke_width(1),
                    ))
                    .map_err(draw_err(path))?;
                let s = r.setup.start;
                chart
                    .draw_series(std::iter::once(Circle::new((s.x, s.y), 2, colour.filled())))
                    .map_err(draw_err(path))?;
            }
        }
        root.present().map_err(draw_err(path))?;
    }
    write_png(path, size, &buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_figure_that_cannot_be_written_is_a_file_error_naming_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let map = Map::builtin("task1").unwrap();
        let paths = vec![vec![[1.0, 1.0], [2.0, 2.0]]];
        // A folder where the PNG should go: the final rename fails, as a
        // full disk or a read-only folder would make the write fail.
        let blocked = dir.path().join("fig.png");
        std::fs::create_dir(&blocked).unwrap();
        match demonstrations(&blocked, &map, &paths) {
            Err(ControlError::File(FileError::Io { path, action, .. })) => {
                assert_eq!(path, blocked);
                assert_eq!(action, "write");
            }
            other => panic!("expected a file error, got {other:?}"),
        }
        // The same figure to a free path is a PNG.
        let ok = dir.path().join("ok.png");
        demonstrations(&ok, &map, &paths).unwrap();
        assert!(
            std::fs::read(&ok)
                .unwrap()
                .starts_with(b"\x89PNG\r\n\x1a\n")
        );
        // Nothing but the two targets is left behind.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }
}
