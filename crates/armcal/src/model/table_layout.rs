//! The layout of a table as the world writes it (docs/formats.md "Measurement
//! layouts"): which file column holds each of armcal's columns, the delimiter, and the
//! unit of the joint columns. A tracker export is read as it is — space separated, no
//! header, extra columns, joints in radians — by naming its columns
//! (`--columns q1=16,…,x1=1,y1=2,z1=3`, or `[data]` in the robot file).
//!
//! - **Delimiter.** `auto` (the default) takes the first of `,` `;` tab found on the
//!   first line that holds data, else runs of spaces.
//! - **Header.** A first line whose fields are all numbers is data, not a header.
//! - **Columns.** Without a map, a header must name armcal's columns (in any order,
//!   case-insensitively, other columns ignored; a URDF robot's joint names stand for
//!   q1..qn), and a file without a header must hold armcal's columns in order. With a
//!   map, each of armcal's columns comes from a 1-based column index or a header name,
//!   and every other column is ignored.
//! - **Angle unit.** `deg` (the default) or `rad`, for the revolute joint columns;
//!   armcal converts to degrees as it reads.

use std::collections::BTreeMap;

/// How fields are separated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Delimiter {
    /// The first of `,` `;` tab on the first data line, else spaces.
    #[default]
    Auto,
    /// `,`.
    Comma,
    /// `;`.
    Semicolon,
    /// A tab.
    Tab,
    /// One or more spaces (or tabs).
    Space,
}

impl Delimiter {
    /// Parses `auto|comma|semicolon|tab|space`.
    pub fn parse(s: &str) -> Option<Delimiter> {
        Some(match s.to_ascii_lowercase().as_str() {
            "auto" => Delimiter::Auto,
            "comma" | "," => Delimiter::Comma,
            "semicolon" | ";" => Delimiter::Semicolon,
            "tab" | "\t" => Delimiter::Tab,
            "space" | " " => Delimiter::Space,
            _ => return None,
        })
    }

    /// The delimiter of a line: `,` `;` tab, else spaces ([`Delimiter::Auto`]).
    pub fn sniff(line: &str) -> Delimiter {
        if line.contains(',') {
            Delimiter::Comma
        } else if line.contains(';') {
            Delimiter::Semicolon
        } else if line.contains('\t') {
            Delimiter::Tab
        } else {
            Delimiter::Space
        }
    }
}

/// The unit of the joint columns of a table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AngleUnit {
    /// Degrees (armcal's unit in every file).
    #[default]
    Deg,
    /// Radians (a controller's or ROS's unit).
    Rad,
}

impl AngleUnit {
    /// Parses `deg|rad` (also `degrees`, `radians`).
    pub fn parse(s: &str) -> Option<AngleUnit> {
        match s.to_ascii_lowercase().as_str() {
            "deg" | "degree" | "degrees" => Some(AngleUnit::Deg),
            "rad" | "radian" | "radians" => Some(AngleUnit::Rad),
            _ => None,
        }
    }
}

/// Where one of armcal's columns comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ColumnSource {
    /// A 1-based column index.
    Index(usize),
    /// A header name (case-insensitive).
    Name(String),
}

/// The layout of a table (module docs).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct TableLayout {
    /// armcal's column names (`q1`, `x1`, …, case-insensitive) and their sources;
    /// `None`: the header's names, or the file's order.
    pub columns: Option<BTreeMap<String, ColumnSource>>,
    /// The delimiter.
    pub delimiter: Delimiter,
    /// The unit of the revolute joint columns.
    pub angle_unit: AngleUnit,
}

/// The most columns a table may map (far beyond any export).
pub const MAX_MAPPED_COLUMN: usize = 10_000;

impl TableLayout {
    /// Parses a `--columns` list: `NAME=SOURCE` pairs separated by commas, each SOURCE
    /// a 1-based index or a header name (`q1=16,q2=17,x1=X,…`). The message of an
    /// error names the pair at fault.
    pub fn parse_columns(spec: &str) -> Result<BTreeMap<String, ColumnSource>, String> {
        let mut map = BTreeMap::new();
        for pair in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let Some((name, source)) = pair.split_once('=') else {
                return Err(format!("`{pair}`: give NAME=COLUMN, e.g. q1=16 or x1=X"));
            };
            let (name, source) = (name.trim(), source.trim());
            if name.is_empty() || source.is_empty() {
                return Err(format!("`{pair}`: give NAME=COLUMN, e.g. q1=16 or x1=X"));
            }
            let source = match source.parse::<i64>() {
                Ok(i) if (1..=MAX_MAPPED_COLUMN as i64).contains(&i) => ColumnSource::Index(i as usize),
                Ok(i) => {
                    return Err(format!(
                        "`{pair}`: column {i} is out of range (1 to {MAX_MAPPED_COLUMN})"
                    ))
                }
                Err(_) => ColumnSource::Name(source.to_string()),
            };
            if map.insert(name.to_ascii_lowercase(), source).is_some() {
                return Err(format!("`{name}` is given twice"));
            }
        }
        if map.is_empty() {
            return Err("give at least one NAME=COLUMN pair".into());
        }
        Ok(map)
    }

    /// This layout with every setting `other` gives in place of its own (flags over
    /// the robot file's `[data]`).
    pub fn overridden_by(
        &self,
        columns: Option<BTreeMap<String, ColumnSource>>,
        delimiter: Option<Delimiter>,
        angle_unit: Option<AngleUnit>,
    ) -> TableLayout {
        TableLayout {
            columns: columns.or_else(|| self.columns.clone()),
            delimiter: delimiter.unwrap_or(self.delimiter),
            angle_unit: angle_unit.unwrap_or(self.angle_unit),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_lists_parse_and_errors_name_the_pair() {
        let m = TableLayout::parse_columns("q1=16, Q2=17,x1=X").unwrap();
        assert_eq!(m["q1"], ColumnSource::Index(16));
        assert_eq!(m["q2"], ColumnSource::Index(17));
        assert_eq!(m["x1"], ColumnSource::Name("X".into()));
        assert!(TableLayout::parse_columns("q1").unwrap_err().contains("`q1`"));
        assert!(TableLayout::parse_columns("q1=0").unwrap_err().contains("out of range"));
        assert!(TableLayout::parse_columns("q1=1,q1=2").unwrap_err().contains("twice"));
    }

    #[test]
    fn delimiters_are_sniffed_from_a_line() {
        assert_eq!(Delimiter::sniff("1,2"), Delimiter::Comma);
        assert_eq!(Delimiter::sniff("1;2"), Delimiter::Semicolon);
        assert_eq!(Delimiter::sniff("1\t2"), Delimiter::Tab);
        assert_eq!(Delimiter::sniff("1   2"), Delimiter::Space);
    }
}
