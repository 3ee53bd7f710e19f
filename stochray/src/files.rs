//! The file system, carefully: every input is opened by [`open_input`] (regular
//! files only, so a FIFO or a device never blocks or streams forever), every
//! output is checked by [`check_outputs`] before any work (its folder exists and
//! takes a new file, and it is neither an input nor another output of the same
//! command), and temporaries that a killed run left beside an output are
//! removed by [`remove_stale_temporaries`].

use std::fs::{self, File, OpenOptions};
use std::io::{self, Read};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// Opens `path` for reading if it is a regular file (or a link to one). The
/// type is checked before the open, and again on the open file: the open
/// itself never waits (`O_NONBLOCK`), should a FIFO replace the file between
/// the two.
pub fn open_input(path: &Path) -> io::Result<File> {
    refuse_irregular(&fs::metadata(path)?)?;
    let mut options = OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        // No effect on the reads of a regular file.
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path)?;
    refuse_irregular(&file.metadata()?)?;
    Ok(file)
}

fn refuse_irregular(metadata: &fs::Metadata) -> io::Result<()> {
    let kind = metadata.file_type();
    let what = if kind.is_file() {
        return Ok(());
    } else if kind.is_dir() {
        "it is a folder"
    } else {
        special_kind(&kind)
    };
    Err(io::Error::new(io::ErrorKind::InvalidInput, what))
}

#[cfg(unix)]
fn special_kind(kind: &fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if kind.is_fifo() {
        "it is a FIFO (named pipe), not a regular file"
    } else if kind.is_socket() {
        "it is a socket, not a regular file"
    } else if kind.is_char_device() || kind.is_block_device() {
        "it is a device, not a regular file"
    } else {
        "it is not a regular file"
    }
}

#[cfg(not(unix))]
fn special_kind(_: &fs::FileType) -> &'static str {
    "it is not a regular file"
}

/// Reads a whole input file (scene, include, texture, height field, colour
/// map, film) through [`open_input`], refusing files longer than `max_bytes`,
/// so that no file name can make us read forever or exhaust memory.
pub fn read_input(path: &Path, max_bytes: u64) -> io::Result<Vec<u8>> {
    let file = open_input(path)?;
    let length = file.metadata()?.len();
    let too_large = |length: String| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("the file is too large ({length} bytes; at most {max_bytes})"),
        )
    };
    if length > max_bytes {
        return Err(too_large(length.to_string()));
    }
    let mut bytes = Vec::with_capacity(length as usize);
    // `take`: a file that grows while we read it still stops at the limit.
    file.take(max_bytes + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_large(format!("more than {max_bytes}")));
    }
    Ok(bytes)
}

/// An I/O error as a user reads it: "no such file" rather than
/// "No such file or directory (os error 2)".
pub fn io_message(error: &io::Error) -> String {
    match error.kind() {
        io::ErrorKind::NotFound => "no such file".to_string(),
        io::ErrorKind::PermissionDenied => "permission denied".to_string(),
        _ => without_os_error_number(&error.to_string()),
    }
}

/// `text` without the " (os error 28)" a wrapped I/O error's message carries
/// (an encoder's error that was a full disk, say).
pub fn without_os_error_number(text: &str) -> String {
    let Some(start) = text.find(" (os error ") else {
        return text.to_owned();
    };
    let rest = &text[start + 1..];
    match rest.find(')') {
        Some(end) => format!("{}{}", &text[..start], &rest[end + 1..]),
        None => text.to_owned(),
    }
}

/// A file as the file system knows it: the canonical path (of its folder, if
/// it does not exist yet) and, where it exists, its device and inode, so that
/// two names of one file (a link, `./x`, `../d/x`) compare equal.
#[derive(Clone, Debug)]
pub struct FileIdentity {
    pub path: PathBuf,
    canonical: PathBuf,
    inode: Option<(u64, u64)>,
}

impl FileIdentity {
    /// The identity of `path`, or why its folder does not exist.
    pub fn of(path: &Path) -> io::Result<FileIdentity> {
        let canonical = match fs::canonicalize(path) {
            Ok(canonical) => canonical,
            Err(_) => {
                let folder = match path.parent() {
                    Some(p) if !p.as_os_str().is_empty() => p,
                    _ => Path::new("."),
                };
                let name = path.file_name().ok_or_else(|| {
                    io::Error::new(io::ErrorKind::InvalidInput, "it names no file")
                })?;
                fs::canonicalize(folder)?.join(name)
            }
        };
        Ok(FileIdentity {
            path: path.to_path_buf(),
            inode: inode_of(&canonical),
            canonical,
        })
    }

    /// The canonical path: of the file, through any link, or of its folder
    /// joined with its name.
    pub fn canonical(&self) -> &Path {
        &self.canonical
    }

    pub fn same_file(&self, other: &FileIdentity) -> bool {
        self.canonical == other.canonical
            || matches!((self.inode, other.inode), (Some(a), Some(b)) if a == b)
    }
}

#[cfg(unix)]
fn inode_of(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

#[cfg(not(unix))]
fn inode_of(_: &Path) -> Option<(u64, u64)> {
    None
}

/// A file a command reads or writes, and what it is to the command ("the
/// scene", "the checkpoint"), for messages.
#[derive(Clone, Debug)]
pub struct Role {
    pub what: String,
    pub path: PathBuf,
}

impl Role {
    pub fn new(what: impl Into<String>, path: impl Into<PathBuf>) -> Role {
        Role {
            what: what.into(),
            path: path.into(),
        }
    }
}

/// Refuses, as a usage error and before any work, outputs that would write
/// over an input or over each other, and outputs whose folder is missing or
/// not writable. `inputs` are files already read (or about to be); a file
/// that is both an input and an output on purpose (the checkpoint a render
/// resumes from) is listed as an output only.
pub fn check_outputs(inputs: &[Role], outputs: &[Role]) -> Result<()> {
    let mut written: Vec<(FileIdentity, &Role)> = Vec::with_capacity(outputs.len());
    for output in outputs {
        let identity = writable_identity(&output.path)?;
        if let Some((_, earlier)) = written.iter().find(|(id, _)| id.same_file(&identity)) {
            return Err(Error::Usage(format!(
                "{} {} and {} {} are the same file; one would overwrite the other",
                earlier.what,
                earlier.path.display(),
                output.what,
                output.path.display()
            )));
        }
        written.push((identity, output));
    }
    for input in inputs {
        // An input that cannot be found was not read: nothing to protect.
        let Ok(identity) = FileIdentity::of(&input.path) else {
            continue;
        };
        if let Some((_, output)) = written.iter().find(|(id, _)| id.same_file(&identity)) {
            return Err(Error::Usage(format!(
                "{} {} would be written over {} {}; choose another output file",
                output.what,
                output.path.display(),
                input.what,
                input.path.display()
            )));
        }
    }
    Ok(())
}

/// The identity of an output, once its folder is known to exist and to be a
/// writable folder, and the output itself not to be a folder.
fn writable_identity(path: &Path) -> Result<FileIdentity> {
    let refuse = |why: &str| Error::Usage(format!("cannot write {}: {why}", path.display()));
    // `out.png/` and `out.png/.` name a folder: the final rename would fail
    // after the work (the path's own parts drop a trailing `.`, so the bytes
    // are looked at).
    let bytes = path.as_os_str().as_encoded_bytes();
    let last_part = bytes.rsplit(|&b| b == b'/').next().unwrap_or(bytes);
    if matches!(last_part, b"" | b"." | b"..") {
        return Err(refuse("a name ending in '/', '/.' or '/..' is a folder"));
    }
    if path
        .file_name()
        .is_some_and(|name| name.len() > MAX_FILE_NAME_BYTES)
    {
        return Err(refuse(&format!(
            "the file name is longer than {MAX_FILE_NAME_BYTES} bytes"
        )));
    }
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    match fs::metadata(folder) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => return Err(refuse(&format!("{} is not a folder", folder.display()))),
        Err(_) => return Err(refuse(&format!("no folder {}", folder.display()))),
    }
    match fs::metadata(path) {
        Ok(m) if m.is_dir() => return Err(refuse("it is a folder")),
        // A device, FIFO or socket (perhaps behind a link) is no image file,
        // and the write's final rename would replace it.
        Ok(m) if !m.is_file() => return Err(refuse(special_kind(&m.file_type()))),
        _ => {}
    }
    refuse_read_only(path)?;
    refuse_shared_folder_traps(path)?;
    probe_folder(path).map_err(|e| {
        refuse(&format!(
            "no file can be created in the folder {} ({})",
            folder.display(),
            io_message(&e)
        ))
    })?;
    FileIdentity::of(path).map_err(|e| refuse(&io_message(&e)))
}

/// Creates and removes the temporary a write of `path` would fill, so that a
/// folder no file can be created in is found before the work, not after it.
/// Asking (`access`) is not enough: root is told yes for `/proc` and
/// `/sys`, where creating a file then fails.
fn probe_folder(path: &Path) -> io::Result<()> {
    use std::sync::atomic::{AtomicU32, Ordering};
    // Numbers the writes themselves do not reach (they count from 0), so a
    // probe never meets a temporary being written.
    static PROBES: AtomicU32 = AtomicU32::new(1 << 31);
    let mut options = OpenOptions::new();
    options.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.mode(0o600);
    }
    loop {
        let probe = temporary_beside(path, PROBES.fetch_add(1, Ordering::Relaxed));
        let listed = TemporaryInProgress::new(&probe);
        match options.open(&probe) {
            Ok(file) => {
                drop(file);
                let removed = fs::remove_file(&probe);
                drop(listed);
                return removed;
            }
            // Another thread's probe, or one a killed run left: the next number.
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
}

/// The temporary a write of `path` fills before renaming it over `path`:
/// `.NAME.PID.N.tmp` in the same folder (so the rename stays on one file
/// system), `N` counting this process's writes.
pub fn temporary_beside(path: &Path, unique: u32) -> PathBuf {
    let name = temporary_name(path, std::process::id(), unique);
    match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent.join(name),
        _ => PathBuf::from(name),
    }
}

/// The longest file name most file systems take (Linux's `NAME_MAX`).
const MAX_FILE_NAME_BYTES: usize = 255;

/// The part of an output's name its temporaries begin with: the name, cut so
/// that `.NAME.PID.N.tmp` (up to 27 more bytes) stays a legal file name.
fn temporary_stem(path: &Path) -> Option<String> {
    let mut name = path.file_name()?.to_string_lossy().into_owned();
    let mut end = name.len().min(MAX_FILE_NAME_BYTES - 27);
    while !name.is_char_boundary(end) {
        end -= 1;
    }
    name.truncate(end);
    Some(name)
}

fn temporary_name(path: &Path, pid: u32, unique: u32) -> String {
    let name = temporary_stem(path).unwrap_or_else(|| "image".to_owned());
    format!(".{name}.{pid}.{unique}.tmp")
}

/// Removes the temporaries of writes of `path` whose process is gone (a run
/// killed while writing): `.NAME.PID.N.tmp` beside it, with no process PID.
/// Returns how many were removed. Files of running processes, files of other
/// users, `inputs` of the command (a scene or texture may have any name,
/// that one too) and any other file are left alone.
pub fn remove_stale_temporaries(path: &Path, inputs: &[Role]) -> usize {
    let Some(name) = temporary_stem(path) else {
        return 0;
    };
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let Ok(entries) = fs::read_dir(folder) else {
        return 0;
    };
    let prefix = format!(".{name}.");
    let mut removed = 0;
    for entry in entries.flatten() {
        let file_name = entry.file_name().to_string_lossy().into_owned();
        let Some(middle) = file_name
            .strip_prefix(&prefix)
            .and_then(|rest| rest.strip_suffix(".tmp"))
        else {
            continue;
        };
        let Some((pid, unique)) = middle.split_once('.') else {
            continue;
        };
        let (Ok(pid), Ok(_)) = (pid.parse::<u32>(), unique.parse::<u32>()) else {
            continue;
        };
        let is_regular = entry.file_type().is_ok_and(|t| t.is_file());
        if !is_regular || process_is_alive(pid) || !is_own_file(&entry) {
            continue;
        }
        let candidate = entry.path();
        if is_one_of(&candidate, inputs) {
            continue;
        }
        if fs::remove_file(&candidate).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// Whether `path` is one of the files `roles` name, under any name.
fn is_one_of(path: &Path, roles: &[Role]) -> bool {
    let Ok(identity) = FileIdentity::of(path) else {
        return false;
    };
    roles
        .iter()
        .any(|role| FileIdentity::of(&role.path).is_ok_and(|other| other.same_file(&identity)))
}

/// Whether the folder entry belongs to the user running us: a temporary we
/// left is ours, a file of another user's is not ours to remove.
#[cfg(unix)]
fn is_own_file(entry: &fs::DirEntry) -> bool {
    use std::os::unix::fs::MetadataExt;
    // SAFETY: geteuid has no preconditions and cannot fail.
    let user = unsafe { libc::geteuid() };
    entry.metadata().is_ok_and(|m| m.uid() == user)
}

#[cfg(not(unix))]
fn is_own_file(_: &fs::DirEntry) -> bool {
    true
}

/// `.NAME.lock` beside a file, locked (`flock`) while one process works on
/// the file; see [`lock_beside`]. Removed when dropped, and by a signal that
/// ends the process (it is listed with the temporaries in progress); the
/// kernel lets go of the lock itself however the process ends, so a lock
/// file a killed run left holds up nobody.
pub struct FileLock {
    _listed: TemporaryInProgress,
    path: PathBuf,
    _file: File,
}

impl Drop for FileLock {
    /// Removed while still locked, so that no one locks a file on its way out.
    fn drop(&mut self) {
        let _ = fs::remove_file(&self.path);
    }
}

/// Why [`lock_beside`] took no lock.
#[derive(Debug)]
pub enum LockRefused {
    /// Another process holds the lock file.
    Held(PathBuf),
    /// The lock file's name is taken by something no lock may be: a symbolic
    /// link (followed, it would create or lock a file elsewhere, perhaps one
    /// of another user's choosing), a hard link to another file, or no
    /// regular file at all.
    Unsafe { lock: PathBuf, why: &'static str },
    /// The lock file is another user's, and this user may not even read it,
    /// so cannot tell whether their render holds it (a lock file of an
    /// older stochray, made for its owner alone).
    Foreign { lock: PathBuf, owner: u32 },
}

/// Takes the lock of `path` for this process: `Ok(None)` where no lock file
/// can be made there (let the checks of the outputs say why), `Err` with the
/// lock file's name where another process holds it or where its name holds
/// a link or a special file. The lock file is never followed through a
/// symbolic link (`O_NOFOLLOW`) and never written to.
#[cfg(unix)]
pub fn lock_beside(path: &Path) -> std::result::Result<Option<FileLock>, LockRefused> {
    use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
    use std::os::unix::io::AsRawFd;
    // Beside the file itself, whichever name (a link, `./x`) leads to it.
    let Ok(identity) = FileIdentity::of(path) else {
        return Ok(None);
    };
    let Some(name) = identity.canonical().file_name() else {
        return Ok(None);
    };
    let lock = identity
        .canonical()
        .with_file_name(format!(".{}.lock", name.to_string_lossy()));
    let refuse = |lock: &Path, why| {
        Err(LockRefused::Unsafe {
            lock: lock.to_path_buf(),
            why,
        })
    };
    // A FIFO or a device planted there neither blocks the open nor is
    // opened as what it is (refused below).
    let flags = libc::O_NOFOLLOW | libc::O_NONBLOCK;
    loop {
        let opened = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            // Another's lock file holds nothing to keep, but is not ours to empty.
            .truncate(false)
            // Readable by all: another user's render of the same checkpoint
            // in a shared folder locks it through a read-only descriptor
            // (flock needs no more), where one it cannot open went unlocked.
            .mode(0o644)
            .custom_flags(flags)
            .open(&lock)
            .or_else(|e| match e.kind() {
                io::ErrorKind::PermissionDenied => OpenOptions::new()
                    .read(true)
                    .custom_flags(flags)
                    .open(&lock),
                _ => Err(e),
            });
        let file = match opened {
            Ok(file) => file,
            Err(e) if e.raw_os_error() == Some(libc::ELOOP) => {
                return refuse(&lock, "it is a symbolic link");
            }
            Err(e) if e.kind() == io::ErrorKind::PermissionDenied => {
                return match fs::symlink_metadata(&lock) {
                    Ok(there) => Err(LockRefused::Foreign {
                        lock,
                        owner: there.uid(),
                    }),
                    // Not there: the folder takes no new file (the checks
                    // of the outputs say so).
                    Err(_) => Ok(None),
                };
            }
            Err(_) => return Ok(None),
        };
        let Ok(held) = file.metadata() else {
            return Ok(None);
        };
        if !held.is_file() {
            return refuse(&lock, "it is not a regular file");
        }
        if held.nlink() > 1 {
            return refuse(&lock, "it is a hard link to another file");
        }
        // SAFETY: the descriptor is the open file's, alive for the call.
        if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 {
            return match io::Error::last_os_error().kind() {
                io::ErrorKind::WouldBlock => Err(LockRefused::Held(lock)),
                _ => Ok(None),
            };
        }
        // The holder before us may have removed the file between our open
        // and our lock: then we hold a lock nobody else can see.
        let named = fs::symlink_metadata(&lock).map(|m| (m.dev(), m.ino()));
        if named.is_ok_and(|named| named == (held.dev(), held.ino())) {
            // Listed once it is ours: a signal then removes it with the
            // temporaries, never a file another process holds.
            return Ok(Some(FileLock {
                _listed: TemporaryInProgress::new(&lock),
                path: lock,
                _file: file,
            }));
        }
    }
}

#[cfg(not(unix))]
pub fn lock_beside(_: &Path) -> std::result::Result<Option<FileLock>, LockRefused> {
    Ok(None)
}

/// The temporaries this process is filling now, so that a signal that ends
/// it can remove them first (see [`remove_temporaries_in_progress`]).
static IN_PROGRESS: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// A temporary being written, listed in [`IN_PROGRESS`] from before its
/// creation until it is renamed or removed (when this guard is dropped).
pub(crate) struct TemporaryInProgress(PathBuf);

impl TemporaryInProgress {
    pub(crate) fn new(path: &Path) -> TemporaryInProgress {
        in_progress().push(path.to_path_buf());
        TemporaryInProgress(path.to_path_buf())
    }
}

impl Drop for TemporaryInProgress {
    fn drop(&mut self) {
        let mut list = in_progress();
        if let Some(i) = list.iter().position(|p| *p == self.0) {
            list.swap_remove(i);
        }
    }
}

fn in_progress() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    // The list stays whole whatever a panicking writer did.
    IN_PROGRESS.lock().unwrap_or_else(|e| e.into_inner())
}

/// Removes the temporaries this process is writing: called when a signal
/// ends it mid-write, so that nothing half-written is left beside an output
/// (the output itself is only ever replaced whole). Returns how many went.
pub fn remove_temporaries_in_progress() -> usize {
    in_progress()
        .iter()
        .filter(|path| fs::remove_file(path).is_ok())
        .count()
}

/// Refuses to write `path` where the file system would let another user
/// choose what is written over: a symbolic link of another user's in a
/// shared folder (sticky and world-writable, like `/tmp`), which a write
/// through it would follow to a file of theirs choosing (the rule of Linux's
/// `fs.protected_symlinks`, which our own resolving of the link would
/// bypass); and, for a user other than root, another user's file in such a
/// folder, which the final rename could not replace (found after the work).
#[cfg(unix)]
pub fn refuse_shared_folder_traps(path: &Path) -> Result<()> {
    use std::os::unix::fs::MetadataExt;
    let Ok(entry) = fs::symlink_metadata(path) else {
        return Ok(());
    };
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let Ok(folder) = fs::metadata(folder) else {
        return Ok(());
    };
    let shared = folder.mode() & 0o1002 == 0o1002;
    // SAFETY: geteuid has no preconditions and cannot fail.
    let user = unsafe { libc::geteuid() };
    if !shared || entry.uid() == user || entry.uid() == folder.uid() {
        return Ok(());
    }
    let refuse = |why: &str| {
        Err(Error::Usage(format!(
            "cannot write {}: {why}; choose another output file",
            path.display()
        )))
    };
    if entry.file_type().is_symlink() {
        return refuse(
            "it is a symbolic link of another user's in a shared (sticky) folder, \
             which stochray does not write through",
        );
    }
    if user != 0 && folder.uid() != user {
        return refuse(
            "it is another user's file in a shared (sticky) folder, which only they may replace",
        );
    }
    Ok(())
}

#[cfg(not(unix))]
pub fn refuse_shared_folder_traps(_: &Path) -> Result<()> {
    Ok(())
}

/// Refuses to replace `path` if it is a file nobody may write (mode 444):
/// the rename that replaces an output ignores the file's own permissions,
/// so a file made read-only to keep it would be lost without a word.
pub fn refuse_read_only(path: &Path) -> Result<()> {
    match fs::metadata(path) {
        Ok(m) if m.is_file() && m.permissions().readonly() => Err(Error::Usage(format!(
            "cannot write {}: the file is read-only (make it writable to replace it, or choose another output file)",
            path.display()
        ))),
        _ => Ok(()),
    }
}

#[cfg(unix)]
fn process_is_alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    let Ok(pid) = libc::pid_t::try_from(pid) else {
        return false;
    };
    if pid <= 0 {
        return false;
    }
    // SAFETY: signal 0 only asks whether the process exists.
    let result = unsafe { libc::kill(pid, 0) };
    result == 0 || io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}

#[cfg(not(unix))]
fn process_is_alive(_: u32) -> bool {
    // Without a way to ask, keep every temporary.
    true
}

/// The process's address-space limit (`ulimit -v`), if it has one.
#[cfg(unix)]
pub fn address_space_limit() -> Option<u64> {
    let mut limit = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: `limit` is a valid rlimit for the call to fill.
    let ok = unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut limit) } == 0;
    (ok && limit.rlim_cur != libc::RLIM_INFINITY).then_some(limit.rlim_cur)
}

#[cfg(not(unix))]
pub fn address_space_limit() -> Option<u64> {
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Scratch(PathBuf);

    impl Scratch {
        fn new(label: &str) -> Scratch {
            let dir =
                std::env::temp_dir().join(format!("stochray-files-{label}-{}", std::process::id()));
            let _ = fs::remove_dir_all(&dir);
            fs::create_dir_all(&dir).unwrap();
            Scratch(dir)
        }

        fn file(&self, name: &str) -> PathBuf {
            let path = self.0.join(name);
            fs::write(&path, b"x").unwrap();
            path
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = fs::remove_dir_all(&self.0);
        }
    }

    #[cfg(unix)]
    #[test]
    fn a_fifo_is_refused_without_waiting_for_a_writer() {
        let scratch = Scratch::new("fifo");
        let fifo = scratch.0.join("pipe");
        let name = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: a valid path string.
        assert_eq!(unsafe { libc::mkfifo(name.as_ptr(), 0o644) }, 0);
        let error = read_input(&fifo, 100).unwrap_err();
        assert!(error.to_string().contains("FIFO"), "{error}");
        let error = read_input(Path::new("/dev/null"), 100).unwrap_err();
        assert!(error.to_string().contains("device"), "{error}");
        let error = read_input(&scratch.0, 100).unwrap_err();
        assert!(error.to_string().contains("folder"), "{error}");
        assert_eq!(read_input(&scratch.file("a"), 100).unwrap(), b"x");
    }

    #[test]
    fn two_names_of_one_file_are_the_same_output() {
        let scratch = Scratch::new("names");
        let scene = scratch.file("s.png");
        let other = scratch.0.join("sub/../s.png");
        fs::create_dir(scratch.0.join("sub")).unwrap();
        let inputs = [Role::new("the scene", &scene)];
        let error = check_outputs(&inputs, &[Role::new("the output", &other)]).unwrap_err();
        assert!(error.is_bad_input() && error.to_string().contains("the scene"));
        let twice = [
            Role::new("the output", scratch.0.join("o.exr")),
            Role::new("the checkpoint", scratch.0.join("./o.exr")),
        ];
        let error = check_outputs(&[], &twice).unwrap_err();
        assert!(error.to_string().contains("same file"), "{error}");
        #[cfg(unix)]
        {
            let link = scratch.0.join("link.png");
            std::os::unix::fs::symlink(&scene, &link).unwrap();
            assert!(check_outputs(&inputs, &[Role::new("the output", &link)]).is_err());
            let hard = scratch.0.join("hard.png");
            fs::hard_link(&scene, &hard).unwrap();
            assert!(check_outputs(&inputs, &[Role::new("the output", &hard)]).is_err());
        }
        let fine = [Role::new("the output", scratch.0.join("out.png"))];
        check_outputs(&inputs, &fine).unwrap();
    }

    #[test]
    fn an_output_in_a_missing_folder_is_refused_before_work() {
        let scratch = Scratch::new("folder");
        let missing = scratch.0.join("no-such-dir/x.png");
        let error = check_outputs(&[], &[Role::new("the output", &missing)]).unwrap_err();
        assert!(error.to_string().contains("no folder"), "{error}");
        let folder = [Role::new("the output", &scratch.0)];
        assert!(check_outputs(&[], &folder).is_err());
    }

    #[test]
    fn only_temporaries_of_dead_processes_are_removed() {
        let scratch = Scratch::new("stale");
        let output = scratch.0.join("out.png");
        // No process has the largest pid.
        let dead = scratch.file(&temporary_name(&output, i32::MAX as u32, 3));
        let ours = scratch.file(&temporary_name(&output, std::process::id(), 0));
        let unrelated = scratch.file(".out.png.notes.tmp");
        let other_output = scratch.file(&temporary_name(
            &scratch.0.join("other.png"),
            i32::MAX as u32,
            0,
        ));
        assert_eq!(remove_stale_temporaries(&output, &[]), 1);
        assert!(!dead.exists());
        assert!(ours.exists() && unrelated.exists() && other_output.exists());
    }

    #[test]
    fn an_input_named_like_a_stale_temporary_is_not_removed() {
        let scratch = Scratch::new("stale-input");
        let output = scratch.0.join("out.png");
        let scene = scratch.file(&temporary_name(&output, i32::MAX as u32, 0));
        let include = scratch.file(&temporary_name(&output, i32::MAX as u32, 1));
        let texture = scratch.file("tex.png");
        #[cfg(unix)]
        std::os::unix::fs::symlink(
            &texture,
            scratch.0.join(temporary_name(&output, i32::MAX as u32, 2)),
        )
        .unwrap();
        let dead = scratch.file(&temporary_name(&output, i32::MAX as u32, 3));
        let inputs = [
            Role::new("the scene", &scene),
            Role::new(
                "the include file",
                scratch.0.join(".").join(include.file_name().unwrap()),
            ),
            Role::new("the image texture", &texture),
        ];
        assert_eq!(remove_stale_temporaries(&output, &inputs), 1);
        assert!(scene.exists() && include.exists() && texture.exists());
        assert!(!dead.exists());
    }

    /// A lock file's name holding a link or a special file is refused,
    /// never followed (a dangling link would create the file it names) nor
    /// opened as a device; a lock file left by a dead run is taken over, one
    /// held is reported held.
    #[cfg(unix)]
    #[test]
    fn a_lock_file_that_is_a_link_or_special_is_refused_not_followed() {
        let scratch = Scratch::new("lock-traps");
        let checkpoint = scratch.0.join("ck.exr");
        let lock = scratch.0.join(".ck.exr.lock");
        let absent = scratch.0.join("absent");
        let unsafe_why = |result: std::result::Result<Option<FileLock>, LockRefused>| match result {
            Err(LockRefused::Unsafe { why, .. }) => why,
            Err(LockRefused::Held(_) | LockRefused::Foreign { .. }) => panic!("reported held"),
            Ok(_) => panic!("a lock was taken"),
        };
        std::os::unix::fs::symlink(&absent, &lock).unwrap();
        assert_eq!(
            unsafe_why(lock_beside(&checkpoint)),
            "it is a symbolic link"
        );
        assert!(!absent.exists(), "the link was followed");
        fs::remove_file(&lock).unwrap();
        let other = scratch.file("other");
        fs::hard_link(&other, &lock).unwrap();
        assert!(unsafe_why(lock_beside(&checkpoint)).contains("hard link"));
        assert_eq!(fs::read(&other).unwrap(), b"x");
        fs::remove_file(&lock).unwrap();
        let name = std::ffi::CString::new(lock.to_str().unwrap()).unwrap();
        // SAFETY: a valid path string.
        assert_eq!(unsafe { libc::mkfifo(name.as_ptr(), 0o600) }, 0);
        assert!(unsafe_why(lock_beside(&checkpoint)).contains("not a regular file"));
        fs::remove_file(&lock).unwrap();
        fs::write(&lock, b"").unwrap();
        let held = lock_beside(&checkpoint)
            .unwrap()
            .expect("a stale lock file is taken over");
        assert!(matches!(
            lock_beside(&checkpoint),
            Err(LockRefused::Held(_))
        ));
        drop(held);
        assert!(!lock.exists());
    }

    #[test]
    fn a_read_only_file_is_not_replaced() {
        let scratch = Scratch::new("read-only");
        let kept = scratch.file("kept.png");
        let mut permissions = fs::metadata(&kept).unwrap().permissions();
        permissions.set_readonly(true);
        fs::set_permissions(&kept, permissions).unwrap();
        let error = check_outputs(&[], &[Role::new("the output", &kept)]).unwrap_err();
        assert!(
            error.is_bad_input() && error.to_string().contains("read-only"),
            "{error}"
        );
        check_outputs(&[], &[Role::new("the output", scratch.file("free.png"))]).unwrap();
    }

    #[test]
    fn temporaries_in_progress_are_listed_until_done() {
        let scratch = Scratch::new("in-progress");
        let temporary = scratch.file(".x.png.1.0.tmp");
        let guard = TemporaryInProgress::new(&temporary);
        assert!(in_progress().contains(&temporary));
        drop(guard);
        assert!(!in_progress().contains(&temporary));
        // Removing them all would take other tests' temporaries too: the
        // removal is tested through a signal, in the command line's tests.
    }

    /// `/proc` and `/sys` pass `access(W_OK)` for root, yet take no new file:
    /// such an output failed after the render. A folder that takes files
    /// keeps none of the probe's.
    #[cfg(target_os = "linux")]
    #[test]
    fn a_folder_that_takes_no_new_file_is_refused_before_work() {
        for folder in ["/proc", "/sys"] {
            let output = [Role::new("the output", Path::new(folder).join("x.png"))];
            let error = check_outputs(&[], &output).unwrap_err();
            assert!(
                error.is_bad_input() && error.to_string().contains("no file can be created"),
                "{error}"
            );
        }
        let scratch = Scratch::new("probe");
        check_outputs(&[], &[Role::new("the output", scratch.0.join("o.png"))]).unwrap();
        let left: Vec<_> = fs::read_dir(&scratch.0).unwrap().flatten().collect();
        assert!(left.is_empty(), "{left:?}");
    }

    #[test]
    fn outputs_the_file_system_cannot_create_are_refused_before_work() {
        let scratch = Scratch::new("unwritable");
        for (name, why) in [
            ("out.png/".to_owned(), "ending in '/'"),
            // Rendered, then failed: the path's parts drop the last `.`.
            ("out.png/.".to_owned(), "'/.'"),
            ("out.png/./.".to_owned(), "'/.'"),
            (format!("{}.png", "a".repeat(252)), "longer than 255 bytes"),
        ] {
            let output = [Role::new("the output", scratch.0.join(&name))];
            let error = check_outputs(&[], &output).unwrap_err();
            assert!(error.to_string().contains(why), "{error}");
        }
        // 255 bytes is a legal name, and so must its temporary be (the name is
        // cut for it between characters: byte 228 falls inside an 'é').
        let longest = scratch.0.join(format!("a{}.png", "é".repeat(125)));
        check_outputs(&[], &[Role::new("the output", &longest)]).unwrap();
        let temporary = temporary_beside(&longest, u32::MAX);
        fs::write(&temporary, b"x").unwrap();
        fs::remove_file(&temporary).unwrap();
    }

    #[test]
    fn a_long_names_stale_temporaries_are_found() {
        let scratch = Scratch::new("long");
        let output = scratch.0.join(format!("{}.png", "b".repeat(246)));
        let dead = scratch.file(&temporary_name(&output, i32::MAX as u32, 7));
        assert_eq!(remove_stale_temporaries(&output, &[]), 1);
        assert!(!dead.exists());
    }

    #[test]
    fn io_messages_carry_no_os_error_numbers() {
        let error = fs::File::open("/no/such/file/anywhere").unwrap_err();
        assert_eq!(io_message(&error), "no such file");
        assert_eq!(
            without_os_error_number("Format error: No space left on device (os error 28)"),
            "Format error: No space left on device"
        );
        assert_eq!(without_os_error_number("a (os error 5) b"), "a b");
        assert_eq!(
            without_os_error_number("no number (os error"),
            "no number (os error"
        );
    }
}
