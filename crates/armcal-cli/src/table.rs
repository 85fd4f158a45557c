//! Plain-text tables for the human-readable output.

/// A table with a header row, printed with aligned columns.
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with the given column titles.
    pub fn new<S: AsRef<str>>(header: &[S]) -> Table {
        Table {
            header: header.iter().map(|s| s.as_ref().to_string()).collect(),
            rows: Vec::new(),
        }
    }
    /// Adds a row.
    pub fn row(&mut self, cells: Vec<String>) {
        self.rows.push(cells);
    }
    /// Renders with two spaces between columns; numbers right-aligned.
    pub fn render(&self) -> String {
        let w = self.header.len();
        let mut width = vec![0usize; w];
        for r in std::iter::once(&self.header).chain(&self.rows) {
            for (i, c) in r.iter().enumerate().take(w) {
                width[i] = width[i].max(c.chars().count());
            }
        }
        let is_num = |c: &str| c.is_empty() || c == "n/a" || c == "inf" || c.replace('−', "-").parse::<f64>().is_ok();
        let numeric_col: Vec<bool> = (0..w)
            .map(|i| self.rows.iter().all(|r| r.get(i).is_none_or(|c| is_num(c))))
            .collect();
        let mut s = String::new();
        let fmt_row = |r: &Vec<String>, s: &mut String| {
            for (i, c) in r.iter().enumerate().take(w) {
                let pad = width[i] - c.chars().count();
                let numeric = numeric_col[i];
                if i > 0 {
                    s.push_str("  ");
                }
                if numeric && i > 0 {
                    s.push_str(&" ".repeat(pad));
                    s.push_str(c);
                } else {
                    s.push_str(c);
                    if i + 1 < w {
                        s.push_str(&" ".repeat(pad));
                    }
                }
            }
            s.push('\n');
        };
        fmt_row(&self.header, &mut s);
        let total: usize = width.iter().sum::<usize>() + 2 * (w.saturating_sub(1));
        s.push_str(&"─".repeat(total));
        s.push('\n');
        for r in &self.rows {
            fmt_row(r, &mut s);
        }
        s
    }
}

/// Formats a number with `sig` significant digits, in plain or scientific notation.
pub fn sig(v: f64, sig: usize) -> String {
    if !v.is_finite() {
        return if v.is_nan() {
            "n/a".into()
        } else if v > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    armcal::estimate::diagnostics::significant(v, sig)
}
