//! What a run's file holds, as columns: the data of [`super::read_run`].

use serde_json::{Map, Value};
use std::collections::BTreeMap;

/// The kind of file a table was read from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Source {
    /// A CSV of `sedof run --csv`.
    Csv,
    /// An MCAP file of `sedof run`; `encoding` is the message encoding of its sampled
    /// channels (`protobuf` or `json`).
    Mcap {
        /// `protobuf` or `json`.
        encoding: String,
    },
}

/// One sampled quantity over the run.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Its name, as in the CSV header and the MCAP field (`f_m`).
    pub name: String,
    /// Its SI unit (`N`; `1` for dimensionless).
    pub unit: String,
    /// One value per output sample; NaN where the quantity is undefined (an empty CSV cell,
    /// a field left out of a message).
    pub values: Vec<f64>,
}

/// One message of a channel that is not sampled on the output grid (`/solver/step`,
/// `/events`, ...), with its fields as JSON values.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Log time in ns from the start of the run.
    pub log_time: u64,
    /// The message's fields by name, in the schema's order.
    pub fields: Map<String, Value>,
}

/// A run read back from a file.
#[derive(Debug, Clone, PartialEq)]
pub struct RunTable {
    /// What the file was.
    pub source: Source,
    /// The sampled quantities, `t` first, in the CSV's column order (quantities the CSV
    /// does not have follow in the order the file gives them).
    pub columns: Vec<Column>,
    /// Text fields of the sampled channels (such as `/protocol`'s `mode`), one entry per
    /// sample; empty for a CSV.
    pub texts: Vec<(String, Vec<String>)>,
    /// The other channels' messages by topic (`/solver/step`, `/events`); empty for a CSV.
    pub channels: BTreeMap<String, Vec<Record>>,
    /// The file's metadata records by name (`scenario`, `model`, `run`); empty for a CSV.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
}

impl RunTable {
    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.columns.iter().find(|c| c.name == name)
    }

    /// The names of the columns, in order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.columns.iter().map(|c| c.name.as_str())
    }

    /// The number of output samples.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, |c| c.values.len())
    }

    /// Whether the table has no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The messages of `/events` (empty for a CSV).
    pub fn events(&self) -> &[Record] {
        self.channels.get("/events").map_or(&[], Vec::as_slice)
    }
}
