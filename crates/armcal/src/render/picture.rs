//! A plan drawn as SVG for any robot: the planar drawing or the three views.

use crate::model::plan::Plan;
use crate::model::robot::{Robot, RobotModel};

/// A plan drawn as SVG (`plan --svg`, `evaluate --svg`): a planar arm's postures, its
/// reachable annulus, the region and the end-effector points ([`crate::render::plot::plan_svg`]); a
/// spatial arm's observed points in three orthographic views
/// ([`crate::render::spatial_plot::spatial_plan_svg`]).
pub fn plan_picture(robot: &Robot, plan: &Plan, title: &str) -> Result<String, crate::render::plot::PlotError> {
    match robot.variant() {
        RobotModel::Planar(arm) => crate::render::plot::plan_svg(arm, plan, title),
        RobotModel::Spatial { arm, .. } => crate::render::spatial_plot::spatial_plan_svg(arm, plan, title),
    }
}
