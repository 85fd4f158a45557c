//! Shared pieces of the commands: argument resolution, output, exit codes.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Result;
use armcal::commands::NoiseDocument;
use armcal::error::{DataError, FileError};
use armcal::model::robot::Robot;
use armcal::model::table_layout::{AngleUnit, ColumnSource, Delimiter, TableLayout};
use armcal::Error;

use crate::table::sig;

/// Exit code of an error: 2 for bad input or usage, 1 for an unusable result, 130 for
/// an interruption (128 + SIGINT, the shell convention).
pub fn exit_code(e: &anyhow::Error) -> u8 {
    for cause in e.chain() {
        if let Some(Error::Cancelled) = cause.downcast_ref::<Error>() {
            return 130;
        }
        if let Some(err) = cause.downcast_ref::<Error>() {
            return if err.is_input_error() { 2 } else { 1 };
        }
        if cause.downcast_ref::<FileError>().is_some() || cause.downcast_ref::<DataError>().is_some() {
            return 2;
        }
    }
    2
}

/// The process-wide cancel flag, set by Ctrl-C (SIGINT) once the handler is installed.
pub fn cancel_flag() -> &'static std::sync::atomic::AtomicBool {
    static FLAG: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
    static INSTALL: std::sync::Once = std::sync::Once::new();
    INSTALL.call_once(|| {
        // If a handler cannot be installed the default action (terminate) remains, which
        // is still safe: outputs are only ever written by an atomic rename.
        let _ = ctrlc::set_handler(|| FLAG.store(true, std::sync::atomic::Ordering::SeqCst));
    });
    &FLAG
}

/// Reads the robot file given by --robot: any kind of robot.
pub fn robot(path: &Path) -> Result<Robot> {
    Ok(armcal::io::read_robot_file(path).map_err(Error::from)?)
}

/// The robot as a table's first line describes it: its name, its kind, its joints,
/// and for a URDF chain what is measured, the chain, the unit and why it is not planar.
pub fn describe(robot: &Robot) -> String {
    let mut s = format!("{}, {}", robot.name(), robot.kind());
    match robot.spatial() {
        None => s.push_str(&format!(", {} links", robot.n())),
        Some(arm) => {
            let measure = match arm.markers() {
                0 => "full pose".to_string(),
                k => format!("{k} marker(s)"),
            };
            s.push_str(&format!(
                ", {} joints, {measure} from {} to {}",
                robot.joint_count(),
                arm.chain.base_link,
                arm.chain.tip_link
            ));
            if let Some(levels) = robot.payload_levels() {
                let kg: Vec<String> = levels.iter().map(|m| format!("{m}")).collect();
                s.push_str(&format!(", payload {} kg", kg.join(" or ")));
            }
        }
    }
    if let Some(u) = robot.unit() {
        s.push_str(&format!(", unit {}", u.symbol()));
    }
    if let Some(r) = robot.not_planar() {
        s.push_str(&format!("; not planar: {r}"));
    }
    s
}

/// The noise model behind a prediction, for labels: iid σ, the `[noise]` table with its
/// covariance and encoder noise, or σ and σ_angle of a pose measurement.
pub fn noise_label(noise: &NoiseDocument, sigma: f64) -> String {
    match noise.kind {
        "noise-table" => format!(
            "under the [noise] model (device covariance [[{}, {}], [{}, {}]], device σ = {}, encoder σ_q = [{}]°): (Σ AᵀΣ_p⁻¹A)⁻¹",
            sig(noise.covariance[0][0], 4),
            sig(noise.covariance[0][1], 4),
            sig(noise.covariance[1][0], 4),
            sig(noise.covariance[1][1], 4),
            sig(sigma, 4),
            noise.joint_sigma.iter().map(|v| sig(*v, 3)).collect::<Vec<_>>().join(", ")
        ),
        "pose" => format!(
            "at σ = {} per position coordinate and σ_angle = {}° per orientation angle",
            sig(sigma, 4),
            sig(noise.covariance[3][3].sqrt(), 4)
        ),
        _ => match noise.covariance.len() {
            2 => format!("at σ = {} on x and y (σ²(ΣJᵀJ)⁻¹)", sig(sigma, 4)),
            _ => format!("at σ = {} per measured coordinate", sig(sigma, 4)),
        },
    }
}

/// Value parser of a count that must be at least 1 (`--points`, `--trials`, …): a
/// negative or zero value gets a range message, not clap's "unexpected argument".
pub fn count(s: &str) -> std::result::Result<usize, String> {
    match s.trim().parse::<i128>() {
        Ok(v) if v >= 1 && v <= usize::MAX as i128 => Ok(v as usize),
        Ok(v) => Err(format!("{v} is out of range: give a whole number ≥ 1")),
        Err(_) => Err(format!("`{s}` is not a whole number")),
    }
}

/// Value parser of a finite positive number (`--sigma`, targets).
pub fn positive(s: &str) -> std::result::Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(v) => Err(format!("{v} is out of range: give a finite number > 0")),
        Err(_) => Err(format!("`{s}` is not a number")),
    }
}

/// Value parser of a finite number ≥ 0 (`synth --sigma`, where 0 is noise-free).
pub fn non_negative(s: &str) -> std::result::Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        Ok(v) => Err(format!("{v} is out of range: give a finite number ≥ 0")),
        Err(_) => Err(format!("`{s}` is not a number")),
    }
}

/// The outputs of a run that read `robot` and `inputs` (a plan, data, a pool): no output
/// may be one of them, nor the robot's files ([`armcal::io::Outputs`]).
pub fn outputs(robot: &Robot, inputs: &[Option<&PathBuf>]) -> armcal::io::Outputs {
    let mut o = armcal::io::Outputs::new();
    o.inputs(robot.files());
    for p in inputs.iter().flatten() {
        o.input(p);
    }
    o
}

/// Writes a run's outputs together, once its result is known to be usable
/// ([`armcal::io::Outputs::commit`]).
pub fn commit(outputs: armcal::io::Outputs) -> Result<()> {
    outputs.commit().map_err(Error::from)?;
    Ok(())
}

/// The message of an error chain, each cause once: a cause whose text the message
/// already holds (a source that thiserror also prints) is not repeated.
pub fn message(e: &anyhow::Error) -> String {
    let mut msg = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if msg.contains(&text) {
            continue;
        }
        if !msg.is_empty() {
            msg.push_str(": ");
        }
        msg.push_str(&text);
    }
    msg
}

/// Writes a command's text result on stdout (a closed pipe, as with `| head`, is not
/// an error worth a message).
pub fn emit(text: &str) {
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes());
}

/// Prints a JSON value on stdout.
pub fn print_json(v: &serde_json::Value) -> Result<()> {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{}", serde_json::to_string_pretty(v)?);
    Ok(())
}

/// Value parser of a seed: a whole number in [0, 2⁶⁴ − 1]; a negative one gets a range
/// message, not clap's "unexpected argument".
pub fn seed(s: &str) -> std::result::Result<u64, String> {
    match s.trim().parse::<i128>() {
        Ok(v) if (0..=u64::MAX as i128).contains(&v) => Ok(v as u64),
        Ok(v) => Err(format!(
            "{v} is out of range: give a whole number from 0 to {}",
            u64::MAX
        )),
        Err(_) => Err(format!("`{s}` is not a whole number")),
    }
}

/// The layout flags of a measurement or targets file (docs/formats.md "Measurement
/// layouts"); each overrides the robot file's `[data]`.
#[derive(clap::Args, Debug, Default)]
pub struct LayoutArgs {
    /// Which file column holds each of armcal's columns: `q1=16,q2=17,…,x1=1,y1=2,z1=3`
    /// (1-based indices or header names); other columns are ignored.
    #[arg(long, value_name = "LIST", value_parser = columns)]
    columns: Option<BTreeMap<String, ColumnSource>>,
    /// The field delimiter: auto (default: `,` `;` or tab if the first data line holds
    /// one, else spaces), comma, semicolon, tab, space.
    #[arg(long, value_name = "D", value_parser = delimiter)]
    delimiter: Option<Delimiter>,
    /// The unit of the joint columns: deg (default) or rad.
    #[arg(long, value_name = "UNIT", value_parser = angle_unit)]
    angle_unit: Option<AngleUnit>,
}

impl LayoutArgs {
    /// The layout in force: the robot file's `[data]`, overridden by these flags.
    pub fn layout(&self, robot: &Robot) -> TableLayout {
        robot
            .data_layout()
            .overridden_by(self.columns.clone(), self.delimiter, self.angle_unit)
    }
}

fn columns(s: &str) -> std::result::Result<BTreeMap<String, ColumnSource>, String> {
    TableLayout::parse_columns(s)
}

fn delimiter(s: &str) -> std::result::Result<Delimiter, String> {
    Delimiter::parse(s).ok_or_else(|| format!("`{s}`: expected auto, comma, semicolon, tab or space"))
}

fn angle_unit(s: &str) -> std::result::Result<AngleUnit, String> {
    AngleUnit::parse(s).ok_or_else(|| format!("`{s}`: expected deg or rad"))
}
