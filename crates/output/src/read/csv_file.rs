//! A CSV of `sedof run --csv`, read back: the header row `name [unit],...`, then one
//! row per output sample; an empty cell is an undefined value (NaN in the column).

use super::error::ReadError;
use super::table::{Column, RunTable, Source};
use sedof_core::limits::{self, LineReader};
use std::collections::BTreeMap;
use std::io::{BufReader, Read};
use std::path::Path;

/// `name [unit]` split into its parts.
fn header_cell(cell: &str) -> Option<(String, String)> {
    let (name, unit) = cell.strip_suffix(']')?.split_once(" [")?;
    (!name.is_empty()).then(|| (name.to_string(), unit.to_string()))
}

pub(crate) fn read(path: &Path, input: impl Read) -> Result<RunTable, ReadError> {
    let bad = |reason: String| ReadError::invalid(path, reason);
    let io = |e: std::io::Error| match e.kind() {
        // Over a limit, or not UTF-8: the message names the file and the line already.
        std::io::ErrorKind::InvalidData => ReadError::Limit { message: e.to_string() },
        _ => ReadError::Io { path: path.to_path_buf(), source: e },
    };
    let mut lines = LineReader::new(BufReader::new(input), path.display().to_string()).map_err(io)?;
    let header = lines.next_line().map_err(io)?.unwrap_or("").to_string();
    let max_columns = limits::COLUMNS.get().map_err(io)?;
    let cells = header.split(',').count() as u64;
    if cells > max_columns {
        return Err(ReadError::Limit {
            message: limits::COLUMNS
                .message(max_columns, format_args!("{}: line 1 has {cells} columns", path.display())),
        });
    }
    let mut columns = Vec::new();
    for (i, cell) in header.split(',').enumerate() {
        let (name, unit) = header_cell(cell).ok_or_else(|| {
            bad(format!("line 1, column {}: header cell `{}` is not of the form `name [unit]`", i + 1, cut(cell)))
        })?;
        columns.push(Column { name, unit, values: Vec::new() });
    }
    let mut line_no = 1;
    while let Some(line) = lines.next_line().map_err(io)? {
        line_no += 1;
        let n = line.split(',').count();
        if n != columns.len() {
            return Err(bad(format!("line {line_no}: {n} cells, but the header has {} columns", columns.len())));
        }
        for (c, cell) in columns.iter_mut().zip(line.split(',')) {
            let x = if cell.is_empty() {
                f64::NAN
            } else {
                cell.parse::<f64>()
                    .map_err(|_| bad(format!("line {line_no}, column {}: `{}` is not a number", c.name, cut(cell))))?
            };
            c.values.try_reserve(1).map_err(|_| bad(format!("line {line_no}: out of memory for the columns")))?;
            c.values.push(x);
        }
    }
    Ok(RunTable {
        source: Source::Csv,
        columns,
        texts: Vec::new(),
        channels: BTreeMap::new(),
        metadata: BTreeMap::new(),
    })
}

/// A cell for a message: at most 40 characters.
fn cut(cell: &str) -> String {
    if cell.chars().count() > 40 {
        format!("{}...", cell.chars().take(37).collect::<String>())
    } else {
        cell.to_string()
    }
}
