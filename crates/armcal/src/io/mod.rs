//! Files: the robot, errors and URDF files, plans, measurements and targets (CSV), and
//! atomic writes.
//!
//! Units in files follow docs/formats.md: angles in degrees, lengths in the robot's
//! unit, joint values as the controller reads them. Every parse error names the file,
//! the line and the field. Outputs are written to a temporary file in the destination
//! folder and renamed, so a reader never sees a half-written file and a failed command
//! leaves none behind.

pub mod atomic;
pub mod csv_table;
pub mod errors_file;
pub mod robot_file;
pub mod text;
pub mod toml_file;
pub mod urdf_file;
pub mod urdf_out;

pub use atomic::{write_all_atomic, write_atomic};
pub use csv_table::*;
pub use errors_file::{errors_file_text, parse_errors_file, read_errors_file};
pub use robot_file::{parse_robot, parse_robot_file, read_robot, read_robot_file};
pub use text::{decode_text, read_text};
pub use toml_file::*;
