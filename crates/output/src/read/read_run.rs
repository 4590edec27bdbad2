//! The entry point: which kind of file, then its reader. The file is opened once and read
//! front to back (a FIFO or `<(cat run.mcap)` reads like a file), and its kind is told by
//! its first bytes, so an endless input that is neither (`/dev/zero`) is refused at once.

use super::error::ReadError;
use super::scan::regular_size;
use super::table::Record;
use super::table::RunTable;
use super::{csv_file, mcap_file};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufReader, Cursor, Read};
use std::path::Path;

/// The first bytes of every MCAP file.
const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// An opened input: its first bytes (up to 8) put back in front of the rest.
type Input = std::io::Chain<Cursor<Vec<u8>>, BufReader<File>>;

/// Opens `path` once; its first bytes, the input with them put back, and its size when it
/// is a regular file.
fn open(path: &Path) -> Result<(Vec<u8>, Input, Option<u64>), ReadError> {
    let io = |source| ReadError::Io { path: path.to_path_buf(), source };
    if path.is_dir() {
        return Err(ReadError::invalid(path, "is a directory, not a run file"));
    }
    let file = File::open(path).map_err(io)?;
    let size = regular_size(&file);
    let mut reader = BufReader::with_capacity(1 << 16, file);
    let mut first = Vec::with_capacity(8);
    (&mut reader).take(8).read_to_end(&mut first).map_err(io)?;
    Ok((first.clone(), Cursor::new(first).chain(reader), size))
}

/// Reads a file written by `sedof run`: an MCAP file (either encoding; told by its
/// magic bytes) or a CSV (a header starting with `t [s]`).
pub fn read_run(path: &Path) -> Result<RunTable, ReadError> {
    let (first, input, size) = open(path)?;
    if first.starts_with(MCAP_MAGIC) {
        return mcap_file::read(path, input, size);
    }
    if first.starts_with(b"t [s]") {
        return csv_file::read(path, input);
    }
    Err(ReadError::Unknown { path: path.to_path_buf() })
}

/// Every message of every sedof channel of an MCAP file sedof wrote (a run, or the sweep
/// file of `sedof hill -o`), by topic and in log-time order, as records of JSON values;
/// either encoding.
pub fn read_messages(path: &Path) -> Result<BTreeMap<String, Vec<Record>>, ReadError> {
    let (first, input, size) = open(path)?;
    if !first.starts_with(MCAP_MAGIC) {
        return Err(ReadError::invalid(path, "not an MCAP file (it must start with the bytes \\x89MCAP0)"));
    }
    mcap_file::messages(path, input, size)
}
