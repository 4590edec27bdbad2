//! The entry point: which kind of file, then its reader.

use super::error::ReadError;
use super::table::Record;
use super::table::RunTable;
use super::{csv_file, mcap_file};
use std::collections::BTreeMap;
use std::path::Path;

/// The first bytes of every MCAP file.
const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// Reads a file written by `sedof run`: an MCAP file (either encoding; told by its
/// magic bytes) or a CSV (a header starting with `t [s]`).
pub fn read_run(path: &Path) -> Result<RunTable, ReadError> {
    let bytes = std::fs::read(path).map_err(|source| ReadError::Io { path: path.to_path_buf(), source })?;
    if bytes.starts_with(MCAP_MAGIC) {
        return mcap_file::read(path, &bytes);
    }
    if bytes.starts_with(b"t [s]") {
        let text = std::str::from_utf8(&bytes).map_err(|_| ReadError::invalid(path, "the CSV is not UTF-8 text"))?;
        return csv_file::read(path, text);
    }
    Err(ReadError::Unknown { path: path.to_path_buf() })
}

/// Every message of every sedof channel of an MCAP file sedof wrote (a run, or the sweep
/// file of `sedof hill -o`), by topic and in log-time order, as records of JSON values;
/// either encoding.
pub fn read_messages(path: &Path) -> Result<BTreeMap<String, Vec<Record>>, ReadError> {
    let bytes = std::fs::read(path).map_err(|source| ReadError::Io { path: path.to_path_buf(), source })?;
    if !bytes.starts_with(MCAP_MAGIC) {
        return Err(ReadError::invalid(path, "not an MCAP file (it must start with the bytes \\x89MCAP0)"));
    }
    mcap_file::messages(path, &bytes)
}
