//! CSV both ways: a JSON topic flattened to CSV for spreadsheets and pandas, and the tables users
//! hand soilbin (bench measurements, soil loads): a header of column names, then rows of numbers,
//! every error naming the file and the line.

use crate::error::{CsvError, ExportError};
use crate::reader::Message;
use std::path::Path;

/// One message's fields flattened: arrays of three as `name_x, name_y, name_z`, `time_s` first, the
/// other fields in name order. Errors name the message that is not a JSON object.
fn flatten(k: usize, m: &Message) -> Result<Vec<(String, serde_json::Value)>, ExportError> {
    let not_object = |reason: Option<String>| ExportError::NotAnObject {
        index: k,
        topic: m.topic.clone(),
        reason,
    };
    let v: serde_json::Value =
        serde_json::from_slice(&m.data).map_err(|e| not_object(Some(e.to_string())))?;
    let serde_json::Value::Object(obj) = v else {
        return Err(not_object(None));
    };
    let mut cols = Vec::with_capacity(obj.len() + 2);
    for (name, val) in obj {
        match val {
            serde_json::Value::Array(a) if a.len() == 3 => {
                for (axis, x) in ["x", "y", "z"].iter().zip(a) {
                    cols.push((format!("{name}_{axis}"), x));
                }
            }
            other => cols.push((name, other)),
        }
    }
    cols.sort_by(|a, b| (a.0 != "time_s", &a.0).cmp(&(b.0 != "time_s", &b.0)));
    Ok(cols)
}

/// A JSON topic flattened to CSV: one row a message, the columns of the first message (see
/// [`json_columns`] for the flattening), strings quoted.
pub fn json_to_csv(messages: &[Message]) -> Result<String, ExportError> {
    let mut header: Vec<String> = Vec::new();
    let mut rows = Vec::with_capacity(messages.len());
    for (k, m) in messages.iter().enumerate() {
        let cols = flatten(k, m)?;
        if header.is_empty() {
            header = cols.iter().map(|c| c.0.clone()).collect();
        }
        let row: Vec<String> = header
            .iter()
            .map(|h| match cols.iter().find(|c| &c.0 == h).map(|c| &c.1) {
                Some(serde_json::Value::String(t)) => format!("\"{t}\""),
                Some(other) => other.to_string(),
                None => String::new(),
            })
            .collect();
        rows.push(row.join(","));
    }
    let mut out = header.join(",");
    out.push('\n');
    for r in rows {
        out.push_str(&r);
        out.push('\n');
    }
    Ok(out)
}

/// One column of a JSON topic.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// Numbers (booleans as 0 and 1; NaN where a message lacks the field or holds something else).
    Numbers(Vec<f64>),
    /// Text (anything not a number or boolean in the first message, as JSON text but strings bare).
    Text(Vec<String>),
}

/// A JSON topic as columns, one value a message: the columns of the first message, flattened as
/// `replay --csv` flattens them (arrays of three as `name_x, name_y, name_z`, `time_s` first).
pub fn json_columns(messages: &[Message]) -> Result<Vec<(String, Column)>, ExportError> {
    let mut out: Vec<(String, Column)> = Vec::new();
    for (k, m) in messages.iter().enumerate() {
        let cols = flatten(k, m)?;
        if k == 0 {
            out = cols
                .iter()
                .map(|(name, v)| {
                    let c = if number(v).is_some() {
                        Column::Numbers(Vec::with_capacity(messages.len()))
                    } else {
                        Column::Text(Vec::with_capacity(messages.len()))
                    };
                    (name.clone(), c)
                })
                .collect();
        }
        for (name, col) in out.iter_mut() {
            let v = cols.iter().find(|c| &c.0 == name).map(|c| &c.1);
            match col {
                Column::Numbers(xs) => xs.push(v.and_then(number).unwrap_or(f64::NAN)),
                Column::Text(ts) => ts.push(match v {
                    Some(serde_json::Value::String(t)) => t.clone(),
                    Some(other) => other.to_string(),
                    None => String::new(),
                }),
            }
        }
    }
    Ok(out)
}

/// A JSON number or boolean as a number.
fn number(v: &serde_json::Value) -> Option<f64> {
    match v {
        serde_json::Value::Number(n) => n.as_f64(),
        serde_json::Value::Bool(b) => Some(f64::from(u8::from(*b))),
        _ => None,
    }
}

/// A CSV file read into its header and rows (blank lines skipped).
#[derive(Debug, Clone)]
pub struct Table {
    file: String,
    header: Vec<String>,
    rows: Vec<(usize, Vec<String>)>,
}

impl Table {
    /// Reads `path`; an unreadable or empty file, or one with fewer than two rows, is an error.
    pub fn read(path: &Path) -> Result<Table, CsvError> {
        let file = path.display().to_string();
        let bytes = crate::stream::read_regular(path).map_err(|e| CsvError {
            file: file.clone(),
            line: None,
            message: e.to_string(),
        })?;
        let text = String::from_utf8(bytes).map_err(|e| CsvError {
            file: file.clone(),
            line: None,
            message: format!("not UTF-8 text: {e}"),
        })?;
        Table::parse(&file, &text)
    }

    /// Parses CSV text; `file` names it in errors.
    pub fn parse(file: &str, text: &str) -> Result<Table, CsvError> {
        let err = |line: Option<usize>, message: &str| CsvError {
            file: file.to_string(),
            line,
            message: message.to_string(),
        };
        let split = |l: &str| {
            l.split(',')
                .map(|c| c.trim().to_string())
                .collect::<Vec<_>>()
        };
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let (_, header) = lines.next().ok_or_else(|| err(None, "the file is empty"))?;
        let header = split(header);
        let rows: Vec<(usize, Vec<String>)> = lines.map(|(n, l)| (n + 1, split(l))).collect();
        if rows.len() < 2 {
            return Err(err(None, "needs at least two rows"));
        }
        Ok(Table {
            file: file.to_string(),
            header,
            rows,
        })
    }

    /// The file, for messages.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// An error about this table at `line` (None: the whole file).
    pub fn error(&self, line: Option<usize>, message: impl Into<String>) -> CsvError {
        CsvError {
            file: self.file.clone(),
            line,
            message: message.into(),
        }
    }

    /// The index of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|c| c == name)
    }

    /// The indices of `names`, or an error listing what the header holds.
    pub fn columns(&self, names: &[&str]) -> Result<Vec<usize>, CsvError> {
        names
            .iter()
            .map(|n| {
                self.column(n).ok_or_else(|| {
                    self.error(
                        Some(1),
                        format!(
                            "expected a header with columns {names:?}, found {:?}",
                            self.header
                        ),
                    )
                })
            })
            .collect()
    }

    /// Every row's numbers in the columns `cols` (index, name for messages).
    pub fn numbers(&self, cols: &[(usize, &str)]) -> Result<Vec<Vec<f64>>, CsvError> {
        self.rows
            .iter()
            .map(|(line, cells)| {
                cols.iter()
                    .map(|&(i, name)| {
                        let c = cells.get(i).map(String::as_str).unwrap_or("");
                        c.parse().map_err(|_| {
                            self.error(
                                Some(*line),
                                format!("column {name} expected a number, found \"{c}\""),
                            )
                        })
                    })
                    .collect()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_errors_name_the_file_and_line() {
        let t = Table::parse("bench.csv", "a,b\n1,2\n\n3,x\n").unwrap();
        let e = t.numbers(&[(0, "a"), (1, "b")]).unwrap_err().to_string();
        assert_eq!(e, "bench.csv:4: column b expected a number, found \"x\"");
        let e = t.columns(&["a", "c"]).unwrap_err().to_string();
        assert!(e.starts_with("bench.csv:1: expected a header"), "{e}");
        let e = Table::parse("one.csv", "a\n1\n").unwrap_err().to_string();
        assert_eq!(e, "one.csv: needs at least two rows");
    }

    #[test]
    fn json_topics_flatten_with_time_first() {
        let m = |t: f64| Message {
            topic: "/w".into(),
            schema: String::new(),
            time_s: t,
            data: format!("{{\"force_n\":[1,2,3],\"time_s\":{t}}}").into_bytes(),
        };
        let csv = json_to_csv(&[m(0.5), m(1.0)]).unwrap();
        assert_eq!(
            csv,
            "time_s,force_n_x,force_n_y,force_n_z\n0.5,1,2,3\n1,1,2,3\n"
        );
    }

    #[test]
    fn json_columns_are_the_csv_columns() -> Result<(), ExportError> {
        let m = |t: f64, extra: &str| Message {
            topic: "/w".into(),
            schema: String::new(),
            time_s: t,
            data: format!(
                "{{\"force_n\":[1,2.5,3],\"time_s\":{t},\"name\":\"a\",\"on\":true{extra}}}"
            )
            .into_bytes(),
        };
        let msgs = [m(0.5, ""), m(1.0, ",\"late\":1")];
        let cols = json_columns(&msgs)?;
        let names: Vec<&str> = cols.iter().map(|c| c.0.as_str()).collect();
        let csv = json_to_csv(&msgs)?;
        assert_eq!(csv.lines().next(), Some(names.join(",").as_str()));
        assert_eq!(
            names,
            [
                "time_s",
                "force_n_x",
                "force_n_y",
                "force_n_z",
                "name",
                "on"
            ]
        );
        assert_eq!(cols[0].1, Column::Numbers(vec![0.5, 1.0]));
        assert_eq!(cols[2].1, Column::Numbers(vec![2.5, 2.5]));
        assert_eq!(cols[4].1, Column::Text(vec!["a".into(), "a".into()]));
        assert_eq!(cols[5].1, Column::Numbers(vec![1.0, 1.0]));
        let bad = Message {
            data: b"[1,2]".to_vec(),
            ..m(0.0, "")
        };
        assert!(json_columns(&[bad]).is_err());
        Ok(())
    }
}
