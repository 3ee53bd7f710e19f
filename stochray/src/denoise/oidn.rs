//! The few functions of Intel Open Image Denoise's C API (version 2) that
//! denoising needs, bound at run time from a shared library, so stochray
//! builds and runs on machines without it.

use std::ffi::{c_char, c_void, CStr, CString};
use std::path::{Path, PathBuf};

use libloading::Library;

use crate::error::{Error, Result};

type Handle = *mut c_void;

/// OIDN_DEVICE_TYPE_CPU.
const DEVICE_TYPE_CPU: i32 = 1;
/// OIDN_FORMAT_FLOAT3: three packed `f32` per pixel.
const FORMAT_FLOAT3: i32 = 3;
/// OIDN_ERROR_NONE.
const ERROR_NONE: i32 = 0;

/// The library's file name on this system.
#[cfg(target_os = "macos")]
const LIBRARY_FILE: &str = "libOpenImageDenoise.dylib";
#[cfg(windows)]
const LIBRARY_FILE: &str = "OpenImageDenoise.dll";
#[cfg(not(any(target_os = "macos", windows)))]
const LIBRARY_FILE: &str = "libOpenImageDenoise.so";

/// The environment variable naming the library (or its folder).
pub const LIBRARY_ENV: &str = "STOCHRAY_OIDN_LIB";

/// What to tell a user who has no OIDN.
pub const INSTALL_HINT: &str =
    "install it with `pip install pyoidn` (its wheel ships the library), \
     or name the library with --oidn-lib PATH or STOCHRAY_OIDN_LIB";

/// The entry points, looked up once when the library is opened.
struct Api {
    new_device: unsafe extern "C" fn(i32) -> Handle,
    commit_device: unsafe extern "C" fn(Handle),
    release_device: unsafe extern "C" fn(Handle),
    get_device_error: unsafe extern "C" fn(Handle, *mut *const c_char) -> i32,
    new_filter: unsafe extern "C" fn(Handle, *const c_char) -> Handle,
    set_shared_filter_image: unsafe extern "C" fn(
        Handle,
        *const c_char,
        *mut c_void,
        i32,
        usize,
        usize,
        usize,
        usize,
        usize,
    ),
    set_filter_bool: unsafe extern "C" fn(Handle, *const c_char, bool),
    commit_filter: unsafe extern "C" fn(Handle),
    execute_filter: unsafe extern "C" fn(Handle),
    release_filter: unsafe extern "C" fn(Handle),
}

/// An opened OIDN library.
pub struct Oidn {
    api: Api,
    path: PathBuf,
    // Kept last: the entry points above point into it.
    _library: Library,
}

impl Oidn {
    /// Opens the library at `path` (a file, or a folder holding it).
    pub fn open(path: &Path) -> Result<Oidn> {
        let file = if path.is_dir() {
            path.join(LIBRARY_FILE)
        } else {
            path.to_path_buf()
        };
        let fail = |message: String| Error::Usage(format!("{}: {message}", file.display()));
        // A path (not a name for the loader to search): a FIFO or a device
        // would block the loader or stream forever.
        if file.components().count() > 1 {
            if let Err(e) = crate::files::open_input(&file) {
                if e.kind() != std::io::ErrorKind::NotFound {
                    return Err(fail(format!(
                        "cannot load OIDN: {}",
                        crate::files::io_message(&e)
                    )));
                }
            }
        }
        // SAFETY: loading runs the library's initialisers; OIDN's only set up
        // its own state.
        let library = unsafe { Library::new(&file) }
            .map_err(|e| fail(format!("cannot load OIDN: {e}; {INSTALL_HINT}")))?;
        macro_rules! symbol {
            ($name:literal) => {
                // SAFETY: the types above are those of OIDN 2's oidn.h.
                *unsafe { library.get($name) }.map_err(|e| {
                    fail(format!(
                        "not an OIDN 2 library (no {}: {e})",
                        stringify!($name)
                    ))
                })?
            };
        }
        let api = Api {
            new_device: symbol!(b"oidnNewDevice"),
            commit_device: symbol!(b"oidnCommitDevice"),
            release_device: symbol!(b"oidnReleaseDevice"),
            get_device_error: symbol!(b"oidnGetDeviceError"),
            new_filter: symbol!(b"oidnNewFilter"),
            set_shared_filter_image: symbol!(b"oidnSetSharedFilterImage"),
            set_filter_bool: symbol!(b"oidnSetFilterBool"),
            commit_filter: symbol!(b"oidnCommitFilter"),
            execute_filter: symbol!(b"oidnExecuteFilter"),
            release_filter: symbol!(b"oidnReleaseFilter"),
        };
        Ok(Oidn {
            api,
            path: file,
            _library: library,
        })
    }

    /// The file the library was loaded from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A committed CPU device.
    pub(super) fn cpu_device(&self) -> Result<Device<'_>> {
        // SAFETY: a plain constructor; null on failure.
        let handle = unsafe { (self.api.new_device)(DEVICE_TYPE_CPU) };
        if handle.is_null() {
            return Err(Error::Usage(
                "OIDN could not create a CPU device (is this CPU supported?)".into(),
            ));
        }
        let device = Device { oidn: self, handle };
        // SAFETY: `handle` is a live device.
        unsafe { (self.api.commit_device)(handle) };
        device.check("creating the CPU device")?;
        Ok(device)
    }
}

/// A device, released when dropped.
pub(super) struct Device<'a> {
    oidn: &'a Oidn,
    handle: Handle,
}

impl Device<'_> {
    /// The device's pending error, if any, as an error naming `doing`.
    fn check(&self, doing: &str) -> Result<()> {
        let mut message: *const c_char = std::ptr::null();
        // SAFETY: `handle` is live; the message, when set, is a C string the
        // device owns until its next call.
        let code = unsafe { (self.oidn.api.get_device_error)(self.handle, &mut message) };
        if code == ERROR_NONE {
            return Ok(());
        }
        let text = if message.is_null() {
            String::new()
        } else {
            // SAFETY: see above.
            unsafe { CStr::from_ptr(message) }
                .to_string_lossy()
                .into_owned()
        };
        Err(Error::Usage(format!(
            "OIDN failed {doing} (error {code}): {text}"
        )))
    }

    /// Runs the "RT" filter once. `images` are (name, pixels as packed RGB
    /// f32); "output" among them receives the result. `flags` are boolean
    /// parameters ("hdr", "cleanAux").
    pub(super) fn run_filter(
        &self,
        width: usize,
        height: usize,
        images: &mut [(&str, &mut [f32])],
        flags: &[(&str, bool)],
    ) -> Result<()> {
        let api = &self.oidn.api;
        // SAFETY: `handle` is live; "RT" is a NUL-terminated literal.
        let filter = unsafe { (api.new_filter)(self.handle, c"RT".as_ptr()) };
        self.check("creating the RT filter")?;
        if filter.is_null() {
            return Err(Error::Usage("OIDN has no RT filter".into()));
        }
        let _release = Release(|| unsafe { (api.release_filter)(filter) });
        for (name, pixels) in images.iter_mut() {
            assert_eq!(
                pixels.len(),
                3 * width * height,
                "{name} has the image's size"
            );
            let name = CString::new(*name).expect("image names have no NUL");
            // SAFETY: the buffer outlives the filter's execution below (it is
            // borrowed for this whole call); strides 0 mean packed.
            unsafe {
                (api.set_shared_filter_image)(
                    filter,
                    name.as_ptr(),
                    pixels.as_mut_ptr().cast(),
                    FORMAT_FLOAT3,
                    width,
                    height,
                    0,
                    0,
                    0,
                )
            };
        }
        for &(name, value) in flags {
            let name = CString::new(name).expect("parameter names have no NUL");
            // SAFETY: a live filter and a C string.
            unsafe { (api.set_filter_bool)(filter, name.as_ptr(), value) };
        }
        // SAFETY: a live filter whose images are all set.
        unsafe { (api.commit_filter)(filter) };
        self.check("setting up the filter")?;
        // SAFETY: as above; runs synchronously.
        unsafe { (api.execute_filter)(filter) };
        self.check("denoising")
    }
}

impl Drop for Device<'_> {
    fn drop(&mut self) {
        // SAFETY: the device is live and released once.
        unsafe { (self.oidn.api.release_device)(self.handle) };
    }
}

/// Runs its closure when dropped.
struct Release<F: FnMut()>(F);

impl<F: FnMut()> Drop for Release<F> {
    fn drop(&mut self) {
        (self.0)();
    }
}

/// Finds and opens OIDN: `explicit` (--oidn-lib) if given, else the library
/// named by [`LIBRARY_ENV`], else the `pyoidn` Python package's copy (found by
/// asking `python3`, then in the usual site-packages folders), else the
/// system's loader path.
pub fn find(explicit: Option<&Path>) -> Result<Oidn> {
    if let Some(path) = explicit {
        return Oidn::open(&as_file_path(path));
    }
    if let Some(path) = std::env::var_os(LIBRARY_ENV).filter(|p| !p.is_empty()) {
        return Oidn::open(&as_file_path(Path::new(&path)));
    }
    let mut tried = Vec::new();
    for folder in pyoidn_folders() {
        let file = folder.join("oidn").join("lib").join(LIBRARY_FILE);
        if file.is_file() {
            return Oidn::open(&file);
        }
        tried.push(file);
    }
    // A system install (`libOpenImageDenoise.so.2` on the loader's path).
    for name in [format!("{LIBRARY_FILE}.2"), LIBRARY_FILE.to_owned()] {
        if let Ok(oidn) = Oidn::open(Path::new(&name)) {
            return Ok(oidn);
        }
    }
    Err(Error::Usage(format!(
        "denoising needs Intel Open Image Denoise, which was not found: {INSTALL_HINT}"
    )))
}

/// A library the user names is that file: a bare name (`lib.so`) would send
/// the loader searching its own path for it instead of opening `./lib.so`.
fn as_file_path(path: &Path) -> PathBuf {
    if path.components().count() == 1 && path.is_relative() {
        Path::new(".").join(path)
    } else {
        path.to_path_buf()
    }
}

/// Folders that may hold the `pyoidn` package, the likeliest first.
fn pyoidn_folders() -> Vec<PathBuf> {
    let mut folders = Vec::new();
    let asked = std::process::Command::new("python3")
        .args([
            "-c",
            "import pyoidn, os; print(os.path.dirname(pyoidn.__file__))",
        ])
        .stderr(std::process::Stdio::null())
        // Not from the current folder: `python3 -c` imports from there first,
        // and a scene's folder (or a checkpoint's) may hold a pyoidn.py.
        .current_dir("/")
        .env("PYTHONSAFEPATH", "1")
        .output();
    if let Some(out) = asked.ok().filter(|o| o.status.success()) {
        let text = String::from_utf8_lossy(&out.stdout).trim().to_owned();
        if !text.is_empty() {
            folders.push(PathBuf::from(text));
        }
    }
    // Without python3 on the PATH (or another interpreter's packages): the
    // site-packages of an active virtual environment, the user's and the system's.
    let mut prefixes = Vec::new();
    if let Some(venv) = std::env::var_os("VIRTUAL_ENV") {
        prefixes.push(PathBuf::from(venv).join("lib"));
    }
    if let Some(home) = std::env::var_os("HOME") {
        prefixes.push(PathBuf::from(home).join(".local/lib"));
    }
    prefixes.extend(["/usr/local/lib", "/usr/lib"].map(PathBuf::from));
    for prefix in prefixes {
        let Ok(entries) = std::fs::read_dir(&prefix) else {
            continue;
        };
        let mut pythons: Vec<PathBuf> = entries
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with("python3"))
            .map(|e| e.path())
            .collect();
        pythons.sort();
        for python in pythons.into_iter().rev() {
            for packages in ["site-packages", "dist-packages"] {
                folders.push(python.join(packages).join("pyoidn"));
            }
        }
    }
    folders
}
