//! Files: the robot, errors and URDF files, plans, measurements and targets (CSV), and
//! the one output module (atomic writes that keep the inputs and special files).
//!
//! Units in files follow docs/formats.md: angles in degrees, lengths in the robot's
//! unit, joint values as the controller reads them. Every parse error names the file,
//! the line and the field. Outputs are written to a temporary file in the destination
//! folder and renamed, so a reader never sees a half-written file and a failed command
//! leaves none behind.

pub mod csv_table;
pub mod errors_file;
pub mod output;
pub mod robot_file;
pub mod text;
pub mod toml_file;
mod urdf_check;
pub mod urdf_file;
pub mod urdf_out;

pub use csv_table::*;
pub use errors_file::{
    errors_file_text, named_errors_text, parse_errors_file, read_errors_file, read_named_errors, NamedErrors,
};
pub use output::{write_all_atomic, write_atomic, Outputs};
pub use robot_file::{parse_robot, parse_robot_file, read_robot, read_robot_file};
pub use text::{decode_text, read_bounded, read_table_text, read_text};
pub use toml_file::*;
