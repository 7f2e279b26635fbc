//! Pictures, drawn with plotters into PNG (no system font or library: the
//! font is DejaVu Sans, embedded).

use crate::error::{MailleError, Result};
use glam::DVec3;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// Registers the embedded DejaVu Sans as plotters' `sans-serif` (once per
/// process), so figures need no system font.
pub fn register_font() {
    static FONT: Once = Once::new();
    FONT.call_once(|| {
        // The embedded font always parses; if it did not, plotting would
        // fail with an error naming the file, not here.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

/// A plotting failure `e` while writing `path`, as the I/O error naming the
/// file.
pub fn plot_error(path: &Path, e: impl std::fmt::Display) -> MailleError {
    MailleError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
    }
}

/// A power of ten `v` as an axis label, `1e-3`.
pub fn decade(v: f64) -> String {
    format!("1e{}", v.log10().round() as i32)
}

/// The colour of a value `s` in [0, 1] on the temperature scale (an
/// inferno-like map: black, purple, red, orange, pale yellow).
pub fn heat_colour(s: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 6] = [
        (0.0, [0.0, 0.0, 4.0]),
        (0.2, [66.0, 10.0, 104.0]),
        (0.4, [147.0, 38.0, 103.0]),
        (0.6, [221.0, 81.0, 58.0]),
        (0.8, [252.0, 165.0, 10.0]),
        (1.0, [252.0, 255.0, 164.0]),
    ];
    let s = if s.is_nan() { 0.0 } else { s.clamp(0.0, 1.0) };
    let k = STOPS
        .iter()
        .position(|(t, _)| *t >= s)
        .unwrap_or(STOPS.len() - 1)
        .max(1);
    let ((t0, c0), (t1, c1)) = (STOPS[k - 1], STOPS[k]);
    let f = (s - t0) / (t1 - t0);
    let mix = |i: usize| (c0[i] + f * (c1[i] - c0[i])).round() as u8;
    RGBColor(mix(0), mix(1), mix(2))
}

/// A line of a history plot: a label and `(time s, value)` points.
pub type Curve<'a> = (&'a str, Vec<(f64, f64)>);

fn line_colour(k: usize) -> RGBColor {
    [
        RGBColor(0, 90, 181),
        RGBColor(220, 50, 32),
        RGBColor(0, 150, 80),
        RGBColor(120, 60, 160),
        RGBColor(200, 140, 0),
        RGBColor(0, 170, 200),
        RGBColor(230, 100, 170),
        RGBColor(110, 110, 110),
        RGBColor(150, 90, 30),
        RGBColor(140, 180, 0),
        RGBColor(40, 40, 120),
        RGBColor(250, 160, 120),
    ][k % 12]
}

/// Draws curves against time (µs) on one axis: `y_desc` names the value.
/// Curves whose label starts with `~` are dashed (their label without it).
///
/// # Errors
/// [`MailleError::Io`] if the picture cannot be drawn or written.
pub fn history_png(
    path: &Path,
    title: &str,
    y_desc: &str,
    curves: &[Curve<'_>],
    size: (u32, u32),
) -> Result<()> {
    register_font();
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let (mut t1, mut y0, mut y1) = (0.0_f64, f64::INFINITY, f64::NEG_INFINITY);
    for (_, pts) in curves {
        for &(t, y) in pts {
            t1 = t1.max(t * 1e6);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if !(y0.is_finite() && y1.is_finite()) {
        (y0, y1) = (0.0, 1.0);
    } else if y1 <= y0 {
        (y0, y1) = (y0 - 1.0, y0 + 1.0);
    }
    let pad = 0.05 * (y1 - y0);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t1.max(1e-9), (y0 - pad)..(y1 + pad))
        .map_err(|e| plot_error(path, e))?;
    chart
        .configure_mesh()
        .x_desc("time, µs")
        .y_desc(y_desc)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| plot_error(path, e))?;
    // A solid curve takes the next colour; a dashed one after it shares it.
    let mut colour_index: usize = 0;
    for (label, pts) in curves {
        let dashed = label.starts_with('~');
        let colour = line_colour(if dashed {
            colour_index.saturating_sub(1)
        } else {
            colour_index
        });
        if !dashed {
            colour_index += 1;
        }
        let pts: Vec<(f64, f64)> = pts.iter().map(|&(t, y)| (t * 1e6, y)).collect();
        let name = label.trim_start_matches('~').to_string();
        if dashed {
            let mut segments = Vec::new();
            for (k, w) in pts.windows(2).enumerate() {
                if k % 2 == 0 {
                    segments.push(PathElement::new(vec![w[0], w[1]], colour.stroke_width(2)));
                }
            }
            chart
                .draw_series(segments)
                .map_err(|e| plot_error(path, e))?
                .label(name)
                .legend(move |(x, y)| {
                    PathElement::new(
                        vec![(x, y), (x + 8, y), (x + 14, y), (x + 22, y)],
                        colour.stroke_width(1),
                    )
                });
        } else {
            chart
                .draw_series(LineSeries::new(pts, colour.stroke_width(2)))
                .map_err(|e| plot_error(path, e))?
                .label(name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 22, y)], colour.stroke_width(2))
                });
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| plot_error(path, e))?;
    root.present().map_err(|e| plot_error(path, e))?;
    Ok(())
}

/// Draws `curves` (a label and its `(x, y)` points each, joined in order
/// of `x`, every point marked) against linear axes into a `size` PNG: a
/// sweep's output against its first axis.
///
/// # Errors
/// [`MailleError::Io`] if the picture cannot be drawn or written.
pub fn xy_png(
    path: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    curves: &[(String, Vec<(f64, f64)>)],
    size: (u32, u32),
) -> Result<()> {
    xy_panels_png(
        path,
        x_desc,
        y_desc,
        &[(title.to_string(), curves.to_vec())],
        None,
        size,
    )
}

/// A panel: its title and its curves, each a label and its `(x, y)` points.
pub type Panel = (String, Vec<(String, Vec<(f64, f64)>)>);

/// [`xy_png`] with several panels side by side, each a title and its
/// curves, on the same axis descriptions and the same `y` range; the curves
/// labelled `reference` (if given) are drawn black and thicker.
///
/// # Errors
/// [`MailleError::Io`] if the picture cannot be drawn or written.
pub fn xy_panels_png(
    path: &Path,
    x_desc: &str,
    y_desc: &str,
    panels: &[Panel],
    reference: Option<&str>,
    size: (u32, u32),
) -> Result<()> {
    register_font();
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let range = |values: &mut dyn Iterator<Item = f64>| {
        let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
        if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
            (lo.min(0.0), lo.max(0.0) + 1.0)
        } else {
            (lo, hi)
        }
    };
    let (y0, y1) = range(
        &mut panels
            .iter()
            .flat_map(|(_, c)| c.iter())
            .flat_map(|(_, p)| p.iter().map(|q| q.1)),
    );
    // Each curve's colour and width: the reference's black, the others'
    // from the palette in order (the same in every panel).
    let styles = |curves: &[(String, Vec<(f64, f64)>)]| -> Vec<(RGBColor, u32)> {
        let mut k = 0;
        curves
            .iter()
            .map(|(label, _)| {
                if Some(label.as_str()) == reference {
                    (BLACK, 4)
                } else {
                    k += 1;
                    (line_colour(k - 1), 2)
                }
            })
            .collect()
    };
    // Several panels share one legend, beside them (their curves' labels
    // are the first panel's).
    let shared = panels.len() > 1;
    let (charts, legend) = if shared {
        let (c, l) = root.split_horizontally(size.0.saturating_sub(290));
        (c, Some(l))
    } else {
        (root.clone(), None)
    };
    let areas = charts.split_evenly((1, panels.len().max(1)));
    for ((title, curves), area) in panels.iter().zip(&areas) {
        let (x0, x1) = range(&mut curves.iter().flat_map(|(_, p)| p.iter().map(|q| q.0)));
        let (px, py) = (0.05 * (x1 - x0), 0.05 * (y1 - y0));
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 22))
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(70)
            .build_cartesian_2d((x0 - px)..(x1 + px), (y0 - py)..(y1 + py))
            .map_err(|e| plot_error(path, e))?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|e| plot_error(path, e))?;
        for ((label, pts), (colour, width)) in curves.iter().zip(styles(curves)) {
            let mut pts = pts.clone();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart
                .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(width)))
                .map_err(|e| plot_error(path, e))?
                .label(label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 22, y)], colour.stroke_width(width))
                });
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                .map_err(|e| plot_error(path, e))?;
        }
        if !shared {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.9))
                .border_style(BLACK)
                .label_font(("sans-serif", 14))
                .position(SeriesLabelPosition::UpperLeft)
                .draw()
                .map_err(|e| plot_error(path, e))?;
        }
    }
    if let (Some(area), Some((_, curves))) = (legend, panels.first()) {
        for (row, ((label, _), (colour, width))) in curves.iter().zip(styles(curves)).enumerate() {
            let y = 60 + 24 * row as i32;
            area.draw(&PathElement::new(
                vec![(10, y), (40, y)],
                colour.stroke_width(width),
            ))
            .map_err(|e| plot_error(path, e))?;
            area.draw(&Text::new(
                label.clone(),
                (48, y - 8),
                ("sans-serif", 15).into_font(),
            ))
            .map_err(|e| plot_error(path, e))?;
        }
    }
    root.present().map_err(|e| plot_error(path, e))?;
    Ok(())
}

/// How a temperature map looks at the sheet.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapView {
    /// From above, on the reference grid: one cell a node, ruptured links
    /// drawn as cracks between their two cells.
    Top,
    /// An oblique 3-D view of the deformed sheet, links coloured by
    /// temperature, ruptured links left out.
    Oblique,
}

/// What a temperature map drew: its scale, and where the hottest node is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapInfo {
    /// Bottom of the colour scale, K.
    pub min_k: f64,
    /// Top of the colour scale, K.
    pub max_k: f64,
    /// Pixel (column, row) of the hottest node's cell centre (top view).
    pub hottest_pixel: (i32, i32),
}

/// Draws the temperature map of `snapshot` (positions, temperatures, intact
/// links at one instant) of the sheet `network`, with a colour scale in
/// kelvin, into a `size` PNG.
///
/// # Errors
/// [`MailleError::Io`] if the picture cannot be drawn or written.
pub fn temperature_map_png(
    path: &Path,
    title: &str,
    network: &crate::network::Network,
    snapshot: &crate::simulation::SheetSnapshot,
    view: MapView,
    size: (u32, u32),
) -> Result<MapInfo> {
    register_font();
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let (plot, legend) = root.split_horizontally(size.0 - 110);
    let t = &snapshot.temperatures;
    let (min_k, mut max_k) = t
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if max_k.partial_cmp(&min_k) != Some(std::cmp::Ordering::Greater) {
        max_k = min_k + 1.0;
    }
    let scale = |v: f64| (v - min_k) / (max_k - min_k);
    let hottest = (0..t.len())
        .max_by(|&a, &b| t[a].total_cmp(&t[b]))
        .unwrap_or(0);
    let reference = network.nodes().reference_positions();
    let ends = network.links().ends();
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for p in reference {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let mut info = MapInfo {
        min_k,
        max_k,
        hottest_pixel: (0, 0),
    };
    let caption = format!("{title}, t = {:.2} µs", snapshot.time * 1e6);
    match view {
        MapView::Top => {
            // cell size: the smallest distance between linked nodes
            let h = ends
                .iter()
                .map(|&[a, b]| reference[a as usize].distance(reference[b as usize]))
                .fold(f64::INFINITY, f64::min)
                .max(1e-12);
            let (x0, x1) = (lo.x - 0.5 * h, hi.x + 0.5 * h);
            let (y0, y1) = (lo.y - 0.5 * h, hi.y + 0.5 * h);
            let mut chart = ChartBuilder::on(&plot)
                .caption(caption, ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(56)
                .build_cartesian_2d(x0 * 1e3..x1 * 1e3, y0 * 1e3..y1 * 1e3)
                .map_err(|e| plot_error(path, e))?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("x, mm")
                .y_desc("y, mm")
                .label_style(("sans-serif", 14))
                .draw()
                .map_err(|e| plot_error(path, e))?;
            let half = 0.5 * h * 1e3;
            chart
                .draw_series(reference.iter().enumerate().map(|(i, p)| {
                    let (x, y) = (p.x * 1e3, p.y * 1e3);
                    Rectangle::new(
                        [(x - half, y - half), (x + half, y + half)],
                        heat_colour(scale(t[i])).filled(),
                    )
                }))
                .map_err(|e| plot_error(path, e))?;
            // Cracks: a short dark stroke across each ruptured link, between
            // its two cells.
            let cracks: Vec<PathElement<(f64, f64)>> = ends
                .iter()
                .zip(&snapshot.intact)
                .filter(|(_, ok)| !**ok)
                .map(|(&[a, b], _)| {
                    let (pa, pb) = (reference[a as usize] * 1e3, reference[b as usize] * 1e3);
                    let m = 0.5 * (pa + pb);
                    let d = (pb - pa).normalize_or_zero();
                    let n = DVec3::new(-d.y, d.x, 0.0) * half;
                    PathElement::new(
                        vec![(m.x - n.x, m.y - n.y), (m.x + n.x, m.y + n.y)],
                        RGBColor(0, 200, 255).stroke_width(2),
                    )
                })
                .collect();
            chart.draw_series(cracks).map_err(|e| plot_error(path, e))?;
            let p = reference[hottest];
            info.hottest_pixel = chart.backend_coord(&(p.x * 1e3, p.y * 1e3));
        }
        MapView::Oblique => {
            let x = &snapshot.positions;
            let (mut plo, mut phi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            for p in x {
                plo = plo.min(*p);
                phi = phi.max(*p);
            }
            let span = (phi - plo).max_element().max(1e-9) * 1e3;
            let c = 0.5 * (plo + phi) * 1e3;
            let r = 0.5 * span;
            let mut chart = ChartBuilder::on(&plot)
                .caption(caption, ("sans-serif", 20))
                .margin(12)
                .build_cartesian_3d(c.x - r..c.x + r, c.z - r..c.z + r, c.y - r..c.y + r)
                .map_err(|e| plot_error(path, e))?;
            chart.with_projection(|mut p| {
                p.pitch = 0.45;
                p.yaw = 0.6;
                p.scale = 0.9;
                p.into_matrix()
            });
            chart
                .configure_axes()
                .label_style(("sans-serif", 12))
                .draw()
                .map_err(|e| plot_error(path, e))?;
            chart
                .draw_series(
                    ends.iter()
                        .zip(&snapshot.intact)
                        .filter(|(_, ok)| **ok)
                        .map(|(&[a, b], _)| {
                            let (pa, pb) = (x[a as usize] * 1e3, x[b as usize] * 1e3);
                            let v = 0.5 * (t[a as usize] + t[b as usize]);
                            PathElement::new(
                                vec![(pa.x, pa.z, pa.y), (pb.x, pb.z, pb.y)],
                                heat_colour(scale(v)).stroke_width(1),
                            )
                        }),
                )
                .map_err(|e| plot_error(path, e))?;
        }
    }
    colour_bar(&legend, min_k, max_k).map_err(|e| plot_error(path, e))?;
    root.present().map_err(|e| plot_error(path, e))?;
    Ok(info)
}

/// The temperature map from above of each sheet of a run of several
/// (`nodes_per_sheet`: each sheet's node count, in order, as the summary's
/// `sheets` gives them; they are consecutive in `network`), each on its own
/// colour scale, written as `map_top_sheet{k}.png` (`k` from 1) in `dir`.
/// Returns each file written with its map's scale.
///
/// # Errors
/// [`MailleError::InvalidParameter`] naming `sheets` if the counts do not
/// add up to the network's nodes; [`MailleError::Io`] if a picture cannot
/// be drawn or written.
pub fn sheet_maps_png(
    dir: &Path,
    title: &str,
    network: &crate::network::Network,
    snapshot: &crate::simulation::SheetSnapshot,
    nodes_per_sheet: &[usize],
) -> Result<Vec<(std::path::PathBuf, MapInfo)>> {
    let total: usize = nodes_per_sheet.iter().sum();
    if total != network.nodes().len() || snapshot.temperatures.len() != total {
        return Err(MailleError::InvalidParameter {
            name: "sheets".into(),
            value: format!(
                "{total} nodes over {} sheets, the network's {} and the snapshot's {}",
                nodes_per_sheet.len(),
                network.nodes().len(),
                snapshot.temperatures.len()
            ),
            allowed: "each sheet's node count, adding up to the network's",
        });
    }
    let mut written = Vec::new();
    let mut first = 0;
    for (k, &count) in nodes_per_sheet.iter().enumerate() {
        let nodes = first..first + count;
        first += count;
        let (part, part_snapshot) = sheet_part(network, snapshot, nodes)?;
        let path = dir.join(format!("map_top_sheet{}.png", k + 1));
        let info = temperature_map_png(
            &path,
            &format!("{title}, sheet {}", k + 1),
            &part,
            &part_snapshot,
            MapView::Top,
            (760, 640),
        )?;
        written.push((path, info));
    }
    Ok(written)
}

/// The nodes `nodes` of `network` and the links between them (in order),
/// at their reference positions, and `snapshot`'s part of them.
fn sheet_part(
    network: &crate::network::Network,
    snapshot: &crate::simulation::SheetSnapshot,
    nodes: std::ops::Range<usize>,
) -> Result<(crate::network::Network, crate::simulation::SheetSnapshot)> {
    let n = network.nodes();
    let mut part_nodes = crate::network::Nodes::default();
    for i in nodes.clone() {
        part_nodes.push(
            n.reference_positions()[i],
            n.masses()[i],
            n.temperatures()[i],
        );
    }
    let mut part_links = crate::network::Links::default();
    let mut intact = Vec::new();
    let offset = nodes.start as u32;
    let inside = |k: u32| nodes.contains(&(k as usize));
    for (l, &[a, b]) in network.links().ends().iter().enumerate() {
        if inside(a) && inside(b) {
            part_links.push(a - offset, b - offset, network.links().areas()[l]);
            intact.push(snapshot.intact[l]);
        }
    }
    let part = crate::network::Network::new(part_nodes, part_links)?;
    let part_snapshot = crate::simulation::SheetSnapshot {
        time: snapshot.time,
        positions: snapshot.positions[nodes.clone()].to_vec(),
        temperatures: snapshot.temperatures[nodes].to_vec(),
        intact,
    };
    Ok((part, part_snapshot))
}

/// The colour scale: a bar with ticks in kelvin.
fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    min_k: f64,
    max_k: f64,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (w, h) = area.dim_in_pixel();
    let (top, bottom) = (50i32, h as i32 - 60);
    let (left, right) = (10i32, 34i32.min(w as i32));
    for y in top..=bottom {
        let s = (bottom - y) as f64 / (bottom - top) as f64;
        area.draw(&PathElement::new(
            vec![(left, y), (right, y)],
            heat_colour(s),
        ))?;
    }
    area.draw(&Rectangle::new([(left, top), (right, bottom)], BLACK))?;
    area.draw(&Text::new("K", (left, top - 24), ("sans-serif", 15)))?;
    for k in 0..=5 {
        let s = k as f64 / 5.0;
        let y = bottom - ((bottom - top) as f64 * s).round() as i32;
        area.draw(&PathElement::new(vec![(right, y), (right + 5, y)], BLACK))?;
        area.draw(&Text::new(
            format!("{:.1}", min_k + s * (max_k - min_k)),
            (right + 8, y - 7),
            ("sans-serif", 13),
        ))?;
    }
    Ok(())
}
