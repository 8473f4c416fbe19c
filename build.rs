//! Build script. Without the `liggghts` feature it does nothing: the crate needs only the
//! Rust toolchain. With it, it compiles liggghts-ext (the WCM contact model) into a shared
//! library against Debian's /usr/include/liggghts and generates the library.h bindings.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    // Set when build.rs compiles src/dem/contact alone for liggghts-ext (no serde there).
    println!("cargo::rustc-check-cfg=cfg(grit_kernel)");
    #[cfg(feature = "liggghts")]
    liggghts_build::run();
    #[cfg(feature = "openfoam")]
    openfoam_build::run();
}

#[cfg(feature = "openfoam")]
#[path = "build/openfoam.rs"]
mod openfoam_build;

#[cfg(feature = "liggghts")]
mod liggghts_build {
    use std::path::{Path, PathBuf};
    use std::process::Command;

    const INCLUDE: &str = "/usr/include/liggghts";
    const APT: &str =
        "apt-get install -y liggghts libliggghts-dev libopenmpi-dev libclang-dev clang";
    /// Debian built libliggghts with these; SUPERQUADRIC_ACTIVE_FLAG / NONSPHERICAL_ACTIVE_FLAG
    /// must stay undefined (they change struct layouts).
    const DEFINES: &[&str] = &[
        "LAMMPS_SMALLBIG",
        "LAMMPS_VTK",
        "LAMMPS_JPEG",
        "OMPI_SKIP_MPICXX=1",
    ];
    /// Generated headers libliggghts-dev lacks: (file prefix, macro), as upstream's `Make.sh style`.
    const STYLES: &[(&str, &str)] = &[
        ("normal_model", "NORMAL_MODEL"),
        ("tangential_model", "TANGENTIAL_MODEL"),
        ("cohesion_model", "COHESION_MODEL"),
        ("rolling_model", "ROLLING_MODEL"),
        ("surface_model", "SURFACE_MODEL"),
        ("fix", "FIX_CLASS"),
        ("sph_kernel", "SPH_KERNEL_CLASS"),
    ];

    fn missing(what: &str) -> ! {
        panic!(
            "\n\nfeature `liggghts`: {what}.\nInstall Debian's LIGGGHTS development files:\n    {APT}\n\
             or build without the feature (the native backend needs nothing else).\n"
        );
    }

    pub fn run() {
        let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
        let ext = Path::new(env!("CARGO_MANIFEST_DIR")).join("liggghts-ext");
        for f in [
            "wcm_ext.cpp",
            "grit_models.h",
            "grit_kernel.h",
            "grit_kernel.rs",
            "wcm_global.h",
            "grit_wcm.h",
        ] {
            println!("cargo:rerun-if-changed={}", ext.join(f).display());
        }
        let kernel = contact_kernel(&ext, &out);

        let inc = Path::new(INCLUDE);
        for h in [
            "library.h",
            "pair_gran_base.h",
            "fix_wall_gran_base.h",
            "contact_models.h",
        ] {
            if !inc.join(h).exists() {
                missing(&format!(
                    "{INCLUDE}/{h} not found (package libliggghts-dev)"
                ));
            }
        }
        let lib = find_libliggghts()
            .unwrap_or_else(|| missing("libliggghts.so not found (package libliggghts-dev)"));
        let mpi =
            mpi_flags().unwrap_or_else(|| missing("mpi.h not found (package libopenmpi-dev)"));

        let gen = out.join("liggghts-gen");
        generate_styles(inc, &gen);

        // liggghts-ext as a shared library: cc gives the configured C++ compiler, which we
        // drive directly because cc itself only builds static archives.
        let so = out.join("libgrit_wcm.so");
        let compiler = cc::Build::new().cpp(true).get_compiler();
        let mut cmd = compiler.to_command();
        cmd.args([
            "-std=gnu++17",
            "-fPIC",
            "-O2",
            "-g",
            "-fvisibility=hidden",
            "-Wno-register",
            "-shared",
        ]);
        for d in DEFINES {
            cmd.arg(format!("-D{d}"));
        }
        cmd.arg(format!("-I{}", gen.display()))
            .arg(format!("-I{INCLUDE}"))
            .args(&mpi.compile)
            .arg("-o")
            .arg(&so)
            .arg(ext.join("wcm_ext.cpp"))
            .arg(&kernel)
            // the kernel's Rust runtime stays private to the library
            .arg("-Wl,--exclude-libs,ALL")
            .args(["-lgcc_s", "-lutil", "-lrt", "-lpthread", "-lm", "-ldl"])
            .arg("-Wl,--no-undefined")
            .arg(format!("-L{}", lib.parent().unwrap().display()))
            .arg("-lliggghts")
            .args(&mpi.link);
        let status = cmd
            .status()
            .unwrap_or_else(|e| panic!("cannot run the C++ compiler {:?}: {e}", compiler.path()));
        if !status.success() {
            panic!("compiling liggghts-ext failed: {cmd:?}");
        }
        println!("cargo:rustc-env=GRIT_WCM_LIB={}", so.display());
        println!("cargo:rustc-env=GRIT_LIGGGHTS_LIB={}", lib.display());
        // target/<profile>, where cargo puts the grit-liggghts-worker binary
        if let Some(profile_dir) = out.ancestors().nth(3) {
            println!("cargo:rustc-env=GRIT_PROFILE_DIR={}", profile_dir.display());
        }

        bindings(&ext, &mpi, &out);
    }

    /// grit's contact kernel (src/dem/contact, with src/vec3.rs) compiled alone into a static
    /// library for liggghts-ext: one source of the contact maths for both backends.
    fn contact_kernel(ext: &Path, out: &Path) -> PathBuf {
        let root = ext.parent().unwrap();
        println!(
            "cargo:rerun-if-changed={}",
            root.join("src/vec3.rs").display()
        );
        println!(
            "cargo:rerun-if-changed={}",
            root.join("src/dem/contact").display()
        );
        let lib = out.join("libgrit_kernel.a");
        let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
        let mut cmd = Command::new(&rustc);
        cmd.args([
            "--edition=2021",
            "--crate-type=staticlib",
            "--crate-name=grit_kernel",
            "--cfg=grit_kernel",
            "-Copt-level=3",
            "-Cpanic=abort",
            "-Ccodegen-units=1",
            "-Cdebuginfo=1",
        ])
        .arg("-o")
        .arg(&lib)
        .arg(ext.join("grit_kernel.rs"));
        let status = cmd
            .status()
            .unwrap_or_else(|e| panic!("cannot run {rustc}: {e}"));
        if !status.success() {
            panic!("compiling the contact kernel for liggghts-ext failed: {cmd:?}");
        }
        lib
    }

    fn find_libliggghts() -> Option<PathBuf> {
        [
            "/usr/lib/x86_64-linux-gnu",
            "/usr/lib/aarch64-linux-gnu",
            "/usr/lib64",
            "/usr/lib",
        ]
        .iter()
        .flat_map(|d| {
            [
                Path::new(d).join("libliggghts.so.3"),
                Path::new(d).join("libliggghts.so"),
            ]
        })
        .find(|p| p.exists())
    }

    struct Mpi {
        compile: Vec<String>,
        link: Vec<String>,
    }

    fn mpi_flags() -> Option<Mpi> {
        let show = |what: &str| -> Option<Vec<String>> {
            let o = Command::new("mpicxx")
                .arg(format!("--showme:{what}"))
                .output()
                .ok()?;
            o.status.success().then(|| {
                String::from_utf8_lossy(&o.stdout)
                    .split_whitespace()
                    .map(String::from)
                    .collect()
            })
        };
        let (compile, link) = match (show("compile"), show("link")) {
            (Some(c), Some(l)) => (c, l),
            _ => {
                let dir = Path::new("/usr/lib/x86_64-linux-gnu/openmpi/include");
                if !dir.exists() {
                    return None;
                }
                (vec![format!("-I{}", dir.display())], vec!["-lmpi".into()])
            }
        };
        let has_header = compile
            .iter()
            .filter_map(|f| f.strip_prefix("-I"))
            .any(|d| Path::new(d).join("mpi.h").exists());
        has_header.then_some(Mpi { compile, link })
    }

    /// One `#include` line per installed header that names the style macro.
    fn generate_styles(inc: &Path, gen: &Path) {
        std::fs::create_dir_all(gen).unwrap();
        let mut headers: Vec<(String, String)> = std::fs::read_dir(inc)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter_map(|e| {
                let name = e.file_name().into_string().ok()?;
                name.ends_with(".h")
                    .then(|| (name, std::fs::read_to_string(e.path()).unwrap_or_default()))
            })
            .collect();
        headers.sort();
        for (prefix, mac) in STYLES {
            let text: String = headers
                .iter()
                .filter(|(n, body)| n.starts_with(prefix) && body.contains(mac))
                .map(|(n, _)| format!("#include \"{n}\"\n"))
                .collect();
            std::fs::write(gen.join(format!("style_{prefix}.h")), text).unwrap();
        }
    }

    fn bindings(ext: &Path, mpi: &Mpi, out: &Path) {
        if !libclang_present() {
            missing("libclang.so not found for bindgen (package libclang-dev; set LIBCLANG_PATH if it is elsewhere)");
        }
        let mut clang_args: Vec<String> = mpi
            .compile
            .iter()
            .filter(|f| f.starts_with("-I"))
            .cloned()
            .collect();
        clang_args.push(format!("-I{INCLUDE}"));
        let b = bindgen::Builder::default()
            .header(format!("{INCLUDE}/library.h"))
            .clang_args(&clang_args)
            .allowlist_function("lammps_(open_no_mpi|close|command|file|free|extract_global|extract_atom|extract_fix|extract_compute|get_natoms)")
            .dynamic_library_name("LiggghtsLib")
            .dynamic_link_require_all(true)
            .layout_tests(false)
            .generate()
            .unwrap_or_else(|e| panic!("bindgen on {INCLUDE}/library.h failed: {e}"));
        b.write_to_file(out.join("liggghts_bindings.rs")).unwrap();
        let w = bindgen::Builder::default()
            .header(ext.join("grit_wcm.h").display().to_string())
            .allowlist_function("grit_wcm_.*")
            .allowlist_var("GRIT_WCM_.*")
            .dynamic_library_name("GritWcmLib")
            .dynamic_link_require_all(true)
            .layout_tests(false)
            .generate()
            .unwrap_or_else(|e| panic!("bindgen on grit_wcm.h failed: {e}"));
        w.write_to_file(out.join("grit_wcm_bindings.rs")).unwrap();
    }

    fn libclang_present() -> bool {
        if let Some(p) = std::env::var_os("LIBCLANG_PATH") {
            return Path::new(&p).exists();
        }
        let dirs = [
            "/usr/lib/x86_64-linux-gnu",
            "/usr/lib/aarch64-linux-gnu",
            "/usr/lib64",
            "/usr/lib",
        ];
        let llvm = std::fs::read_dir("/usr/lib")
            .into_iter()
            .flatten()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().starts_with("llvm-"))
            .map(|e| e.path().join("lib"));
        dirs.iter().map(PathBuf::from).chain(llvm).any(|d| {
            std::fs::read_dir(&d)
                .into_iter()
                .flatten()
                .filter_map(|e| e.ok())
                .any(|e| {
                    let n = e.file_name().to_string_lossy().into_owned();
                    // libclang-cpp.so is the C++ API, which bindgen cannot use
                    n.starts_with("libclang.so")
                        || (n.starts_with("libclang-")
                            && !n.starts_with("libclang-cpp")
                            && n.contains(".so"))
                })
        })
    }
}
