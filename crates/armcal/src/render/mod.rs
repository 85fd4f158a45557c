//! Rendering (cargo feature `render`): SVG plots with plotters and the HTML report.
//! They draw what the layers below computed; nothing imports them.

pub mod plot;
pub mod report;
pub mod spatial_plot;
