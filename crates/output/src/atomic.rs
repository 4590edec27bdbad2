//! Output files that appear complete or not at all.
//!
//! Data goes to a hidden temporary file beside the target; [`AtomicFile::commit`] flushes,
//! syncs and renames it onto the target. Dropped without a commit (an error, a panic, an
//! invalid scenario found late), the temporary file is removed and the target is left as
//! it was.
//!
//! Every temporary file also sits in a process-wide list until it is committed or
//! dropped, so that a process that must end at once (a second Ctrl-C) can remove them
//! with [`remove_unfinished`] instead of leaving them behind.

use std::fs::{self, File};
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Temporary files not yet committed or dropped.
static UNFINISHED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn unfinished() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    UNFINISHED.lock().unwrap_or_else(|e| e.into_inner())
}

fn forget(temp: &Path) {
    let mut list = unfinished();
    if let Some(i) = list.iter().position(|p| p == temp) {
        list.swap_remove(i);
    }
}

/// Removes every temporary file of this process that is still being written, and
/// returns how many there were. For a process about to exit without unwinding (the
/// files' owners will not run their cleanup).
pub fn remove_unfinished() -> usize {
    let list = std::mem::take(&mut *unfinished());
    for p in &list {
        let _ = fs::remove_file(p);
    }
    list.len()
}

/// A file being written under a temporary name.
#[derive(Debug)]
pub struct AtomicFile {
    target: PathBuf,
    temp: PathBuf,
    writer: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Creates the temporary file beside `target`.
    pub fn create(target: &Path) -> io::Result<Self> {
        let dir = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let name = target.file_name().ok_or_else(|| {
            io::Error::new(io::ErrorKind::InvalidInput, format!("{} is not a file path", target.display()))
        })?;
        if target.is_dir() {
            return Err(io::Error::new(io::ErrorKind::IsADirectory, format!("{} is a directory", target.display())));
        }
        let temp = dir.join(format!(".{}.tmp-{}", name.to_string_lossy(), std::process::id()));
        let file = File::create(&temp)
            .map_err(|e| io::Error::new(e.kind(), format!("cannot create {}: {e}", temp.display())))?;
        unfinished().push(temp.clone());
        Ok(Self { target: target.to_path_buf(), temp, writer: Some(BufWriter::with_capacity(1 << 16, file)) })
    }

    /// The final path.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// The temporary path.
    pub fn temp_path(&self) -> &Path {
        &self.temp
    }

    /// The writer.
    pub fn writer(&mut self) -> &mut BufWriter<File> {
        self.writer.as_mut().expect("writer is present until commit")
    }

    /// Flushes, syncs and renames onto the target. On any error the temporary file is
    /// removed and the target left as it was.
    pub fn commit(mut self) -> io::Result<()> {
        let w = self.writer.take().expect("commit once");
        let r = (|| {
            let file = w.into_inner().map_err(|e| e.into_error())?;
            file.sync_all()?;
            drop(file);
            fs::rename(&self.temp, &self.target).map_err(|e| {
                io::Error::new(
                    e.kind(),
                    format!("cannot move {} to {}: {e}", self.temp.display(), self.target.display()),
                )
            })
        })();
        if r.is_err() {
            let _ = fs::remove_file(&self.temp);
        }
        forget(&self.temp);
        r
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.writer().write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.writer().flush()
    }
}

/// The `mcap` crate's writer (sweep files) seeks back to fill in each chunk's header; the
/// buffer is flushed first.
impl Seek for AtomicFile {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.writer().seek(pos)
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.writer.take().is_some() {
            let _ = fs::remove_file(&self.temp);
            forget(&self.temp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commit_renames_and_drop_cleans_up() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.csv");
        let mut f = AtomicFile::create(&target).unwrap();
        f.write_all(b"a,b\n").unwrap();
        assert!(!target.exists());
        f.commit().unwrap();
        assert_eq!(fs::read(&target).unwrap(), b"a,b\n");

        let other = dir.path().join("gone.csv");
        let mut f = AtomicFile::create(&other).unwrap();
        f.write_all(b"x").unwrap();
        let temp = f.temp_path().to_path_buf();
        drop(f);
        assert!(!other.exists() && !temp.exists());
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn temporary_files_are_listed_until_committed_or_dropped() {
        // (`remove_unfinished` itself is tested end to end with a double Ctrl-C in
        // tests/mcap.rs: here it would delete other tests' files.)
        let dir = tempfile::tempdir().unwrap();
        let listed = |p: &Path| unfinished().iter().any(|q| q == p);
        let a = AtomicFile::create(&dir.path().join("a.mcap")).unwrap();
        let mut b = AtomicFile::create(&dir.path().join("b.csv")).unwrap();
        b.write_all(b"x").unwrap();
        let (ta, tb) = (a.temp_path().to_path_buf(), b.temp_path().to_path_buf());
        assert!(listed(&ta) && listed(&tb));
        drop(a);
        assert!(!listed(&ta) && !ta.exists());
        b.commit().unwrap();
        assert!(!listed(&tb) && !tb.exists());
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn seeks_back_and_overwrites() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.bin");
        let mut f = AtomicFile::create(&target).unwrap();
        f.write_all(b"0000abcd").unwrap();
        assert_eq!(f.stream_position().unwrap(), 8);
        f.seek(SeekFrom::Start(2)).unwrap();
        f.write_all(b"xy").unwrap();
        assert_eq!(f.seek(SeekFrom::End(0)).unwrap(), 8);
        f.write_all(b"!").unwrap();
        f.commit().unwrap();
        assert_eq!(fs::read(&target).unwrap(), b"00xyabcd!");
    }

    #[test]
    fn refuses_directories_and_missing_folders() {
        let dir = tempfile::tempdir().unwrap();
        assert!(AtomicFile::create(dir.path()).is_err());
        assert!(AtomicFile::create(&dir.path().join("no/such/dir/x.csv")).is_err());
    }
}
