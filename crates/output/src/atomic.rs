//! Output files that appear complete or not at all, and targets that are not files.
//!
//! [`AtomicFile::create`] first looks at what the target is:
//!
//! - A **regular file or a new name**: data goes to a temporary file in the target's
//!   folder (missing folders are created), and [`AtomicFile::commit`] flushes, syncs and
//!   puts it under the target name in one step. On Linux the temporary file is unnamed
//!   (`O_TMPFILE`): it has no name until the commit links it, so a process killed with
//!   SIGKILL leaves nothing behind. Where the file system refuses `O_TMPFILE`, a hidden
//!   named temporary `.sedof-PID-N.NAME` is used; a later [`AtomicFile::create`] in the
//!   same folder removes those whose process `PID` is gone.
//! - A **character device, FIFO or socket** (`/dev/null`, a named pipe): written straight
//!   through, never replaced; no atomicity is claimed.
//! - A link to one of this process's open descriptors (`/dev/stdout`, `/dev/fd/1`,
//!   `/proc/self/fd/1`): written to that descriptor, whatever it is.
//!
//! A symbolic link to a regular file is followed: the file it points to is replaced and
//! the link stays. Errors name no temporary file: the caller prefixes the path the user
//! gave.
//!
//! Committing an unnamed file: `linkat` cannot replace an existing name, so the file is
//! linked under the target name when that name is free, else under a fresh temporary
//! name that is then renamed over the target (the only moment a named temporary exists,
//! and it carries the PID like the fallback's names). The link goes through
//! `/proc/self/fd/N` (works for any user while /proc is mounted), else through
//! `AT_EMPTY_PATH` (needs CAP_DAC_READ_SEARCH); when both fail the data is copied into a
//! named temporary.
//!
//! Every named temporary file sits in a process-wide list until it is committed or
//! dropped, so that a process that must end at once (a second Ctrl-C) can remove them
//! with [`remove_unfinished`].

use std::ffi::OsStr;
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::os::fd::{AsFd, AsRawFd, BorrowedFd};
use std::os::unix::fs::{OpenOptionsExt, PermissionsExt};
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// Named temporary files not yet committed or dropped.
static UNFINISHED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Tells apart the temporary names of one process.
static SEQUENCE: AtomicU64 = AtomicU64::new(0);

/// The prefix of every named temporary file (`.sedof-PID-N.NAME`).
pub const TEMP_PREFIX: &str = ".sedof-";

fn unfinished() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    UNFINISHED.lock().unwrap_or_else(|e| e.into_inner())
}

fn forget(temp: &Path) {
    let mut list = unfinished();
    if let Some(i) = list.iter().position(|p| p == temp) {
        list.swap_remove(i);
    }
}

/// Removes every named temporary file of this process that is still being written, and
/// returns how many there were. For a process about to exit without unwinding (the
/// files' owners will not run their cleanup).
pub fn remove_unfinished() -> usize {
    let list = std::mem::take(&mut *unfinished());
    for p in &list {
        let _ = fs::remove_file(p);
    }
    list.len()
}

/// How the data reaches the target.
#[derive(Debug)]
enum Mode {
    /// An `O_TMPFILE` file in `dir`, linked at commit.
    Unnamed { dir: PathBuf, name: std::ffi::OsString },
    /// A named temporary beside the target, renamed at commit.
    Named { temp: PathBuf },
    /// Written straight to a non-regular target or an open descriptor.
    Direct,
}

/// Where the data ends up: the final path (links followed) and how.
#[derive(Debug)]
pub struct AtomicFile {
    /// The path as given.
    target: PathBuf,
    /// The regular file that is written (the target with symbolic links followed).
    resolved: PathBuf,
    mode: Mode,
    /// Permission bits to give the new file (those of the file it replaces).
    keep_mode: Option<u32>,
    writer: Option<BufWriter<File>>,
}

/// What a path names once symbolic links are followed.
enum Kind {
    /// A descriptor of this process (`/dev/stdout`, `/proc/self/fd/N`).
    Descriptor(i32),
    /// An existing file that is not a regular file (device, FIFO, socket).
    Special(PathBuf),
    /// A regular file (`Some(mode)`) or a free name (`None`), at this path.
    Regular(PathBuf, Option<u32>),
}

/// The descriptor a path names when it is `/dev/fd/N` or `/proc/self/fd/N`.
fn descriptor_of(p: &Path) -> Option<i32> {
    let s = p.to_str()?;
    let own = format!("/proc/{}/fd/", std::process::id());
    let n = s.strip_prefix("/dev/fd/").or_else(|| s.strip_prefix("/proc/self/fd/")).or_else(|| s.strip_prefix(&own))?;
    n.parse().ok()
}

/// Follows symbolic links (at most 40, as the kernel does) and classifies the result.
fn classify(target: &Path) -> io::Result<Kind> {
    let mut p = target.to_path_buf();
    for _ in 0..40 {
        if let Some(fd) = descriptor_of(&p) {
            return Ok(Kind::Descriptor(fd));
        }
        match fs::symlink_metadata(&p) {
            // Missing, or not reachable (a file where a folder should be, no search
            // permission): creating the folder or the file reports it with its path.
            Err(_) => return Ok(Kind::Regular(p, None)),
            Ok(m) if m.file_type().is_symlink() => {
                let to = fs::read_link(&p)?;
                p = if to.is_absolute() { to } else { p.parent().unwrap_or(Path::new("")).join(to) };
            }
            Ok(m) if m.is_dir() => {
                return Err(io::Error::new(io::ErrorKind::IsADirectory, "is a folder, not a file"));
            }
            Ok(m) if m.is_file() => return Ok(Kind::Regular(p, Some(m.permissions().mode() & 0o7777))),
            Ok(_) => return Ok(Kind::Special(p)),
        }
    }
    Err(io::Error::other("too many levels of symbolic links"))
}

/// The descriptor of this process a path leads to (`/dev/stdout` gives 1), following
/// symbolic links; `None` for anything else.
pub fn descriptor_of_path(target: &Path) -> Option<i32> {
    match classify(target) {
        Ok(Kind::Descriptor(fd)) => Some(fd),
        _ => None,
    }
}

/// The folder a file path lies in (`.` for a bare name).
fn folder_of(p: &Path) -> PathBuf {
    match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// A fresh temporary name in `dir` for a file called `name`.
fn temp_name(dir: &Path, name: &OsStr) -> PathBuf {
    let n = SEQUENCE.fetch_add(1, Ordering::Relaxed);
    dir.join(format!("{TEMP_PREFIX}{}-{n}.{}", std::process::id(), name.to_string_lossy()))
}

/// The owning PID of a temporary name, if `name` is one.
fn owner_of(name: &OsStr) -> Option<i32> {
    let rest = name.to_str()?.strip_prefix(TEMP_PREFIX)?;
    let (pid, rest) = rest.split_once('-')?;
    let (seq, _) = rest.split_once('.')?;
    if seq.is_empty() || !seq.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    pid.parse().ok().filter(|p| *p > 0)
}

/// Whether process `pid` exists (`kill(pid, 0)`: permission refused means it does).
fn alive(pid: i32) -> bool {
    // SAFETY: signal 0 only checks that the process exists and may be signalled.
    let r = unsafe { libc::kill(pid, 0) };
    r == 0 || io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
}

/// Removes named temporary files in `dir` whose process is gone, returns how many.
/// A PID reused by an unrelated process keeps its file until that process ends.
pub fn remove_stale(dir: &Path) -> usize {
    let Ok(entries) = fs::read_dir(dir) else { return 0 };
    let me = std::process::id() as i32;
    let mut n = 0;
    for e in entries.flatten() {
        if let Some(pid) = owner_of(&e.file_name()) {
            if pid != me && !alive(pid) && e.file_type().is_ok_and(|t| t.is_file()) && fs::remove_file(e.path()).is_ok()
            {
                n += 1;
            }
        }
    }
    n
}

/// Creates the missing folders above a file.
fn make_folder(dir: &Path) -> io::Result<()> {
    fs::create_dir_all(dir)
        .map_err(|e| io::Error::new(e.kind(), format!("cannot create the folder {}: {e}", dir.display())))
}

/// An unnamed file in `dir`, or `None` where the file system does not offer them.
#[cfg(target_os = "linux")]
fn open_unnamed(dir: &Path) -> io::Result<Option<File>> {
    let r = OpenOptions::new().read(true).write(true).mode(0o666).custom_flags(libc::O_TMPFILE).open(dir);
    match r {
        Ok(f) => Ok(Some(f)),
        Err(e) if matches!(e.raw_os_error(), Some(libc::EOPNOTSUPP | libc::EISDIR | libc::EINVAL)) => Ok(None),
        Err(e) => Err(e),
    }
}

#[cfg(not(target_os = "linux"))]
fn open_unnamed(_dir: &Path) -> io::Result<Option<File>> {
    Ok(None)
}

/// Gives an unnamed file the name `to` (fails with `AlreadyExists` when it is taken).
#[cfg(target_os = "linux")]
fn link_unnamed(file: &File, to: &Path) -> io::Result<()> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let c = |p: &Path| CString::new(p.as_os_str().as_bytes()).map_err(io::Error::other);
    let to = c(to)?;
    let via = c(Path::new(&format!("/proc/self/fd/{}", file.as_raw_fd())))?;
    // SAFETY: valid NUL-terminated paths; AT_FDCWD for both directory arguments.
    let r = unsafe { libc::linkat(libc::AT_FDCWD, via.as_ptr(), libc::AT_FDCWD, to.as_ptr(), libc::AT_SYMLINK_FOLLOW) };
    if r == 0 {
        return Ok(());
    }
    let first = io::Error::last_os_error();
    if first.kind() == io::ErrorKind::AlreadyExists {
        return Err(first);
    }
    let empty = c(Path::new(""))?;
    // SAFETY: as above; AT_EMPTY_PATH links the descriptor itself.
    let r = unsafe { libc::linkat(file.as_raw_fd(), empty.as_ptr(), libc::AT_FDCWD, to.as_ptr(), libc::AT_EMPTY_PATH) };
    if r == 0 {
        Ok(())
    } else {
        Err(first)
    }
}

#[cfg(not(target_os = "linux"))]
fn link_unnamed(_file: &File, _to: &Path) -> io::Result<()> {
    Err(io::Error::from(io::ErrorKind::Unsupported))
}

/// Whether a path has a `..` or is otherwise not a plain file path.
fn file_name(p: &Path) -> io::Result<&OsStr> {
    match p.components().next_back() {
        Some(Component::Normal(n)) => Ok(n),
        _ => Err(io::Error::new(io::ErrorKind::InvalidInput, "is not a file path")),
    }
}

impl AtomicFile {
    /// Prepares `target` for writing (see the module docs for what each kind of target
    /// gets). Missing parent folders are created.
    pub fn create(target: &Path) -> io::Result<Self> {
        Self::create_with(target, true)
    }

    /// As [`AtomicFile::create`]; `unnamed = false` forces a named temporary (the
    /// fallback path, for the tests).
    fn create_with(target: &Path, unnamed: bool) -> io::Result<Self> {
        file_name(target)?;
        let (resolved, keep_mode) = match classify(target)? {
            Kind::Descriptor(fd) => {
                // SAFETY: the descriptor is only borrowed to duplicate it; a closed one
                // fails the duplication (EBADF) before any use.
                let fd = unsafe { BorrowedFd::borrow_raw(fd) };
                let file = File::from(fd.try_clone_to_owned()?);
                return Ok(Self::direct(target, target.to_path_buf(), file));
            }
            Kind::Special(p) => {
                let file = OpenOptions::new().write(true).open(&p)?;
                return Ok(Self::direct(target, p, file));
            }
            Kind::Regular(p, m) => (p, m),
        };
        let dir = folder_of(&resolved);
        make_folder(&dir)?;
        remove_stale(&dir);
        let name = file_name(&resolved)?.to_os_string();
        let cannot = |e: io::Error| io::Error::new(e.kind(), format!("cannot create a file in {}: {e}", dir.display()));
        let (file, mode) = match if unnamed { open_unnamed(&dir).map_err(cannot)? } else { None } {
            Some(f) => (f, Mode::Unnamed { dir, name }),
            None => {
                let temp = temp_name(&dir, &name);
                let f = OpenOptions::new().read(true).write(true).create_new(true).open(&temp).map_err(cannot)?;
                unfinished().push(temp.clone());
                (f, Mode::Named { temp })
            }
        };
        Ok(Self {
            target: target.to_path_buf(),
            resolved,
            mode,
            keep_mode,
            writer: Some(BufWriter::with_capacity(1 << 16, file)),
        })
    }

    /// Standard output (`-` on the command line), written straight through.
    pub fn stdout() -> io::Result<Self> {
        let file = File::from(io::stdout().as_fd().try_clone_to_owned()?);
        Ok(Self::direct(Path::new("-"), PathBuf::from("-"), file))
    }

    fn direct(target: &Path, resolved: PathBuf, file: File) -> Self {
        Self {
            target: target.to_path_buf(),
            resolved,
            mode: Mode::Direct,
            keep_mode: None,
            writer: Some(BufWriter::with_capacity(1 << 16, file)),
        }
    }

    /// The path as given.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Whether the target is written straight through (a device, FIFO, socket or open
    /// descriptor): no temporary file, no atomicity.
    pub fn is_direct(&self) -> bool {
        matches!(self.mode, Mode::Direct)
    }

    /// The named temporary file, if this file has one (the fallback path).
    pub fn temp_path(&self) -> Option<&Path> {
        match &self.mode {
            Mode::Named { temp } => Some(temp),
            _ => None,
        }
    }

    /// The writer.
    pub fn writer(&mut self) -> &mut BufWriter<File> {
        self.writer.as_mut().expect("writer is present until commit")
    }

    /// Flushes, syncs and puts the file under its target name. On any error the
    /// temporary file is removed and the target left as it was.
    pub fn commit(mut self) -> io::Result<()> {
        let w = self.writer.take().expect("commit once");
        let file = w.into_inner().map_err(|e| e.into_error());
        let mut temp = match &self.mode {
            Mode::Named { temp } => Some(temp.clone()),
            _ => None,
        };
        let r = (|| {
            let file = file?;
            if matches!(self.mode, Mode::Direct) {
                return Ok(());
            }
            if let Some(m) = self.keep_mode {
                file.set_permissions(fs::Permissions::from_mode(m))?;
            }
            file.sync_all()?;
            if let Mode::Unnamed { dir, name } = &self.mode {
                if self.keep_mode.is_none() {
                    match link_unnamed(&file, &self.resolved) {
                        Ok(()) => return Ok(()),
                        Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {}
                        Err(e) => return Err(e),
                    }
                }
                let t = temp_name(dir, name);
                unfinished().push(t.clone());
                temp = Some(t.clone());
                if link_unnamed(&file, &t).is_err() {
                    // No way to name the file: copy it into a named temporary.
                    let mut src = file.try_clone()?;
                    src.seek(SeekFrom::Start(0))?;
                    let mut dst = OpenOptions::new().write(true).create_new(true).open(&t)?;
                    io::copy(&mut src, &mut dst)?;
                    if let Some(m) = self.keep_mode {
                        dst.set_permissions(fs::Permissions::from_mode(m))?;
                    }
                    dst.sync_all()?;
                }
            }
            drop(file);
            let temp = temp.as_ref().expect("a named temporary by now");
            fs::rename(temp, &self.resolved)
        })();
        if let Some(t) = &temp {
            if r.is_err() {
                let _ = fs::remove_file(t);
            }
            forget(t);
        }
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
        // An unnamed file vanishes with its descriptor; what went to a direct target
        // stays written.
        if self.writer.take().is_some() {
            if let Mode::Named { temp } = &self.mode {
                let _ = fs::remove_file(temp);
                forget(temp);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::FileTypeExt;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> =
            fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }

    #[test]
    fn commit_puts_the_file_in_place_and_drop_leaves_nothing() {
        for unnamed in [true, false] {
            let dir = tempfile::tempdir().unwrap();
            let target = dir.path().join("out.csv");
            let mut f = AtomicFile::create_with(&target, unnamed).unwrap();
            f.write_all(b"a,b\n").unwrap();
            assert!(!target.exists());
            assert_eq!(f.temp_path().is_some(), !unnamed || cfg!(not(target_os = "linux")));
            f.commit().unwrap();
            assert_eq!(fs::read(&target).unwrap(), b"a,b\n");

            let other = dir.path().join("gone.csv");
            let mut f = AtomicFile::create_with(&other, unnamed).unwrap();
            f.write_all(b"x").unwrap();
            drop(f);
            assert_eq!(names(dir.path()), ["out.csv"], "unnamed = {unnamed}");
        }
    }

    #[test]
    fn an_existing_file_is_replaced_and_keeps_its_permissions() {
        for unnamed in [true, false] {
            let dir = tempfile::tempdir().unwrap();
            let target = dir.path().join("out.csv");
            fs::write(&target, b"old contents, longer than the new").unwrap();
            fs::set_permissions(&target, fs::Permissions::from_mode(0o640)).unwrap();
            let mut f = AtomicFile::create_with(&target, unnamed).unwrap();
            f.write_all(b"new").unwrap();
            assert_eq!(fs::read(&target).unwrap(), b"old contents, longer than the new", "untouched until commit");
            f.commit().unwrap();
            assert_eq!(fs::read(&target).unwrap(), b"new");
            assert_eq!(fs::metadata(&target).unwrap().permissions().mode() & 0o777, 0o640);
            assert_eq!(names(dir.path()), ["out.csv"]);
        }
    }

    #[test]
    fn a_link_to_a_file_is_followed_and_stays_a_link() {
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real.csv");
        fs::write(&real, b"old").unwrap();
        let link = dir.path().join("link.csv");
        std::os::unix::fs::symlink("real.csv", &link).unwrap();
        let mut f = AtomicFile::create(&link).unwrap();
        f.write_all(b"new").unwrap();
        f.commit().unwrap();
        assert!(fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
        assert_eq!(fs::read(&real).unwrap(), b"new");
    }

    #[test]
    fn temporary_files_are_listed_until_committed_or_dropped() {
        // (`remove_unfinished` itself is tested end to end with a double Ctrl-C in
        // tests/mcap.rs: here it would delete other tests' files.)
        let dir = tempfile::tempdir().unwrap();
        let listed = |p: &Path| unfinished().iter().any(|q| q == p);
        let a = AtomicFile::create_with(&dir.path().join("a.mcap"), false).unwrap();
        let mut b = AtomicFile::create_with(&dir.path().join("b.csv"), false).unwrap();
        b.write_all(b"x").unwrap();
        let (ta, tb) = (a.temp_path().unwrap().to_path_buf(), b.temp_path().unwrap().to_path_buf());
        assert!(listed(&ta) && listed(&tb));
        assert_eq!(owner_of(ta.file_name().unwrap()), Some(std::process::id() as i32));
        drop(a);
        assert!(!listed(&ta) && !ta.exists());
        b.commit().unwrap();
        assert!(!listed(&tb) && !tb.exists());
        assert_eq!(names(dir.path()), ["b.csv"]);
    }

    #[test]
    fn stale_temporaries_of_dead_processes_are_removed_by_the_next_write() {
        let dir = tempfile::tempdir().unwrap();
        // A process that has ended: its PID is free (reuse within the test is unlikely,
        // and would only keep the file).
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let stale = dir.path().join(format!("{TEMP_PREFIX}{dead}-0.long.mcap"));
        fs::write(&stale, b"half a run").unwrap();
        // Ours (alive), and files that only look similar: all kept.
        let mine = dir.path().join(format!("{TEMP_PREFIX}{}-99.x.csv", std::process::id()));
        fs::write(&mine, b"").unwrap();
        let alike = dir.path().join(".sedof-notes.txt");
        fs::write(&alike, b"").unwrap();
        let f = AtomicFile::create(&dir.path().join("next.csv")).unwrap();
        f.commit().unwrap();
        assert!(!stale.exists(), "the dead process's temporary is gone");
        assert!(mine.exists() && alike.exists());
        assert_eq!(owner_of(OsStr::new(".sedof-12-3.a.b")), Some(12));
        assert_eq!(owner_of(OsStr::new(".sedof-12-x.a")), None);
        assert_eq!(owner_of(OsStr::new(".sedof-notes.txt")), None);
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
    fn creates_missing_folders_and_refuses_folders() {
        let dir = tempfile::tempdir().unwrap();
        let e = AtomicFile::create(dir.path()).unwrap_err();
        assert!(e.to_string().contains("folder"), "{e}");
        let deep = dir.path().join("no/such/dir/x.csv");
        let mut f = AtomicFile::create(&deep).unwrap();
        f.write_all(b"1").unwrap();
        f.commit().unwrap();
        assert_eq!(fs::read(&deep).unwrap(), b"1");
        // A file where a folder should be: the error names that folder, no temporary.
        fs::write(dir.path().join("plain"), b"").unwrap();
        let e = AtomicFile::create(&dir.path().join("plain/sub/x.csv")).unwrap_err();
        assert!(e.to_string().contains("plain/sub") && !e.to_string().contains(TEMP_PREFIX), "{e}");
    }

    #[test]
    fn devices_are_written_straight_through() {
        // Through a link in a temporary folder: a regression could only replace the link.
        let dir = tempfile::tempdir().unwrap();
        let link = dir.path().join("null");
        std::os::unix::fs::symlink("/dev/null", &link).unwrap();
        let mut f = AtomicFile::create(&link).unwrap();
        assert!(f.is_direct());
        f.write_all(b"gone").unwrap();
        f.commit().unwrap();
        assert!(fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "the link is still a link");
        assert!(fs::metadata(&link).unwrap().file_type().is_char_device(), "and points to the device");
        assert_eq!(names(dir.path()), ["null"]);
        assert_eq!(descriptor_of(Path::new("/proc/self/fd/1")), Some(1));
        assert_eq!(descriptor_of(Path::new("/dev/fd/7")), Some(7));
        assert_eq!(descriptor_of(Path::new("/dev/null")), None);
        assert_eq!(descriptor_of_path(Path::new("/dev/stdout")), Some(1));
        assert_eq!(descriptor_of_path(&link), None);
    }
}
