//! The CSV files users hand the CLI (bench measurements, soil loads): a header of column names, then
//! rows of numbers. Every error names the file and the line.

use std::path::Path;

/// A CSV file read into its header and rows (blank lines skipped).
pub struct Table {
    file: String,
    header: Vec<String>,
    rows: Vec<(usize, Vec<String>)>,
}

impl Table {
    /// Reads `path`; an unreadable or empty file, or one with fewer than two rows, is an error.
    pub fn read(path: &Path) -> Result<Table, String> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| format!("{file}: {e}"))?;
        let split = |l: &str| {
            l.split(',')
                .map(|c| c.trim().to_string())
                .collect::<Vec<_>>()
        };
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let (_, header) = lines
            .next()
            .ok_or_else(|| format!("{file}: the file is empty"))?;
        let header = split(header);
        let rows: Vec<(usize, Vec<String>)> = lines.map(|(n, l)| (n + 1, split(l))).collect();
        if rows.len() < 2 {
            return Err(format!("{file}: needs at least two rows"));
        }
        Ok(Table { file, header, rows })
    }

    /// The file, for messages.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// The index of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|c| c == name)
    }

    /// The indices of `names`, or an error listing what the header holds.
    pub fn columns(&self, names: &[&str]) -> Result<Vec<usize>, String> {
        names
            .iter()
            .map(|n| {
                self.column(n).ok_or_else(|| {
                    format!(
                        "{}:1: expected a header with columns {names:?}, found {:?}",
                        self.file, self.header
                    )
                })
            })
            .collect()
    }

    /// Every row's numbers in the columns `cols` (index, name for messages).
    pub fn numbers(&self, cols: &[(usize, &str)]) -> Result<Vec<Vec<f64>>, String> {
        self.rows
            .iter()
            .map(|(line, cells)| {
                cols.iter()
                    .map(|&(i, name)| {
                        let c = cells.get(i).map(String::as_str).unwrap_or("");
                        c.parse().map_err(|_| {
                            format!(
                                "{}:{line}: column {name} expected a number, found \"{c}\"",
                                self.file
                            )
                        })
                    })
                    .collect()
            })
            .collect()
    }
}
