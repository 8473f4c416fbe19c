//! Loading the openfoam-ext plugin (libgrit_openfoam.so) with libloading, and its C ABI
//! (openfoam-ext/grit_openfoam.h).
//!
//! `WM_PROJECT_DIR` must be in the environment before libOpenFOAM.so is loaded (its static
//! initialisers read `$WM_PROJECT_DIR/etc/controlDict` inside dlopen and exit(1) without it),
//! so the plugin is loaded late, here, after setting it. OpenFOAM is not thread-safe: every
//! call into the plugin goes through [`lock`].
use crate::error::{GritError, Result};
use libloading::Library;
use std::ffi::{c_char, c_double, c_int, c_void, CStr, CString};
use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard, OnceLock};

/// 2: constant/gritProperties carries `voidFractionRate` (the plugin's ∂ε/∂t).
pub const ABI_VERSION: c_int = 2;
pub const REPORT_LEN: usize = 16;
/// Debian's OpenFOAM v1912 installation (package `openfoam`).
pub const DEBIAN_WM_PROJECT_DIR: &str = "/usr/share/openfoam";

pub type Handle = *mut c_void;

#[allow(clippy::type_complexity)]
pub struct Api {
    _lib: Library,
    pub path: PathBuf,
    pub abi_version: unsafe extern "C" fn() -> c_int,
    pub create: unsafe extern "C" fn(*const c_char, *mut c_char, c_int) -> Handle,
    pub destroy: unsafe extern "C" fn(Handle),
    pub last_error: unsafe extern "C" fn(Handle) -> *const c_char,
    pub sizes: unsafe extern "C" fn(Handle, *mut c_int) -> c_int,
    pub time: unsafe extern "C" fn(Handle) -> c_double,
    pub set_dt: unsafe extern "C" fn(Handle, c_double) -> c_int,
    pub pre_solve: unsafe extern "C" fn(
        Handle,
        *const c_double,
        *const c_double,
        *const c_double,
        *const c_double,
    ) -> c_int,
    pub momentum_predictor: unsafe extern "C" fn(Handle) -> c_int,
    pub pressure_corrector: unsafe extern "C" fn(Handle) -> c_int,
    pub post_solve: unsafe extern "C" fn(Handle, *mut c_double, c_int) -> c_int,
    pub get_cell_field: unsafe extern "C" fn(Handle, *const c_char, *mut c_double, c_int) -> c_int,
    pub set_cell_field:
        unsafe extern "C" fn(Handle, *const c_char, *const c_double, c_int) -> c_int,
    pub get_face_flux: unsafe extern "C" fn(Handle, *const c_char, *mut c_double, c_int) -> c_int,
}

// The function pointers are plain code addresses; all calls are serialised by `lock`.
unsafe impl Send for Api {}
unsafe impl Sync for Api {}

static API: OnceLock<std::result::Result<Api, String>> = OnceLock::new();
static LOCK: Mutex<()> = Mutex::new(());

/// Serialise calls into OpenFOAM (one thread at a time; a poisoned lock is still usable).
pub fn lock() -> MutexGuard<'static, ()> {
    LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

/// Where the plugin is: `$GRIT_OPENFOAM_PLUGIN`, else the one build.rs made.
pub fn plugin_path() -> Option<PathBuf> {
    std::env::var_os("GRIT_OPENFOAM_PLUGIN")
        .map(PathBuf::from)
        .or_else(|| option_env!("GRIT_OPENFOAM_PLUGIN_BUILT").map(PathBuf::from))
}

/// Environment OpenFOAM needs in this process and in the tools grit runs (interFoam).
pub fn foam_env() -> Vec<(&'static str, String)> {
    vec![
        (
            "WM_PROJECT_DIR",
            std::env::var("WM_PROJECT_DIR").unwrap_or_else(|_| DEBIAN_WM_PROJECT_DIR.into()),
        ),
        ("FOAM_SIGFPE", "false".into()),
    ]
}

fn load() -> std::result::Result<Api, String> {
    let path = plugin_path().ok_or_else(|| {
        "no plugin: build with `--features openfoam` or set GRIT_OPENFOAM_PLUGIN".to_string()
    })?;
    if !path.exists() {
        return Err(format!("plugin {} not found", path.display()));
    }
    for (k, v) in foam_env() {
        if k == "WM_PROJECT_DIR" && !PathBuf::from(&v).join("etc").join("controlDict").exists() {
            return Err(format!(
                "WM_PROJECT_DIR={v} has no etc/controlDict; install Debian's `openfoam` package \
                 (apt-get install openfoam libopenfoam) or point WM_PROJECT_DIR at an OpenFOAM v1912 installation"
            ));
        }
        // Set before dlopen: libOpenFOAM's static initialisers read it.
        std::env::set_var(k, v);
    }
    // SAFETY: loading a shared library runs its initialisers; the plugin and OpenFOAM's
    // libraries are trusted code built for this purpose.
    let lib = unsafe { Library::new(&path) }
        .map_err(|e| format!("cannot load {}: {e}", path.display()))?;
    macro_rules! sym {
        ($name:literal) => {
            // SAFETY: the symbol types match openfoam-ext/grit_openfoam.h (ABI checked below).
            *unsafe { lib.get($name) }.map_err(|e| {
                format!(
                    "{}: symbol {} missing: {e}",
                    path.display(),
                    String::from_utf8_lossy(&$name[..$name.len() - 1])
                )
            })?
        };
    }
    let api = Api {
        path: path.clone(),
        abi_version: sym!(b"grit_of_abi_version\0"),
        create: sym!(b"grit_of_create\0"),
        destroy: sym!(b"grit_of_destroy\0"),
        last_error: sym!(b"grit_of_last_error\0"),
        sizes: sym!(b"grit_of_sizes\0"),
        time: sym!(b"grit_of_time\0"),
        set_dt: sym!(b"grit_of_set_dt\0"),
        pre_solve: sym!(b"grit_of_pre_solve\0"),
        momentum_predictor: sym!(b"grit_of_momentum_predictor\0"),
        pressure_corrector: sym!(b"grit_of_pressure_corrector\0"),
        post_solve: sym!(b"grit_of_post_solve\0"),
        get_cell_field: sym!(b"grit_of_get_cell_field\0"),
        set_cell_field: sym!(b"grit_of_set_cell_field\0"),
        get_face_flux: sym!(b"grit_of_get_face_flux\0"),
        _lib: lib,
    };
    // SAFETY: no arguments.
    let v = unsafe { (api.abi_version)() };
    if v != ABI_VERSION {
        return Err(format!(
            "{}: plugin ABI {v}, grit expects {ABI_VERSION}; rebuild with --features openfoam",
            path.display()
        ));
    }
    Ok(api)
}

/// The loaded plugin (loaded once per process).
pub fn api() -> Result<&'static Api> {
    API.get_or_init(load)
        .as_ref()
        .map_err(|m| GritError::Backend {
            backend: "openfoam".into(),
            message: m.clone(),
        })
}

/// Whether the plugin can be loaded (for tests and `grit doctor`).
pub fn available() -> std::result::Result<(), String> {
    api().map(|_| ()).map_err(|e| e.to_string())
}

pub fn cstring(s: &str) -> CString {
    CString::new(s).expect("no NUL in names")
}

/// The plugin's last error on `h`.
pub(super) fn last_error(api: &Api, h: Handle) -> String {
    // SAFETY: h is a live handle; the string lives until the next call on h.
    unsafe { CStr::from_ptr((api.last_error)(h)) }
        .to_string_lossy()
        .into_owned()
}
