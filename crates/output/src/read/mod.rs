//! Reading sedof's own output files back: an MCAP file of `sedof run` in either encoding
//! (protobuf or JSON) or a CSV of `--csv`, into one [`RunTable`] of columns named and
//! ordered as in the CSV, with their units. `sedof plot` draws from it and the Python
//! package's `read_mcap` returns it.
//!
//! Protobuf messages are decoded with the descriptor the file itself carries (its schema
//! records), not with this build's channel list, so a file keeps reading as the channels
//! grow; JSON messages are parsed with exact float parsing. Either way every number reads
//! back bit for bit as it was written (the tests compare with the CSV of the same run).

mod csv_file;
mod descriptor;
mod error;
mod mcap_file;
mod message;
mod read_run;
pub mod scan;
mod table;
pub(crate) mod wire;

pub use error::ReadError;
pub use message::decode_message;
pub use read_run::{read_messages, read_run};
pub use table::{Column, Record, RunTable, Source};
