//! A CSV of `sedof run --csv`, read back: the header row `name [unit],...`, then one
//! row per output sample; an empty cell is an undefined value (NaN in the column).

use super::error::ReadError;
use super::table::{Column, RunTable, Source};
use std::collections::BTreeMap;
use std::path::Path;

/// `name [unit]` split into its parts.
fn header_cell(cell: &str) -> Option<(String, String)> {
    let (name, unit) = cell.strip_suffix(']')?.split_once(" [")?;
    (!name.is_empty()).then(|| (name.to_string(), unit.to_string()))
}

pub(crate) fn read(path: &Path, text: &str) -> Result<RunTable, ReadError> {
    let bad = |reason: String| ReadError::invalid(path, reason);
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("");
    let mut columns = Vec::new();
    for (i, cell) in header.split(',').enumerate() {
        let (name, unit) = header_cell(cell).ok_or_else(|| {
            bad(format!("line 1, column {}: header cell `{cell}` is not of the form `name [unit]`", i + 1))
        })?;
        columns.push(Column { name, unit, values: Vec::new() });
    }
    for (row, line) in lines.enumerate() {
        let line_no = row + 2;
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != columns.len() {
            return Err(bad(format!(
                "line {line_no}: {} cells, but the header has {} columns",
                cells.len(),
                columns.len()
            )));
        }
        for (c, cell) in columns.iter_mut().zip(cells) {
            let x = if cell.is_empty() {
                f64::NAN
            } else {
                cell.parse::<f64>()
                    .map_err(|_| bad(format!("line {line_no}, column {}: `{cell}` is not a number", c.name)))?
            };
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
