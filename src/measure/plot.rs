//! `--plot DIR`: error against epsilon (log-log, one curve per estimator) and error against
//! cost, each as SVG (real text) and PNG (the same chart, text from [`pixel_font`]).
//!
//! [`pixel_font`]: super::pixel_font

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{BackendColor, BackendCoord, BackendTextStyle, DrawingErrorKind};

use super::estimators::{EpsilonChoice, FORMS};
use super::pixel_font;
use super::report::{short, Report};
use super::table::best_of;
use crate::analysis::Estimator;

const SIZE: (u32, u32) = (900, 600);

fn color(e: Estimator) -> RGBColor {
    match e {
        Estimator::Forward => RGBColor(31, 119, 180),
        Estimator::ReverseForward => RGBColor(148, 103, 189),
        Estimator::Central => RGBColor(44, 160, 44),
        Estimator::Tetrahedron => RGBColor(214, 39, 40),
        Estimator::TetrahedronLoop => RGBColor(255, 127, 14),
        _ => RGBColor(23, 190, 207),
    }
}

/// A bitmap backend whose text comes from the built-in pixel font.
struct PixelText<'a>(BitMapBackend<'a>);

type BitmapError = <BitMapBackend<'static> as DrawingBackend>::ErrorType;

impl DrawingBackend for PixelText<'_> {
    type ErrorType = BitmapError;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<BitmapError>> {
        self.0.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<BitmapError>> {
        self.0.present()
    }

    fn draw_pixel(
        &mut self,
        p: BackendCoord,
        c: BackendColor,
    ) -> Result<(), DrawingErrorKind<BitmapError>> {
        self.0.draw_pixel(p, c)
    }

    fn draw_line<S: plotters_backend::BackendStyle>(
        &mut self,
        a: BackendCoord,
        b: BackendCoord,
        s: &S,
    ) -> Result<(), DrawingErrorKind<BitmapError>> {
        self.0.draw_line(a, b, s)
    }

    fn draw_rect<S: plotters_backend::BackendStyle>(
        &mut self,
        a: BackendCoord,
        b: BackendCoord,
        s: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<BitmapError>> {
        self.0.draw_rect(a, b, s, fill)
    }

    fn draw_path<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        s: &S,
    ) -> Result<(), DrawingErrorKind<BitmapError>> {
        self.0.draw_path(path, s)
    }

    fn draw_circle<S: plotters_backend::BackendStyle>(
        &mut self,
        c: BackendCoord,
        r: u32,
        s: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<BitmapError>> {
        self.0.draw_circle(c, r, s, fill)
    }

    fn fill_polygon<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        v: I,
        s: &S,
    ) -> Result<(), DrawingErrorKind<BitmapError>> {
        self.0.fill_polygon(v, s)
    }

    fn estimate_text_size<T: BackendTextStyle>(
        &self,
        text: &str,
        style: &T,
    ) -> Result<(u32, u32), DrawingErrorKind<BitmapError>> {
        let (w, h) = pixel_font::text_size(text, pixel_font::scale_for(style.size()));
        Ok((w as u32, h as u32))
    }

    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<BitmapError>> {
        let scale = pixel_font::scale_for(style.size());
        let (w, h) = pixel_font::text_size(text, scale);
        let anchor = style.anchor();
        let dx = match anchor.h_pos {
            HPos::Left => 0,
            HPos::Right => -w,
            HPos::Center => -w / 2,
        };
        let dy = match anchor.v_pos {
            VPos::Top => 0,
            VPos::Center => -h / 2,
            VPos::Bottom => -h,
        };
        let trans = style.transform();
        let color = style.color();
        let (sw, sh) = self.get_size();
        let mut result = Ok(());
        pixel_font::rasterize(text, scale, |x, y| {
            let (x, y) = trans.transform(x + dx, y + dy);
            let (x, y) = (pos.0 + x, pos.1 + y);
            if result.is_ok() && x >= 0 && y >= 0 && (x as u32) < sw && (y as u32) < sh {
                result = self.0.draw_pixel((x, y), color);
            }
        });
        result
    }
}

fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// The log-log chart of p99 error against fixed epsilon, with the mean dashed.
fn error_vs_epsilon<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    r: &Report,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let fixed: Vec<_> = r
        .estimators
        .iter()
        .filter_map(|e| match e.epsilon.0 {
            EpsilonChoice::Fixed(h) if e.nan == 0 => Some((e, h)),
            _ => None,
        })
        .collect();
    let xs = fixed.iter().map(|(_, h)| *h);
    let (x0, x1) = xs.fold((f64::INFINITY, 0.0f64), |(a, b), h| (a.min(h), b.max(h)));
    let ys = fixed
        .iter()
        .flat_map(|(e, _)| [e.error_deg.mean, e.error_deg.p99])
        .flatten()
        .filter(|y| *y > 0.0);
    let (y0, y1) = ys.fold((f64::INFINITY, 0.0f64), |(a, b), y| (a.min(y), b.max(y)));
    let (x0, x1) = if x0.is_finite() {
        (x0 / 1.5, x1 * 1.5)
    } else {
        (1e-7, 0.1)
    };
    let (y0, y1) = if y0.is_finite() {
        (
            (y0.min(r.max_error_deg) / 2.0).max(1e-9),
            (y1.max(r.max_error_deg) * 2.0).min(360.0),
        )
    } else {
        (1e-5, 180.0)
    };
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("Angular error vs epsilon: {}", r.scene),
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("epsilon (offset distance)")
        .y_desc("angular error, degrees (p99 solid, mean dashed)")
        .x_label_formatter(&|x| short(*x))
        .y_label_formatter(&|y| short(*y))
        .draw()
        .map_err(err)?;
    // Variants that compute the same values as a base form (reverse forward, the loop, the
    // edge form) go first and wider, so the base form's line stays visible on top.
    let order = [
        Estimator::ReverseForward,
        Estimator::TetrahedronLoop,
        Estimator::CentralEdge,
        Estimator::Forward,
        Estimator::Tetrahedron,
        Estimator::Central,
    ];
    for (k, form) in order.into_iter().enumerate() {
        let c = color(form);
        let width = if k < 3 { 5 } else { 2 };
        let mut p99: Vec<(f64, f64)> = Vec::new();
        let mut mean: Vec<(f64, f64)> = Vec::new();
        for (e, h) in fixed.iter().filter(|(e, _)| e.estimator == form) {
            if let Some(y) = e.error_deg.p99.filter(|y| *y > 0.0) {
                p99.push((*h, y));
            }
            if let Some(y) = e.error_deg.mean.filter(|y| *y > 0.0) {
                mean.push((*h, y));
            }
        }
        p99.sort_by(|a, b| a.0.total_cmp(&b.0));
        mean.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart
            .draw_series(LineSeries::new(p99.clone(), c.stroke_width(width)))
            .map_err(err)?
            .label(form.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(width))
            });
        chart
            .draw_series(p99.iter().map(|&pt| Circle::new(pt, 3, c.filled())))
            .map_err(err)?;
        chart
            .draw_series(DashedLineSeries::new(mean, 6, 4, c.stroke_width(1)))
            .map_err(err)?;
    }
    let bound = r.max_error_deg;
    chart
        .draw_series(LineSeries::new(
            vec![(x0, bound), (x1, bound)],
            BLACK.mix(0.6),
        ))
        .map_err(err)?
        .label(format!("--max-error {}", short(bound)))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.6)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperMiddle)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)
}

/// Each estimator's best p99 error against its steady frame time (or `map()` calls when
/// costs were not measured).
fn error_vs_cost<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    r: &Report,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let timed = r.estimators.iter().any(|e| e.frame_ms.is_some());
    let pts: Vec<(Estimator, f64, f64, String)> = FORMS
        .iter()
        .filter_map(|&f| best_of(&r.estimators, f))
        // Where costs were measured, a form left out of them (`not_costed`) has no place on a
        // time axis.
        .filter(|e| !timed || e.frame_ms.is_some())
        .filter_map(|e| {
            let x = e.frame_ms.unwrap_or(e.samples as f64);
            e.error_deg
                .p99
                .filter(|y| *y > 0.0)
                .map(|y| (e.estimator, x, y, e.epsilon.label()))
        })
        .collect();
    let (x0, x1) = pts.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
        (a.min(p.1), b.max(p.1))
    });
    let (y0, y1) = pts.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
        (a.min(p.2), b.max(p.2))
    });
    let (x0, x1) = if x0.is_finite() {
        (x0 * 0.8, x1 * 1.25)
    } else {
        (0.0, 1.0)
    };
    let (y0, y1) = if y0.is_finite() {
        ((y0 / 3.0).max(1e-9), y1 * 3.0)
    } else {
        (1e-5, 1.0)
    };
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("Best error vs cost: {}", r.scene),
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(if timed {
            "steady dispatch time, ms (one normal per pixel, 512x512)"
        } else {
            "map() calls per normal"
        })
        .y_desc("p99 angular error at the best epsilon, degrees")
        .x_label_formatter(&|x| short(*x))
        .y_label_formatter(&|y| short(*y))
        .draw()
        .map_err(err)?;
    for (k, (form, x, y, eps)) in pts.into_iter().enumerate() {
        let c = color(form);
        // Forms with the same math land on the same spot: stagger their labels.
        let label_y = -36 + 14 * k as i32;
        let marker = EmptyElement::at((x, y))
            + Circle::new((0, 0), 6, c.filled())
            + Text::new(
                format!("{} ({})", form.as_str(), eps),
                (10, label_y),
                ("sans-serif", 14).into_font().color(&BLACK),
            );
        chart.draw_series(std::iter::once(marker)).map_err(err)?;
    }
    root.present().map_err(err)
}

#[derive(Clone, Copy)]
enum Chart {
    ErrorVsEpsilon,
    ErrorVsCost,
}

fn draw<DB: DrawingBackend>(
    chart: Chart,
    root: &DrawingArea<DB, Shift>,
    r: &Report,
) -> Result<(), String> {
    match chart {
        Chart::ErrorVsEpsilon => error_vs_epsilon(root, r),
        Chart::ErrorVsCost => error_vs_cost(root, r),
    }
}

/// Writes `error_vs_epsilon` and `error_vs_cost` as `.svg` and `.png` into `dir` (created if
/// missing); returns the files written.
pub fn write_plots(r: &Report, dir: &Path) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let charts = [
        ("error_vs_epsilon", Chart::ErrorVsEpsilon),
        ("error_vs_cost", Chart::ErrorVsCost),
    ];
    let mut written = Vec::new();
    for (name, chart) in charts {
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
            draw(chart, &root, r)?;
        }
        let path = dir.join(format!("{name}.svg"));
        std::fs::write(&path, svg).map_err(|e| format!("{}: {e}", path.display()))?;
        written.push(path);

        let mut rgb = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
        {
            let root = PixelText(BitMapBackend::with_buffer(&mut rgb, SIZE)).into_drawing_area();
            draw(chart, &root, r)?;
        }
        let rgba: Vec<u8> = rgb
            .chunks_exact(3)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect();
        let path = dir.join(format!("{name}.png"));
        crate::image::RgbaImage::new(SIZE.0, SIZE.1, rgba)
            .and_then(|img| img.write_png(&path))
            .map_err(|e| format!("{}: {e}", path.display()))?;
        written.push(path);
    }
    Ok(written)
}
