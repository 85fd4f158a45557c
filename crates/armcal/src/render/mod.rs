//! Rendering (cargo feature `render`): SVG plots with plotters and the HTML report.
//! They draw what the layers below computed; nothing imports them.

pub mod plot;
pub mod report;
pub mod spatial_plot;

use crate::model::plan::Plan;
use crate::model::robot::{Robot, RobotModel};

/// A plan drawn as SVG (`plan --svg`, `evaluate --svg`): a planar arm's postures, its
/// reachable annulus, the region and the end-effector points ([`plot::plan_svg`]); a
/// spatial arm's observed points in three orthographic views
/// ([`spatial_plot::spatial_plan_svg`]).
pub fn plan_picture(robot: &Robot, plan: &Plan, title: &str) -> Result<String, plot::PlotError> {
    match robot.variant() {
        RobotModel::Planar(arm) => plot::plan_svg(arm, plan, title),
        RobotModel::Spatial { arm, .. } => spatial_plot::spatial_plan_svg(arm, plan, title),
    }
}
