//! The work–precision figure of the accuracy study: velocity-history
//! error against wall time, log–log, one line per integrator family, one
//! panel per problem (drawn with the pictures' helpers in
//! [`maille::output::plot`]).

use super::accuracy::{AccuracyReport, Family, Problem};
use maille::error::Result;
use maille::output::plot::{decade, plot_error, register_font};
use plotters::prelude::*;
use std::path::Path;

/// The colour of each integrator family in every plot.
fn family_colour(f: Family) -> RGBColor {
    match f {
        Family::CentralDifference => RGBColor(0, 90, 181),
        Family::ImplicitFixed => RGBColor(220, 50, 32),
        Family::ImplicitAdaptive => RGBColor(0, 150, 80),
    }
}

/// Writes the work–precision plot: velocity-history error against wall
/// time, log–log, one line per integrator family, one panel per problem.
///
/// # Errors
/// [`MailleError::Io`] if the picture cannot be drawn or written.
pub fn work_precision_png(report: &AccuracyReport, path: &Path) -> Result<()> {
    register_font();
    let problems: Vec<Problem> = {
        let mut p: Vec<Problem> = report.rows.iter().map(|r| r.problem).collect();
        p.dedup();
        p
    };
    let width = 640 * problems.len() as u32;
    let root = BitMapBackend::new(path, (width, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let panels = root.split_evenly((1, problems.len()));
    for (panel, &problem) in panels.iter().zip(&problems) {
        let rows: Vec<_> = report
            .rows
            .iter()
            .filter(|r| r.problem == problem)
            .collect();
        let (mut t0, mut t1, mut e0, mut e1) = (f64::INFINITY, 0.0_f64, f64::INFINITY, 0.0_f64);
        for r in &rows {
            t0 = t0.min(r.wall_time_s);
            t1 = t1.max(r.wall_time_s);
            if r.velocity_l2_error > 0.0 {
                e0 = e0.min(r.velocity_l2_error);
                e1 = e1.max(r.velocity_l2_error);
            }
        }
        let (t0, t1) = (
            10f64.powf(t0.log10().floor()),
            10f64.powf(t1.log10().ceil()),
        );
        let (e0, e1) = (
            10f64.powf(e0.log10().floor()),
            10f64.powf(e1.log10().ceil()),
        );
        let mut chart = ChartBuilder::on(panel)
            .caption(
                format!("work–precision: {}", problem.label()),
                ("sans-serif", 22),
            )
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d((t0..t1).log_scale(), (e0..e1).log_scale())
            .map_err(|e| plot_error(path, e))?;
        chart
            .configure_mesh()
            .x_desc("wall time, s")
            .y_desc("relative L2 error of the velocity history")
            .x_label_formatter(&|v| decade(*v))
            .y_label_formatter(&|v| decade(*v))
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|e| plot_error(path, e))?;
        for family in [
            Family::CentralDifference,
            Family::ImplicitFixed,
            Family::ImplicitAdaptive,
        ] {
            // In sweep order: coarse to fine step, loose to tight tolerance.
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.integrator == family && r.velocity_l2_error > 0.0)
                .map(|r| (r.wall_time_s, r.velocity_l2_error))
                .collect();
            let colour = family_colour(family);
            chart
                .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2)))
                .map_err(|e| plot_error(path, e))?
                .label(family.label())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(2))
                });
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour.filled())))
                .map_err(|e| plot_error(path, e))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| plot_error(path, e))?;
    }
    root.present().map_err(|e| plot_error(path, e))?;
    Ok(())
}
