//! LIGGGHTS in this process: libm, libliggghts and liggghts-ext loaded with libloading
//! (RTLD_GLOBAL, libm first: a VTK dependency of libliggghts uses libm's IFUNC `sincos`
//! without declaring it). Only the worker process uses this: any LIGGGHTS error calls
//! exit(1) or MPI_Abort, which must not take grit down.
use super::ffi;
use std::ffi::{c_char, c_void, CString};
use std::path::{Path, PathBuf};
use std::rc::Rc;

/// Where libliggghts is: `GRIT_LIGGGHTS_LIB`, else the one build.rs found.
pub fn liggghts_path() -> PathBuf {
    std::env::var_os("GRIT_LIGGGHTS_LIB")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("GRIT_LIGGGHTS_LIB")))
}

/// Where liggghts-ext is: `GRIT_WCM_LIB`, else next to the running executable, else the one
/// build.rs compiled.
pub fn extension_path() -> PathBuf {
    if let Some(p) = std::env::var_os("GRIT_WCM_LIB") {
        return PathBuf::from(p);
    }
    if let Ok(exe) = std::env::current_exe() {
        if let Some(p) = exe
            .parent()
            .map(|d| d.join("libgrit_wcm.so"))
            .filter(|p| p.exists())
        {
            return p;
        }
    }
    PathBuf::from(env!("GRIT_WCM_LIB"))
}

pub struct Library {
    pub lmp: ffi::lammps::LiggghtsLib,
    pub wcm: ffi::wcm::GritWcmLib,
    _libm: libloading::os::unix::Library,
}

fn open_global(path: &Path) -> Result<libloading::os::unix::Library, String> {
    use libloading::os::unix::{Library, RTLD_GLOBAL, RTLD_NOW};
    unsafe { Library::open(Some(path), RTLD_NOW | RTLD_GLOBAL) }
        .map_err(|e| format!("cannot load {}: {e}", path.display()))
}

impl Library {
    pub fn load(liggghts: &Path, extension: &Path) -> Result<Library, String> {
        let libm = open_global(Path::new("libm.so.6"))?;
        let lig = open_global(liggghts)?;
        let ext = open_global(extension)?;
        let lmp = unsafe { ffi::lammps::LiggghtsLib::from_library(lig) }
            .map_err(|e| format!("{}: missing LIGGGHTS C API symbol: {e}", liggghts.display()))?;
        let wcm = unsafe { ffi::wcm::GritWcmLib::from_library(ext) }
            .map_err(|e| format!("{}: missing grit_wcm symbol: {e}", extension.display()))?;
        unsafe { wcm.grit_wcm_register() };
        Ok(Library {
            lmp,
            wcm,
            _libm: libm,
        })
    }

    /// MPI started (unless something already did): (this rank, number of ranks) on
    /// MPI_COMM_WORLD.
    pub fn mpi_init(&self) -> Result<(usize, usize), String> {
        let (mut rank, mut size) = (0, 1);
        if unsafe { self.wcm.grit_wcm_mpi_init(&mut rank, &mut size) } != 0 {
            return Err(self.last_ext_error());
        }
        Ok((rank as usize, size as usize))
    }

    /// Rank 0's `buf` on every rank (collective; `buf` already has rank 0's length).
    /// `idle`: the other ranks sleep while they wait instead of spinning.
    pub fn bcast(&self, buf: &mut [u8], idle: bool) -> Result<(), String> {
        if unsafe {
            self.wcm.grit_wcm_mpi_bcast(
                buf.as_mut_ptr() as *mut c_void,
                buf.len() as _,
                idle as i32,
            )
        } != 0
        {
            return Err(self.last_ext_error());
        }
        Ok(())
    }

    pub fn mpi_finalize(&self) {
        unsafe { self.wcm.grit_wcm_mpi_finalize() };
    }

    pub fn last_ext_error(&self) -> String {
        unsafe {
            let p = self.wcm.grit_wcm_last_error();
            if p.is_null() {
                String::new()
            } else {
                std::ffi::CStr::from_ptr(p).to_string_lossy().into_owned()
            }
        }
    }
}

/// One LIGGGHTS instance (`lammps_open_no_mpi`: MPI_COMM_WORLD, one or many ranks).
pub struct Instance {
    pub lib: Rc<Library>,
    pub handle: *mut c_void,
}

/// Per-atom state of every atom (on rank 0; empty on the others), sorted by tag.
#[derive(Clone, Debug, Default)]
pub struct Atoms {
    pub tag: Vec<i32>,
    pub x: Vec<f64>,
    pub v: Vec<f64>,
    pub f: Vec<f64>,
    pub omega: Vec<f64>,
    pub radius: Vec<f64>,
    pub rmass: Vec<f64>,
}

impl Instance {
    pub fn open(lib: Rc<Library>, args: &[String]) -> Instance {
        let cargs: Vec<CString> = args
            .iter()
            .map(|a| CString::new(a.as_str()).unwrap())
            .collect();
        let mut argv: Vec<*mut c_char> = cargs.iter().map(|c| c.as_ptr() as *mut c_char).collect();
        let mut handle: *mut c_void = std::ptr::null_mut();
        unsafe {
            lib.lmp
                .lammps_open_no_mpi(argv.len() as i32, argv.as_mut_ptr(), &mut handle)
        };
        Instance { lib, handle }
    }

    pub fn command(&self, cmd: &str) {
        let c = CString::new(cmd).unwrap();
        unsafe {
            self.lib
                .lmp
                .lammps_command(self.handle, c.as_ptr() as *mut c_char)
        };
    }

    fn global_ptr(&self, name: &str) -> *mut c_void {
        let c = CString::new(name).unwrap();
        unsafe {
            self.lib
                .lmp
                .lammps_extract_global(self.handle, c.as_ptr() as *mut c_char)
        }
    }

    /// A global: dt and atime are doubles, ntimestep and natoms bigints (LAMMPS_SMALLBIG),
    /// nlocal an int.
    pub fn global(&self, name: &str) -> Option<f64> {
        let p = self.global_ptr(name);
        if p.is_null() {
            return None;
        }
        Some(unsafe {
            match name {
                "dt" | "atime" | "boxxlo" | "boxxhi" | "boxylo" | "boxyhi" | "boxzlo"
                | "boxzhi" => *(p as *const f64),
                "ntimestep" | "natoms" | "firststep" => *(p as *const i64) as f64,
                _ => *(p as *const i32) as f64,
            }
        })
    }

    /// Element `index` (0-based) of the global vector of fix `id` (None: no such fix).
    pub fn fix_vector(&self, id: &str, index: i32) -> Option<f64> {
        let c = CString::new(id).ok()?;
        // style 0 = global, type 1 = vector; LIGGGHTS mallocs the value for the caller
        let p = unsafe {
            self.lib
                .lmp
                .lammps_extract_fix(self.handle, c.as_ptr() as *mut c_char, 0, 1, index, 0)
        };
        if p.is_null() {
            return None;
        }
        let v = unsafe { *(p as *const f64) };
        unsafe { self.lib.lmp.lammps_free(p) };
        Some(v)
    }

    pub fn nlocal(&self) -> usize {
        self.global("nlocal").unwrap_or(0.0) as usize
    }

    fn atom_ptr(&self, name: &str) -> *mut c_void {
        let c = CString::new(name).unwrap();
        unsafe {
            self.lib
                .lmp
                .lammps_extract_atom(self.handle, c.as_ptr() as *mut c_char)
        }
    }

    unsafe fn col<T: Copy + Default>(&self, name: &str, n: usize) -> Vec<T> {
        let p = self.atom_ptr(name) as *const T;
        if p.is_null() || n == 0 {
            return vec![T::default(); n];
        }
        std::slice::from_raw_parts(p, n).to_vec()
    }

    /// Every rank's atoms on rank 0 (collective: every rank calls it).
    pub fn gather(&self) -> Result<Atoms, String> {
        const W: usize = ffi::wcm::GRIT_WCM_GATHER_WIDTH as usize;
        let mut rows: *const f64 = std::ptr::null();
        let n = unsafe { self.lib.wcm.grit_wcm_gather(self.handle, &mut rows) };
        if n < 0 {
            return Err(self.last_ext_error());
        }
        if n == 0 || rows.is_null() {
            return Ok(Atoms::default());
        }
        let all = unsafe { std::slice::from_raw_parts(rows, n as usize * W) };
        let mut order: Vec<&[f64]> = all.chunks_exact(W).collect();
        order.sort_by(|a, b| a[0].total_cmp(&b[0]));
        let flat = |k: usize| order.iter().flat_map(|r| &r[k..k + 3]).copied().collect();
        Ok(Atoms {
            tag: order.iter().map(|r| r[0] as i32).collect(),
            x: flat(1),
            v: flat(4),
            f: flat(7),
            omega: flat(10),
            radius: order.iter().map(|r| r[13]).collect(),
            rmass: order.iter().map(|r| r[14]).collect(),
        })
    }

    /// Local index of the atom with this tag.
    pub fn local_index(&self, tag: i32) -> Option<usize> {
        let n = self.nlocal();
        let t: Vec<i32> = unsafe { self.col::<i32>("id", n) };
        t.iter().position(|&x| x == tag)
    }

    /// Overwrite position, velocity and angular velocity ω of one local atom in LIGGGHTS's
    /// arrays.
    pub fn put_xvw(&self, i: usize, x: [f64; 3], v: [f64; 3], w: [f64; 3]) {
        unsafe {
            let px = self.atom_ptr("x") as *const *mut f64;
            let pv = self.atom_ptr("v") as *const *mut f64;
            let pw = self.atom_ptr("omega") as *const *mut f64;
            for d in 0..3 {
                *(*px.add(i)).add(d) = x[d];
                *(*pv.add(i)).add(d) = v[d];
                *(*pw.add(i)).add(d) = w[d];
            }
        }
    }

    /// Torque of local atom `i` [N m].
    pub fn torque(&self, i: usize) -> [f64; 3] {
        unsafe {
            let pt = self.atom_ptr("torque") as *const *const f64;
            let t = *pt.add(i);
            [*t, *t.add(1), *t.add(2)]
        }
    }

    pub fn last_ext_error(&self) -> String {
        self.lib.last_ext_error()
    }

    pub fn close(self) {
        unsafe {
            self.lib.wcm.grit_wcm_forget(self.handle);
            self.lib.lmp.lammps_close(self.handle);
        }
    }
}
