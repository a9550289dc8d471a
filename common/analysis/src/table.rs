//! A table of named numeric columns: what `hexacue sim --out` and
//! `hexacue export --csv` write (one row per frame, a header line of
//! names), read back for reports and scores.

/// Why a CSV could not be read as a table.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    /// No header line.
    #[error("empty file: no header line")]
    Empty,
    /// A row with a wrong number of fields.
    #[error("line {line}: {got} fields, the header has {want}")]
    Fields {
        /// 1-based line number.
        line: usize,
        /// Fields found.
        got: usize,
        /// Fields in the header.
        want: usize,
    },
    /// A field that is not a number.
    #[error("line {line}, column {column}: `{text}` is not a number")]
    Number {
        /// 1-based line number.
        line: usize,
        /// Column name.
        column: String,
        /// The text.
        text: String,
    },
}

/// Named columns of equal length.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    /// Column names, in order.
    pub names: Vec<String>,
    /// Columns, in the same order.
    pub columns: Vec<Vec<f64>>,
}

impl Table {
    /// Parse a CSV with a header line (a byte-order mark and `#` comment
    /// lines are skipped; an empty field or `NaN` reads as NaN).
    pub fn parse_csv(text: &str) -> Result<Table, TableError> {
        let mut lines = text
            .trim_start_matches('\u{feff}')
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
        let (_, header) = lines.next().ok_or(TableError::Empty)?;
        let names: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
        let mut columns = vec![Vec::new(); names.len()];
        for (i, l) in lines {
            let fields: Vec<&str> = l.split(',').collect();
            if fields.len() != names.len() {
                return Err(TableError::Fields {
                    line: i + 1,
                    got: fields.len(),
                    want: names.len(),
                });
            }
            for (j, f) in fields.iter().enumerate() {
                let f = f.trim();
                let v = if f.is_empty() {
                    f64::NAN
                } else {
                    f.parse().map_err(|_| TableError::Number {
                        line: i + 1,
                        column: names[j].clone(),
                        text: f.to_string(),
                    })?
                };
                columns[j].push(v);
            }
        }
        Ok(Table { names, columns })
    }

    /// Rows.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The column `name`.
    pub fn col(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }

    /// The column `name`, or NaNs when absent.
    pub fn col_or_nan(&self, name: &str) -> Vec<f64> {
        self.col(name)
            .map_or_else(|| vec![f64::NAN; self.len()], <[f64]>::to_vec)
    }

    /// Add (or replace) a column.
    pub fn set(&mut self, name: &str, values: Vec<f64>) {
        match self.names.iter().position(|n| n == name) {
            Some(i) => self.columns[i] = values,
            None => {
                self.names.push(name.to_string());
                self.columns.push(values);
            }
        }
    }

    /// As CSV (header, then one row per frame; shortest round-trip floats).
    pub fn to_csv(&self) -> String {
        let mut s = self.names.join(",");
        s.push('\n');
        for r in 0..self.len() {
            for (j, c) in self.columns.iter().enumerate() {
                if j > 0 {
                    s.push(',');
                }
                s.push_str(&c[r].to_string());
            }
            s.push('\n');
        }
        s
    }
}
