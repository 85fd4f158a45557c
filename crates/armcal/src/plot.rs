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

/// Drawing failed inside plotters.
#[derive(Debug, thiserror::Error)]
#[error("drawing the plot failed: {0}")]
pub struct PlotError(String);

fn perr<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError(e.to_string())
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
        let mut chart = ChartBuilder::on(&left)
            .caption("link lengths: σ(Δl₁)", ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(m0..m1, (ylo..yhi).log_scale())
            .map_err(perr)?;
        chart
            .configure_mesh()
            .x_desc("number of poses m")
            .y_desc("σ(Δl₁) (mm)")
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.3}"))
            .light_line_style(WHITE)
            .draw()
            .map_err(perr)?;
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
        let mut chart = ChartBuilder::on(&right)
            .caption("link orientations: σ(Δθ_k), k = 1…4", ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(m0..m1, (ylo..yhi).log_scale())
            .map_err(perr)?;
        chart
            .configure_mesh()
            .x_desc("number of poses m")
            .y_desc("σ(Δθ_k) (degrees)")
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.3}"))
            .light_line_style(WHITE)
            .draw()
            .map_err(perr)?;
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
