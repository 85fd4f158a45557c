//! Pictures of a spatial arm's calibration (plotters SVG, and a self-contained HTML
//! report): the observed points of a plan in three orthographic views (top x–y, front
//! x–z, side y–z) with the region the device sees; the residual of each pose; and the
//! identified parameters with their 95 % intervals.

use plotters::prelude::*;

use crate::model::calibration_model::CalibrationModel;
use crate::model::plan::Plan;
use crate::model::spatial::arm::{Box3, SpatialArm};
use crate::render::plot::{PlotError, PALETTE};

fn perr<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Backend(e.to_string())
}

/// The observed points (every marker, or the tip) of each pose of the nominal arm.
fn points(arm: &SpatialArm, plan: &Plan) -> Vec<[f64; 3]> {
    let d = arm.obs_dim();
    let zero = vec![0.0; arm.param_count()];
    let mut f = vec![0.0; d];
    let mut out = vec![];
    for q in plan.poses() {
        arm.predict(q, &zero, &mut f);
        let per = if d == 6 { 1 } else { d / 3 };
        for k in 0..per {
            out.push([f[3 * k], f[3 * k + 1], f[3 * k + 2]]);
        }
    }
    out
}

/// A square range around the points, the origin (the base) and the region.
fn range(points: &[[f64; 3]], region: Option<&Box3>) -> (f64, f64) {
    let mut lo: f64 = 0.0;
    let mut hi: f64 = 0.0;
    for p in points {
        for v in p {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
    }
    if let Some(b) = region {
        for r in [b.x, b.y, b.z] {
            lo = lo.min(r[0]);
            hi = hi.max(r[1]);
        }
    }
    let pad = 0.05 * (hi - lo).max(1.0);
    (lo - pad, hi + pad)
}

/// The plan's observed points in three orthographic views (module docs).
pub fn spatial_plan_svg(arm: &SpatialArm, plan: &Plan, title: &str) -> Result<String, PlotError> {
    let pts = points(arm, plan);
    let (lo, hi) = range(&pts, arm.region.as_ref());
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (1260, 470)).into_drawing_area();
        root.fill(&WHITE).map_err(perr)?;
        let (head, body) = root.split_vertically(36);
        head.titled(title, ("sans-serif", 18)).map_err(perr)?;
        let views: [(&str, &str, usize, usize); 3] = [("top", "x", 0, 1), ("front", "x", 0, 2), ("side", "y", 1, 2)];
        let axis = ["x", "y", "z"];
        for (area, (name, _, a, b)) in body.split_evenly((1, 3)).iter().zip(views) {
            let mut chart = ChartBuilder::on(area)
                .caption(format!("{name} view ({}–{})", axis[a], axis[b]), ("sans-serif", 15))
                .margin(10)
                .x_label_area_size(38)
                .y_label_area_size(56)
                .build_cartesian_2d(lo..hi, lo..hi)
                .map_err(perr)?;
            chart
                .configure_mesh()
                .x_desc(format!("{} (length unit)", axis[a]))
                .y_desc(format!("{} (length unit)", axis[b]))
                .light_line_style(WHITE)
                .draw()
                .map_err(perr)?;
            if let Some(r) = &arm.region {
                let rr = [r.x, r.y, r.z];
                let (u, v) = (rr[a], rr[b]);
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(u[0], v[0]), (u[1], v[0]), (u[1], v[1]), (u[0], v[1]), (u[0], v[0])],
                        PALETTE[2].stroke_width(2),
                    )))
                    .map_err(perr)?;
            }
            chart
                .draw_series(pts.iter().map(|p| Circle::new((p[a], p[b]), 3, PALETTE[0].filled())))
                .map_err(perr)?;
            chart
                .draw_series(std::iter::once(TriangleMarker::new((0.0, 0.0), 7, PALETTE[7].filled())))
                .map_err(perr)?;
        }
        root.present().map_err(perr)?;
    }
    Ok(buf)
}

/// The residual of each pose (position, length unit) as bars.
pub fn pose_residuals_svg(residuals: &[f64], sigma_hat: Option<f64>) -> Result<String, PlotError> {
    let mut buf = String::new();
    let top = residuals.iter().copied().fold(0.0, f64::max).max(1e-12) * 1.1;
    {
        let root = SVGBackend::with_string(&mut buf, (900, 320)).into_drawing_area();
        root.fill(&WHITE).map_err(perr)?;
        let mut chart = ChartBuilder::on(&root)
            .caption("Position residual per pose after calibration", ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(38)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..residuals.len() as f64 + 1.0, 0.0..top)
            .map_err(perr)?;
        chart
            .configure_mesh()
            .x_desc("pose")
            .y_desc("|residual| (length unit)")
            .light_line_style(WHITE)
            .draw()
            .map_err(perr)?;
        chart
            .draw_series(residuals.iter().enumerate().map(|(i, &r)| {
                let x = i as f64 + 1.0;
                Rectangle::new([(x - 0.35, 0.0), (x + 0.35, r)], PALETTE[0].filled())
            }))
            .map_err(perr)?;
        if let Some(s) = sigma_hat {
            // The RMS length of a 3-vector of N(0, σ̂²) coordinates.
            let level = s * 3f64.sqrt();
            chart
                .draw_series(LineSeries::new(
                    vec![(0.0, level), (residuals.len() as f64 + 1.0, level)],
                    PALETTE[1].stroke_width(2),
                ))
                .map_err(perr)?
                .label("σ̂·√3 (RMS length of a residual)")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], PALETTE[1]));
            chart
                .configure_series_labels()
                .border_style(BLACK)
                .background_style(WHITE.mix(0.9))
                .draw()
                .map_err(perr)?;
        }
        root.present().map_err(perr)?;
    }
    Ok(buf)
}
