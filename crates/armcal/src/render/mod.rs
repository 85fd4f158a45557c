//! Rendering (cargo feature `render`): SVG plots with plotters and the HTML report.
//! They draw what the layers below computed; only `commands` calls them.

pub mod picture;
pub mod plot;
pub mod report;
pub mod spatial_plot;

pub use picture::plan_picture;
