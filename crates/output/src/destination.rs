//! Where a file sink's bytes go, and what "keep it" means there.
//!
//! A sink writes into a [`Destination`] while the run goes; when the run ends worth
//! keeping ([`Report::worth_keeping`](sedof_core::integrate::Report::worth_keeping)) it
//! calls [`Destination::keep`]: an [`AtomicFile`] then appears under its name, an
//! in-memory buffer is handed back. A destination that is never kept is dropped, which
//! removes an `AtomicFile`'s temporary file.

use crate::atomic::AtomicFile;
use std::fs::File;
use std::io::{self, BufWriter, Cursor, Write};

/// An output a sink can write and finally keep.
pub trait Destination: Write + Send + 'static {
    /// What keeping hands back (`()` for a file now under its name, the bytes of a
    /// buffer).
    type Kept;
    /// Makes the output final.
    fn keep(self) -> io::Result<Self::Kept>;
}

impl Destination for AtomicFile {
    type Kept = ();
    fn keep(self) -> io::Result<()> {
        self.commit()
    }
}

impl Destination for Vec<u8> {
    type Kept = Vec<u8>;
    fn keep(self) -> io::Result<Vec<u8>> {
        Ok(self)
    }
}

impl Destination for Cursor<Vec<u8>> {
    type Kept = Vec<u8>;
    fn keep(self) -> io::Result<Vec<u8>> {
        Ok(self.into_inner())
    }
}

impl Destination for BufWriter<File> {
    type Kept = File;
    fn keep(self) -> io::Result<File> {
        let f = self.into_inner().map_err(io::IntoInnerError::into_error)?;
        f.sync_data()?;
        Ok(f)
    }
}
