//! SVG plots (plotters): the paper's Figures 1 and 2. Colours are the Okabe–Ito
//! palette, safe for colour-blind readers; every axis is labelled with its unit.

use plotters::prelude::*;

use crate::study::{Fig1, Fig2};

/// Okabe–Ito colours: blue, vermillion, bluish green, orange, reddish purple, sky blue,
/// yellow, black.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(230, 159, 0),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(240, 228, 66),
    RGBColor(0, 0, 0),
];

/// Why a picture could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The drawing backend (plotters) failed; its message is all it reports.
    #[error("drawing the plot failed: {0}")]
    Backend(String),
    /// The picture shows a predicted accuracy, and the plan does not identify every
    /// parameter, so there is none.
    #[error("the plan is not identifiable: no accuracy to map")]
    NotIdentifiable,
}

fn perr<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Backend(e.to_string())
}

/// Figure 1: histograms of det(C′), det(S′) and det(D′) over random plans, with the
/// optimal plan's value marked.
pub fn fig1_svg(f: &Fig1) -> Result<String, PlotError> {
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (1200, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(perr)?;
        let (title, body) = root.split_vertically(40);
        title
            .titled(
                &format!(
                    "Figure 1: 4-link arm, {} random plans of {} points vs the optimal plan",
                    f.plans, f.points
                ),
                ("sans-serif", 20),
            )
            .map_err(perr)?;
        let panels = body.split_evenly((1, 3));
        let labels = ["det(C′)", "det(S′)", "det(D′)"];
        for (k, (area, s)) in panels.iter().zip(&f.series).enumerate() {
            let h = &s.histogram;
            let x0 = h.edges[0];
            // det(S′) lives near 0: show its own range rather than [0, 1].
            let x1 = if s.name == "det_s" {
                let last_bin = h.counts.iter().rposition(|&c| c > 0).map_or(h.counts.len(), |i| i + 1);
                h.edges[last_bin.min(h.counts.len())].max(1e-3)
            } else {
                *h.edges.last().unwrap_or(&1.0)
            };
            let ymax = h.counts.iter().copied().max().unwrap_or(1) as f64 * 1.1;
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!(
                        "{}: median {:.3}, optimum {:.0}",
                        labels[k], s.summary.median, s.optimal
                    ),
                    ("sans-serif", 16),
                )
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(55)
                .build_cartesian_2d(x0..x1, 0f64..ymax)
                .map_err(perr)?;
            chart
                .configure_mesh()
                .x_desc(format!("{} (dimensionless)", labels[k]))
                .y_desc("number of plans")
                .y_label_formatter(&|v| format!("{v:.0}"))
                .light_line_style(WHITE)
                .draw()
                .map_err(perr)?;
            let col = PALETTE[k];
            chart
                .draw_series(h.counts.iter().enumerate().map(|(i, &c)| {
                    Rectangle::new([(h.edges[i], 0.0), (h.edges[i + 1], c as f64)], col.mix(0.7).filled())
                }))
                .map_err(perr)?
                .label("random plans")
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], col.mix(0.7).filled()));
            let opt = s.optimal;
            chart
                .draw_series(LineSeries::new(
                    vec![(opt, 0.0), (opt, ymax)],
                    PALETTE[7].stroke_width(3),
                ))
                .map_err(perr)?
                .label(format!("optimal plan ({opt:.0})"))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], PALETTE[7].stroke_width(3)));
            chart
                .configure_series_labels()
                .border_style(BLACK)
                .background_style(WHITE.mix(0.9))
                .position(SeriesLabelPosition::UpperMiddle)
                .draw()
                .map_err(perr)?;
        }
        root.present().map_err(perr)?;
    }
    Ok(buf)
}

/// Figure 2: identification accuracy of the 4-link arm against m — the optimal plan's
/// analytic curve ("1"), its Monte Carlo values ("x"), and the mean over random plans
/// ("2", "o"); lengths on the left, link orientations on the right, log scales.
pub fn fig2_svg(f: &Fig2) -> Result<String, PlotError> {
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (1200, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(perr)?;
        let (title, body) = root.split_vertically(40);
        title
            .titled(
                "Figure 2: identification accuracy of the 4-link arm against the number of poses (σ = 0.1 mm)",
                ("sans-serif", 20),
            )
            .map_err(perr)?;
        let (left, right) = body.split_horizontally(600);
        let m0 = f.points.first().map_or(4, |p| p.m) as f64;
        let m1 = f.points.last().map_or(100, |p| p.m) as f64;
        // Left: σ(Δl_1) (all links alike under optimal plans).
        let ys: Vec<f64> = f
            .points
            .iter()
            .flat_map(|p| {
                [
                    p.optimal_analytic.dl_std[0],
                    p.random_mean.dl_std[0],
                    p.optimal_simulated.dl_std[0],
                ]
            })
            .filter(|v| v.is_finite() && *v > 0.0)
            .collect();
        let (ylo, yhi) = bounds(&ys);
        let mut chart = log_panel(&left, "link lengths: σ(Δl₁)", "σ(Δl₁) (mm)", (m0, m1), (ylo, yhi))?;
        let a: Vec<(f64, f64)> = f
            .points
            .iter()
            .map(|p| (p.m as f64, p.optimal_analytic.dl_std[0]))
            .collect();
        let r: Vec<(f64, f64)> = f.points.iter().map(|p| (p.m as f64, p.random_mean.dl_std[0])).collect();
        let s: Vec<(f64, f64)> = f
            .points
            .iter()
            .map(|p| (p.m as f64, p.optimal_simulated.dl_std[0]))
            .collect();
        series(&mut chart, &a, &r, &s, PALETTE[0], PALETTE[1])?;
        // Right: σ(Δθ_k) for each link.
        let ys: Vec<f64> = f
            .points
            .iter()
            .flat_map(|p| {
                p.optimal_analytic
                    .dtheta_std
                    .iter()
                    .chain(&p.random_mean.dtheta_std)
                    .copied()
                    .collect::<Vec<_>>()
            })
            .filter(|v| v.is_finite() && *v > 0.0)
            .collect();
        let (ylo, yhi) = bounds(&ys);
        let mut chart = log_panel(
            &right,
            "link orientations: σ(Δθ_k), k = 1…4",
            "σ(Δθ_k) (degrees)",
            (m0, m1),
            (ylo, yhi),
        )?;
        let nlinks = f.points.first().map_or(0, |p| p.optimal_analytic.dtheta_std.len());
        for k in 0..nlinks {
            let col = PALETTE[[0, 2, 3, 4][k % 4]];
            let a: Vec<(f64, f64)> = f
                .points
                .iter()
                .map(|p| (p.m as f64, p.optimal_analytic.dtheta_std[k]))
                .collect();
            let s: Vec<(f64, f64)> = f
                .points
                .iter()
                .map(|p| (p.m as f64, p.optimal_simulated.dtheta_std[k]))
                .collect();
            let r: Vec<(f64, f64)> = f
                .points
                .iter()
                .map(|p| (p.m as f64, p.random_mean.dtheta_std[k]))
                .collect();
            chart
                .draw_series(LineSeries::new(a, col.stroke_width(2)))
                .map_err(perr)?
                .label(format!("link {}: optimal, analytic (1)", k + 1))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(2)));
            chart
                .draw_series(s.iter().step_by(4).map(|&p| Cross::new(p, 4, col.stroke_width(1))))
                .map_err(perr)?;
            chart
                .draw_series(LineSeries::new(
                    r,
                    ShapeStyle {
                        color: col.mix(0.8),
                        filled: false,
                        stroke_width: 1,
                    },
                ))
                .map_err(perr)?;
        }
        let grey = PALETTE[7];
        chart
            .draw_series(Vec::<Cross<(f64, f64), i32>>::new())
            .map_err(perr)?
            .label("x: optimal plan, Monte Carlo")
            .legend(move |(x, y)| Cross::new((x + 9, y), 4, grey.stroke_width(1)));
        chart
            .draw_series(LineSeries::new(Vec::<(f64, f64)>::new(), grey.stroke_width(1)))
            .map_err(perr)?
            .label("thin line (2): random plans, mean")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], grey.stroke_width(1)));
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.9))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(perr)?;
        root.present().map_err(perr)?;
    }
    Ok(buf)
}

/// One panel of Figure 2: m on a linear axis, a standard deviation on a log axis.
fn log_panel<'a, 'b: 'a>(
    area: &'a DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    caption: &str,
    y_desc: &str,
    (m0, m1): (f64, f64),
    (ylo, yhi): (f64, f64),
) -> Result<LogChart<'a, 'b>, PlotError> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 16))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(m0..m1, (ylo..yhi).log_scale())
        .map_err(perr)?;
    chart
        .configure_mesh()
        .x_desc("number of poses m")
        .y_desc(y_desc)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.3}"))
        .light_line_style(WHITE)
        .draw()
        .map_err(perr)?;
    Ok(chart)
}

type LogChart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::combinators::LogCoord<f64>>,
>;

fn series<'a, 'b: 'a>(
    chart: &mut LogChart<'a, 'b>,
    analytic: &[(f64, f64)],
    random: &[(f64, f64)],
    simulated: &[(f64, f64)],
    c_opt: RGBColor,
    c_rand: RGBColor,
) -> Result<(), PlotError> {
    chart
        .draw_series(LineSeries::new(analytic.to_vec(), c_opt.stroke_width(2)))
        .map_err(perr)?
        .label("1: optimal plan, analytic σ/√m")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c_opt.stroke_width(2)));
    chart
        .draw_series(
            simulated
                .iter()
                .step_by(2)
                .map(|&p| Cross::new(p, 5, c_opt.stroke_width(2))),
        )
        .map_err(perr)?
        .label("x: optimal plan, Monte Carlo")
        .legend(move |(x, y)| Cross::new((x + 9, y), 5, c_opt.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(random.to_vec(), c_rand.stroke_width(2)))
        .map_err(perr)?
        .label("2: random plans, mean")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c_rand.stroke_width(2)));
    chart
        .draw_series(
            random
                .iter()
                .step_by(6)
                .map(|&p| Circle::new(p, 4, c_rand.stroke_width(2))),
        )
        .map_err(perr)?
        .label("o: random plans")
        .legend(move |(x, y)| Circle::new((x + 9, y), 4, c_rand.stroke_width(2)));
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.9))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(perr)?;
    Ok(())
}

fn bounds(v: &[f64]) -> (f64, f64) {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(0.0, f64::max);
    if !(lo.is_finite() && hi > 0.0) {
        return (1e-3, 1.0);
    }
    (lo * 0.8, hi * 1.25)
}

// ---------------------------------------------------------------------------------
// Drawings of the arm: plans, accuracy maps, calibration results.
// ---------------------------------------------------------------------------------

use crate::model::planar::arm::PlanarArm;

use crate::model::plan::Plan;
use crate::model::planar::geometric_errors::GeometricErrors;
use crate::model::planar::kinematics::link_points;

/// The closed outline of a `[region]` box.
fn region_outline(reg: &crate::model::planar::arm::Region) -> Vec<(f64, f64)> {
    vec![
        (reg.x[0], reg.y[0]),
        (reg.x[1], reg.y[0]),
        (reg.x[1], reg.y[1]),
        (reg.x[0], reg.y[1]),
        (reg.x[0], reg.y[0]),
    ]
}

/// The reachable annulus of the nominal arm: without joint limits
/// r_max = Σ l_k, r_min = max(0, 2·max l_k − Σ l_k); with limits on joints 2..n, the
/// extreme radii over 20000 configurations sampled within them (q_1 only rotates).
pub fn reachable_annulus(arm: &PlanarArm) -> (f64, f64) {
    let r = crate::model::planar::reach::radii(arm, None);
    (r.inner, r.outer)
}

/// At most this many postures are drawn in a plan picture; larger plans are decimated
/// (every k-th pose) and the picture says so.
pub const MAX_DRAWN_POSTURES: usize = 200;
/// At most this many end-effector points are drawn (decimated likewise).
pub const MAX_DRAWN_POINTS: usize = 4000;
/// Poses are numbered in a plan picture up to this many.
pub const MAX_NUMBERED: usize = 200;

/// The indices 0..m thinned to at most `max`, evenly (every ⌈m/max⌉-th).
fn decimate(m: usize, max: usize) -> Vec<usize> {
    let step = m.div_ceil(max.max(1)).max(1);
    (0..m).step_by(step).collect()
}

fn circle_points(r: f64, c: (f64, f64)) -> Vec<(f64, f64)> {
    (0..=180)
        .map(|i| {
            let t = 2.0 * std::f64::consts::PI * i as f64 / 180.0;
            (c.0 + r * t.cos(), c.1 + r * t.sin())
        })
        .collect()
}

fn workspace_box(arm: &PlanarArm) -> (f64, f64, f64, f64) {
    let r = arm.reach() * 1.08;
    let (mut x0, mut x1, mut y0, mut y1) = (-r, r, -r, r);
    if let Some(reg) = arm.region() {
        x0 = x0.min(reg.x[0]);
        x1 = x1.max(reg.x[1]);
        y0 = y0.min(reg.y[0]);
        y1 = y1.max(reg.y[1]);
    }
    // Square, so that the arm is not distorted.
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let h = 0.5 * (x1 - x0).max(y1 - y0);
    (cx - h, cx + h, cy - h, cy + h)
}

/// A drawing of a plan: the arm in every pose, overlaid, each in its own colour and
/// numbered at its end-effector; the base; the reachable annulus; the `[region]` box;
/// the end-effector points. Lines thin out and labels shrink as m grows, so that 100
/// poses stay legible.
pub fn plan_svg(arm: &PlanarArm, plan: &Plan, title: &str) -> Result<String, PlotError> {
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (900, 960)).into_drawing_area();
        root.fill(&WHITE).map_err(perr)?;
        let (x0, x1, y0, y1) = workspace_box(arm);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(16)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(perr)?;
        chart
            .configure_mesh()
            .x_desc("x (length unit of the robot file)")
            .y_desc("y (length unit)")
            .light_line_style(WHITE)
            .draw()
            .map_err(perr)?;
        let (rmin, rmax) = reachable_annulus(arm);
        let grey = RGBColor(200, 200, 200);
        chart
            .draw_series(std::iter::once(Polygon::new(
                circle_points(rmax, (0.0, 0.0)),
                RGBColor(240, 240, 240).filled(),
            )))
            .map_err(perr)?
            .label(format!(
                "reachable annulus within the joint limits ({rmin:.0} ≤ r ≤ {rmax:.0})"
            ))
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], RGBColor(225, 225, 225).filled()));
        if rmin > 0.0 {
            chart
                .draw_series(std::iter::once(Polygon::new(
                    circle_points(rmin, (0.0, 0.0)),
                    WHITE.filled(),
                )))
                .map_err(perr)?;
        }
        chart
            .draw_series(LineSeries::new(circle_points(rmax, (0.0, 0.0)), grey.stroke_width(1)))
            .map_err(perr)?;
        if let Some(reg) = arm.region() {
            let pts = region_outline(reg);
            chart
                .draw_series(DashedLineSeries::new(pts, 10, 6, PALETTE[7].stroke_width(2)))
                .map_err(perr)?
                .label("measuring device's field of view [region]")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], PALETTE[7].stroke_width(2)));
        }
        let m = plan.m();
        let width = if m <= 12 {
            3
        } else if m <= 40 {
            2
        } else {
            1
        };
        let alpha = if m <= 12 {
            0.9
        } else if m <= 40 {
            0.7
        } else {
            0.45
        };
        let font = if m <= 20 {
            14
        } else if m <= 60 {
            11
        } else {
            9
        };
        let colours = [
            PALETTE[0],
            PALETTE[1],
            PALETTE[2],
            PALETTE[3],
            PALETTE[4],
            PALETTE[5],
            RGBColor(120, 120, 120),
        ];
        let drawn = decimate(m, MAX_DRAWN_POSTURES);
        let poses: Vec<&[f64]> = plan.poses().collect();
        for &i in &drawn {
            let q = poses[i];
            let c = colours[i % colours.len()];
            let pts: Vec<(f64, f64)> = link_points(arm, q, None).iter().map(|p| (p[0], p[1])).collect();
            chart
                .draw_series(LineSeries::new(pts.clone(), c.mix(alpha).stroke_width(width)))
                .map_err(perr)?;
            chart
                .draw_series(
                    pts[1..pts.len() - 1]
                        .iter()
                        .map(|&p| Circle::new(p, width + 1, c.mix(alpha).filled())),
                )
                .map_err(perr)?;
        }
        let tips: Vec<(f64, f64)> = plan
            .poses()
            .map(|q| {
                let p = link_points(arm, q, None);
                let t = p[p.len() - 1];
                (t[0], t[1])
            })
            .collect();
        let shown = decimate(m, MAX_DRAWN_POINTS);
        let what = if m > MAX_DRAWN_POSTURES {
            format!(
                "end-effector at {} of the {m} poses; postures drawn for {} (every {}th)",
                shown.len(),
                drawn.len(),
                m.div_ceil(MAX_DRAWN_POSTURES)
            )
        } else if m <= MAX_NUMBERED {
            format!("end-effector at the {m} poses (numbered)")
        } else {
            format!("end-effector at the {m} poses")
        };
        chart
            .draw_series(
                shown
                    .iter()
                    .map(|&i| Circle::new(tips[i], if m <= 40 { 4 } else { 3 }, PALETTE[7].filled())),
            )
            .map_err(perr)?
            .label(what)
            .legend(|(x, y)| Circle::new((x + 7, y), 4, PALETTE[7].filled()));
        let span = x1 - x0;
        if m <= MAX_NUMBERED {
            // Poses that share an end point share one label ("2, 6"), so that numbers
            // do not overprint each other.
            let key = |p: (f64, f64)| {
                (
                    (p.0 / (1e-6 * span)).round() as i64,
                    (p.1 / (1e-6 * span)).round() as i64,
                )
            };
            let mut groups: std::collections::BTreeMap<(i64, i64), Vec<usize>> = std::collections::BTreeMap::new();
            for (i, &t) in tips.iter().enumerate() {
                groups.entry(key(t)).or_default().push(i);
            }
            let mut labelled: Vec<(Vec<usize>, (f64, f64))> =
                groups.into_values().map(|v| (v.clone(), tips[v[0]])).collect();
            labelled.sort_by_key(|(v, _)| v[0]);
            for (group, (x, y)) in labelled {
                let r = (x * x + y * y).sqrt().max(1e-9);
                let off = 0.018 * span;
                let pos = (x + off * x / r, y + off * y / r);
                let text: Vec<String> = group.iter().map(|i| (i + 1).to_string()).collect();
                chart
                    .draw_series(std::iter::once(Text::new(
                        text.join(", "),
                        pos,
                        ("sans-serif", font).into_font(),
                    )))
                    .map_err(perr)?;
            }
        }
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(-0.008 * span, -0.008 * span), (0.008 * span, 0.008 * span)],
                PALETTE[7].filled(),
            )))
            .map_err(perr)?
            .label("base (joint 1)")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], PALETTE[7].filled()));
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.92))
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(perr)?;
        root.present().map_err(perr)?;
    }
    Ok(buf)
}

/// A heat map over the reachable workspace of the predicted end-effector position error
/// after calibrating with `plan`, √(tr(J_x·cov·J_xᵀ)) = σ·√(2·e_x·G⁻¹·e_xᴴ), on a grid of
/// cells; each cell shows the worst value over the sampled joint configurations whose
/// end-effector falls in it (the arm is redundant for n ≥ 3). The plan's end-effector
/// points are marked. `samples` configurations are drawn uniformly within the joint
/// limits.
pub fn accuracy_map_svg(
    arm: &PlanarArm,
    plan: &Plan,
    sigma: f64,
    samples: usize,
    seed: u64,
) -> Result<String, PlotError> {
    use num_complex::Complex64;
    use rand::SeedableRng;

    use crate::information::{design_row, Information};

    let info = Information::new(arm, plan);
    let h = info.inverse().ok_or(PlotError::NotIdentifiable)?;
    let (x0, x1, y0, y1) = workspace_box(arm);
    let cells = 90usize;
    let mut worst = vec![f64::NAN; cells * cells];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let pc = arm.complex_params();
    let mut row = vec![Complex64::new(0.0, 0.0); pc];
    let mut q = vec![0.0; arm.n()];
    for _ in 0..samples {
        for (a, l) in q.iter_mut().zip(arm.limits()) {
            *a = crate::model::planar::feasible::sample_range(&mut rng, l);
        }
        let p = crate::model::planar::kinematics::position(arm, &q, None);
        let ix = ((p[0] - x0) / (x1 - x0) * cells as f64).floor();
        let iy = ((p[1] - y0) / (y1 - y0) * cells as f64).floor();
        if ix < 0.0 || iy < 0.0 || ix >= cells as f64 || iy >= cells as f64 {
            continue;
        }
        design_row(arm, &q, &mut row);
        let v = sigma
            * (2.0 * crate::information::planar::criteria::quad(&h, &row))
                .max(0.0)
                .sqrt();
        let k = iy as usize * cells + ix as usize;
        if worst[k].is_nan() || v > worst[k] {
            worst[k] = v;
        }
    }
    let vals: Vec<f64> = worst.iter().copied().filter(|v| v.is_finite()).collect();
    let vmin = vals.iter().copied().fold(f64::INFINITY, f64::min);
    let vmax = vals.iter().copied().fold(0.0, f64::max);
    let (vmin, vmax) = if vmax > vmin {
        (vmin, vmax)
    } else {
        (vmin * 0.9, vmin * 1.1 + 1e-12)
    };
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (1000, 900)).into_drawing_area();
        root.fill(&WHITE).map_err(perr)?;
        let (main, bar) = root.split_horizontally(860);
        let mut chart = ChartBuilder::on(&main)
            .caption("Predicted end-effector error after calibration", ("sans-serif", 20))
            .margin(16)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(perr)?;
        chart
            .configure_mesh()
            .x_desc("x (length unit)")
            .y_desc("y (length unit)")
            .light_line_style(WHITE)
            .draw()
            .map_err(perr)?;
        let (dx, dy) = ((x1 - x0) / cells as f64, (y1 - y0) / cells as f64);
        chart
            .draw_series(worst.iter().enumerate().filter(|(_, v)| v.is_finite()).map(|(k, &v)| {
                let (ix, iy) = ((k % cells) as f64, (k / cells) as f64);
                let c = ViridisRGB::get_color((v - vmin) / (vmax - vmin));
                Rectangle::new(
                    [
                        (x0 + ix * dx, y0 + iy * dy),
                        (x0 + (ix + 1.0) * dx, y0 + (iy + 1.0) * dy),
                    ],
                    c.filled(),
                )
            }))
            .map_err(perr)?;
        let poses: Vec<&[f64]> = plan.poses().collect();
        let shown = decimate(plan.m(), MAX_DRAWN_POINTS);
        let tips: Vec<(f64, f64)> = shown
            .iter()
            .map(|&i| {
                let p = crate::model::planar::kinematics::position(arm, poses[i], None);
                (p[0], p[1])
            })
            .collect();
        chart
            .draw_series(
                tips.iter()
                    .map(|&p| Cross::new(p, 6, RGBColor(255, 255, 255).stroke_width(3))),
            )
            .map_err(perr)?;
        let what = if shown.len() < plan.m() {
            format!(
                "{} of the plan's {} end-effector points (every {}th)",
                shown.len(),
                plan.m(),
                plan.m().div_ceil(MAX_DRAWN_POINTS)
            )
        } else {
            "the plan's end-effector points".to_string()
        };
        chart
            .draw_series(tips.iter().map(|&p| Cross::new(p, 6, PALETTE[1].stroke_width(2))))
            .map_err(perr)?
            .label(what)
            .legend(|(x, y)| Cross::new((x + 7, y), 6, PALETTE[1].stroke_width(2)));
        if let Some(reg) = arm.region() {
            let pts = region_outline(reg);
            chart
                .draw_series(DashedLineSeries::new(pts, 10, 6, PALETTE[7].stroke_width(2)))
                .map_err(perr)?
                .label("[region]")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], PALETTE[7].stroke_width(2)));
        }
        let note = if arm.n() >= 3 {
            format!("colour: worst over {samples} sampled joint configurations reaching each cell")
        } else {
            format!("colour: worst over both elbow configurations ({samples} samples)")
        };
        chart
            .draw_series(LineSeries::new(Vec::<(f64, f64)>::new(), WHITE))
            .map_err(perr)?
            .label(note)
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], ViridisRGB::get_color(0.7).filled()));
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.92))
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(perr)?;
        // Colour bar.
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(60)
            .margin_bottom(60)
            .margin_right(10)
            .y_label_area_size(86)
            .build_cartesian_2d(0f64..1f64, vmin..vmax)
            .map_err(perr)?;
        cb.configure_mesh()
            .disable_x_mesh()
            .disable_x_axis()
            .y_desc("√E|δp|² (length unit)")
            .axis_desc_style(("sans-serif", 16))
            .y_label_style(("sans-serif", 15))
            .y_label_formatter(&|v| crate::estimate::diagnostics::significant(*v, 3))
            .light_line_style(WHITE)
            .draw()
            .map_err(perr)?;
        let steps = 100;
        cb.draw_series((0..steps).map(|i| {
            let a = vmin + (vmax - vmin) * i as f64 / steps as f64;
            let b = vmin + (vmax - vmin) * (i + 1) as f64 / steps as f64;
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                ViridisRGB::get_color(i as f64 / (steps - 1) as f64).filled(),
            )
        }))
        .map_err(perr)?;
        root.present().map_err(perr)?;
    }
    Ok(buf)
}

/// The residual vectors of a calibration drawn on the workspace: an arrow from each
/// measured end-effector position, scaled by `scale` (a scale bar gives the true length).
pub fn residuals_svg(
    arm: &PlanarArm,
    plan: &Plan,
    residuals: &[[f64; 2]],
    errors: &GeometricErrors,
) -> Result<String, PlotError> {
    let mut buf = String::new();
    let rmax = residuals
        .iter()
        .map(|r| r[0].hypot(r[1]))
        .fold(0.0, f64::max)
        .max(1e-12);
    let (x0, x1, y0, y1) = workspace_box(arm);
    // Arrows: the largest residual drawn as 8% of the view.
    let scale = 0.08 * (x1 - x0) / rmax;
    {
        let root = SVGBackend::with_string(&mut buf, (760, 800)).into_drawing_area();
        root.fill(&WHITE).map_err(perr)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("Residual vectors after calibration (×{scale:.0})"),
                ("sans-serif", 18),
            )
            .margin(14)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(perr)?;
        chart
            .configure_mesh()
            .x_desc("x (length unit)")
            .y_desc("y (length unit)")
            .light_line_style(WHITE)
            .draw()
            .map_err(perr)?;
        let (_, r) = reachable_annulus(arm);
        chart
            .draw_series(LineSeries::new(circle_points(r, (0.0, 0.0)), RGBColor(200, 200, 200)))
            .map_err(perr)?;
        let poses: Vec<&[f64]> = plan.poses().collect();
        let shown = decimate(plan.m(), MAX_DRAWN_POINTS);
        if shown.len() < plan.m() {
            chart
                .draw_series(LineSeries::new(Vec::<(f64, f64)>::new(), WHITE))
                .map_err(perr)?
                .label(format!(
                    "{} of the {} residuals drawn (every {}th)",
                    shown.len(),
                    plan.m(),
                    plan.m().div_ceil(MAX_DRAWN_POINTS)
                ));
            chart
                .configure_series_labels()
                .border_style(BLACK)
                .background_style(WHITE.mix(0.92))
                .draw()
                .map_err(perr)?;
        }
        for &i in &shown {
            let (q, res) = (poses[i], &residuals[i]);
            let p = crate::model::planar::kinematics::position(arm, q, Some(errors));
            let tip = (p[0] + scale * res[0], p[1] + scale * res[1]);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(p[0], p[1]), tip],
                    PALETTE[0].stroke_width(2),
                )))
                .map_err(perr)?;
            chart
                .draw_series(std::iter::once(Circle::new(tip, 3, PALETTE[0].filled())))
                .map_err(perr)?;
            chart
                .draw_series(std::iter::once(Circle::new((p[0], p[1]), 2, PALETTE[7].filled())))
                .map_err(perr)?;
        }
        // Scale bar: a round length near the largest residual.
        let bar = nice(rmax);
        let (bx, by) = (x0 + 0.06 * (x1 - x0), y0 + 0.06 * (y1 - y0));
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(bx, by), (bx + bar * scale, by)],
                PALETTE[1].stroke_width(4),
            )))
            .map_err(perr)?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{bar} (length unit) residual"),
                (bx, by + 0.03 * (y1 - y0)),
                ("sans-serif", 14).into_font(),
            )))
            .map_err(perr)?;
        root.present().map_err(perr)?;
    }
    Ok(buf)
}

/// A round number (1, 2 or 5 × 10^k) not above `v`.
fn nice(v: f64) -> f64 {
    let e = 10f64.powf(v.log10().floor());
    for f in [5.0, 2.0, 1.0] {
        if f * e <= v {
            return f * e;
        }
    }
    e
}

/// A histogram of residual coordinates against the density of N(0, σ̂²).
pub fn residual_histogram_svg(residuals: &[[f64; 2]], sigma_hat: f64) -> Result<String, PlotError> {
    let vals: Vec<f64> = residuals.iter().flat_map(|r| [r[0], r[1]]).collect();
    let lim = vals.iter().map(|v| v.abs()).fold(4.0 * sigma_hat, f64::max) * 1.05;
    let bins = 24usize;
    let w = 2.0 * lim / bins as f64;
    let mut counts = vec![0usize; bins];
    for v in &vals {
        let i = (((v + lim) / w).floor().max(0.0) as usize).min(bins - 1);
        counts[i] += 1;
    }
    let n = vals.len() as f64;
    let dens: Vec<f64> = counts.iter().map(|&c| c as f64 / (n * w)).collect();
    let peak = 1.0 / (sigma_hat * (2.0 * std::f64::consts::PI).sqrt());
    let ymax = dens.iter().copied().fold(peak, f64::max) * 1.15;
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (640, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(perr)?;
        let mut chart = ChartBuilder::on(&root)
            .caption("Residual coordinates x and y against N(0, σ̂²)", ("sans-serif", 17))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(-lim..lim, 0f64..ymax)
            .map_err(perr)?;
        chart
            .configure_mesh()
            .x_desc("residual (length unit)")
            .y_desc("density (1/length unit)")
            .light_line_style(WHITE)
            .draw()
            .map_err(perr)?;
        chart
            .draw_series(dens.iter().enumerate().map(|(i, &d)| {
                Rectangle::new(
                    [(-lim + i as f64 * w, 0.0), (-lim + (i + 1) as f64 * w, d)],
                    PALETTE[5].mix(0.8).filled(),
                )
            }))
            .map_err(perr)?
            .label(format!("{} residual coordinates", vals.len()))
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], PALETTE[5].filled()));
        let curve: Vec<(f64, f64)> = (0..=200)
            .map(|i| {
                let x = -lim + 2.0 * lim * i as f64 / 200.0;
                (x, peak * (-0.5 * (x / sigma_hat).powi(2)).exp())
            })
            .collect();
        chart
            .draw_series(LineSeries::new(curve, PALETTE[1].stroke_width(3)))
            .map_err(perr)?
            .label(format!("N(0, σ̂²), σ̂ = {sigma_hat:.4}"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], PALETTE[1].stroke_width(3)));
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.9))
            .draw()
            .map_err(perr)?;
        root.present().map_err(perr)?;
    }
    Ok(buf)
}

/// Position errors per pose before (nominal model) and after (calibrated model)
/// calibration, as paired bars.
pub fn pose_errors_svg(nominal: &[f64], calibrated: &[f64]) -> Result<String, PlotError> {
    // Beyond MAX_BARS poses, each bar is the largest error of a group of k poses.
    const MAX_BARS: usize = 400;
    let k = nominal.len().div_ceil(MAX_BARS).max(1);
    let group = |v: &[f64]| -> Vec<f64> { v.chunks(k).map(|c| c.iter().copied().fold(0.0, f64::max)).collect() };
    let (nominal, calibrated) = (group(nominal), group(calibrated));
    let m = nominal.len();
    let ymax = nominal
        .iter()
        .chain(&calibrated)
        .copied()
        .fold(0.0, f64::max)
        .max(1e-12)
        * 1.15;
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (900, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(perr)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "Position error per pose: nominal model vs calibrated model",
                ("sans-serif", 17),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.5f64..(m as f64 + 0.5), 0f64..ymax)
            .map_err(perr)?;
        let xdesc = if k > 1 {
            format!("pose group ({k} poses each; each bar is the group's largest error)")
        } else {
            "pose".to_string()
        };
        chart
            .configure_mesh()
            .x_desc(xdesc)
            .y_desc("|measured − model| (length unit)")
            .x_label_formatter(&|v| format!("{v:.0}"))
            .light_line_style(WHITE)
            .draw()
            .map_err(perr)?;
        chart
            .draw_series(nominal.iter().enumerate().map(|(i, &v)| {
                let x = i as f64 + 1.0;
                Rectangle::new([(x - 0.4, 0.0), (x, v)], PALETTE[1].mix(0.85).filled())
            }))
            .map_err(perr)?
            .label("nominal model")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], PALETTE[1].filled()));
        chart
            .draw_series(calibrated.iter().enumerate().map(|(i, &v)| {
                let x = i as f64 + 1.0;
                Rectangle::new([(x, 0.0), (x + 0.4, v)], PALETTE[0].mix(0.85).filled())
            }))
            .map_err(perr)?
            .label("calibrated model")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], PALETTE[0].filled()));
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.9))
            .draw()
            .map_err(perr)?;
        root.present().map_err(perr)?;
    }
    Ok(buf)
}

/// A correlation matrix as a heat map on a colour-blind-safe diverging scale
/// (blue −1, white 0, vermillion +1), with the values printed.
pub fn correlation_svg(names: &[String], corr: &nalgebra::DMatrix<f64>) -> Result<String, PlotError> {
    let p = corr.nrows();
    let cell = (560 / p.max(1)).clamp(18, 70) as u32;
    let size = cell * p as u32 + 140;
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (size, size + 30)).into_drawing_area();
        root.fill(&WHITE).map_err(perr)?;
        let root = root
            .titled("Correlation of the identified parameters", ("sans-serif", 17))
            .map_err(perr)?;
        let mut chart = ChartBuilder::on(&root)
            .margin(10)
            .build_cartesian_2d(-1.0f64..p as f64, -0.6f64..p as f64)
            .map_err(perr)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .disable_axes()
            .draw()
            .map_err(perr)?;
        let fs = if p <= 10 { 13 } else { 10 };
        for (k, name) in names.iter().enumerate() {
            // Row labels on the left (top row first), column labels below.
            chart
                .draw_series(std::iter::once(Text::new(
                    name.clone(),
                    (-0.9, (p - 1 - k) as f64 + 0.6),
                    ("sans-serif", fs).into_font(),
                )))
                .map_err(perr)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    name.clone(),
                    (k as f64 + 0.2, -0.25),
                    ("sans-serif", fs).into_font(),
                )))
                .map_err(perr)?;
        }
        for i in 0..p {
            for j in 0..p {
                let v = corr[(i, j)].clamp(-1.0, 1.0);
                let (a, b) = if v >= 0.0 { (PALETTE[1], v) } else { (PALETTE[0], -v) };
                let mix = |c: u8| (255.0 + (c as f64 - 255.0) * b).round() as u8;
                let col = RGBColor(mix(a.0), mix(a.1), mix(a.2));
                let y = (p - 1 - i) as f64;
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(j as f64, y), (j as f64 + 1.0, y + 1.0)],
                        col.filled(),
                    )))
                    .map_err(perr)?;
                if p <= 14 {
                    chart
                        .draw_series(std::iter::once(Text::new(
                            format!("{v:.2}"),
                            (j as f64 + 0.2, y + 0.6),
                            ("sans-serif", 11).into_font(),
                        )))
                        .map_err(perr)?;
                }
            }
        }
        root.present().map_err(perr)?;
    }
    Ok(buf)
}
