//! Feature `openfoam`: compile openfoam-ext/gritFoam.C into a shared library against the
//! OpenFOAM v1912 headers of Debian's source package (fetched by
//! scripts/fetch-openfoam-headers.sh into a cache) and link it to Debian's OpenFOAM
//! libraries in /usr/lib. The flags are those Debian built the libraries with
//! (docs in ../shared/notes/openfoam-v1912.md): label int32, scalar double, templates from
//! headers (-DNoRepository). The library's path is handed to the crate as
//! GRIT_OPENFOAM_PLUGIN_BUILT; at run time GRIT_OPENFOAM_PLUGIN overrides it.
use std::path::{Path, PathBuf};

const VERSION: &str = "1912.200626-1";
const APT: &str = "apt-get install -y openfoam=1912.200626-1+b1 libopenfoam=1912.200626-1+b1 bzip2";
const DEFINES: &[&str] = &[
    "OPENFOAM=1912",
    "WM_DP",
    "WM_LABEL_SIZE=32",
    "NoRepository",
    "linux64",
    "WM_ARCH_OPTION=64",
];
/// Library directories below src/ whose lnInclude farms are on the include path.
const INCLUDE_LIBS: &[&str] = &[
    "OpenFOAM",
    "OSspecific/POSIX",
    "finiteVolume",
    "meshTools",
    "transportModels/incompressible",
    "transportModels/twoPhaseMixture",
    "transportModels/interfaceProperties",
    "transportModels/immiscibleIncompressibleTwoPhaseMixture",
];
const LIBS: &[&str] = &[
    "immiscibleIncompressibleTwoPhaseMixture",
    "interfaceProperties",
    "twoPhaseMixture",
    "incompressibleTransportModels",
    "finiteVolume",
    "meshTools",
    "OpenFOAM",
    "dl",
    "m",
];

fn missing(what: &str) -> ! {
    panic!(
        "\n\nfeature `openfoam`: {what}.\n\
         Install Debian's OpenFOAM and fetch the matching headers:\n    {APT}\n    \
         scripts/fetch-openfoam-headers.sh        # as root, or with a deb-src entry in apt's sources\n\
         (set GRIT_OPENFOAM_SRC to use another cache directory), or build without the feature.\n"
    );
}

fn header_cache() -> PathBuf {
    if let Some(p) = std::env::var_os("GRIT_OPENFOAM_SRC") {
        return PathBuf::from(p);
    }
    let base = std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .unwrap_or_else(|| missing("neither GRIT_OPENFOAM_SRC nor HOME is set"));
    base.join("grit").join("openfoam-1912")
}

pub fn run() {
    for v in [
        "GRIT_OPENFOAM_SRC",
        "XDG_CACHE_HOME",
        "HOME",
        "GRIT_OPENFOAM_CXXFLAGS",
    ] {
        println!("cargo:rerun-if-env-changed={v}");
    }
    let ext = Path::new(env!("CARGO_MANIFEST_DIR")).join("openfoam-ext");
    let src = ext.join("gritFoam.C");
    for f in ["gritFoam.C", "grit_openfoam.h"] {
        println!("cargo:rerun-if-changed={}", ext.join(f).display());
    }
    let cache = header_cache();
    let stamp = cache.join(format!(".grit-headers-{VERSION}"));
    println!("cargo:rerun-if-changed={}", stamp.display());
    if !stamp.exists() {
        missing(&format!(
            "OpenFOAM {VERSION} headers not found in {} (no {})",
            cache.display(),
            stamp.file_name().unwrap().to_string_lossy()
        ));
    }
    for l in [
        "OpenFOAM",
        "finiteVolume",
        "immiscibleIncompressibleTwoPhaseMixture",
    ] {
        if !Path::new(&format!("/usr/lib/lib{l}.so")).exists() {
            missing(&format!(
                "/usr/lib/lib{l}.so not found (package libopenfoam)"
            ));
        }
    }

    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    let so = out.join("libgrit_openfoam.so");
    // cc finds and configures the C++ compiler; we drive it ourselves because cc only
    // builds static archives. -O2 always: OpenFOAM field code at -O0 is 4-5x slower.
    let tool = cc::Build::new()
        .cpp(true)
        .opt_level(2)
        .debug(false)
        .pic(true)
        .cargo_metadata(false)
        .get_compiler();
    let mut cmd = tool.to_command();
    cmd.args([
        "-std=c++14",
        "-O2",
        "-pthread",
        "-fPIC",
        "-ftemplate-depth-100",
    ]);
    cmd.args([
        "-Wall",
        "-Wno-unused-parameter",
        "-Wno-invalid-offsetof",
        "-Wno-attributes",
        "-Wno-deprecated-copy",
        "-Wno-class-memaccess",
        "-Wno-unknown-pragmas",
    ]);
    for d in DEFINES {
        cmd.arg(format!("-D{d}"));
    }
    cmd.arg(format!("-I{}", ext.display()));
    for l in INCLUDE_LIBS {
        let d = cache.join("src").join(l).join("lnInclude");
        if !d.is_dir() {
            missing(&format!(
                "{} missing (rerun the header script)",
                d.display()
            ));
        }
        cmd.arg(format!("-I{}", d.display()));
    }
    // Headers that include "incompressible/..." relative to src/transportModels.
    cmd.arg(format!(
        "-I{}",
        cache.join("src").join("transportModels").display()
    ));
    if let Some(extra) = std::env::var_os("GRIT_OPENFOAM_CXXFLAGS") {
        for a in extra.to_string_lossy().split_whitespace() {
            cmd.arg(a);
        }
    }
    cmd.arg("-shared").arg("-o").arg(&so).arg(&src);
    cmd.args([
        "-Xlinker",
        "--add-needed",
        "-Xlinker",
        "--no-as-needed",
        "-L/usr/lib",
    ]);
    for l in LIBS {
        cmd.arg(format!("-l{l}"));
    }
    // The serial Pstream stub (libOpenFOAM needs a libPstream; /usr/lib's is the OpenMPI
    // build). DT_RPATH (not RUNPATH) so that it also applies to libOpenFOAM's own lookup.
    cmd.arg("-Wl,--disable-new-dtags,-rpath,/usr/lib/dummy:/usr/lib");
    let t0 = std::time::Instant::now();
    let output = cmd
        .output()
        .unwrap_or_else(|e| panic!("feature `openfoam`: cannot run the C++ compiler: {e}"));
    if !output.status.success() {
        panic!(
            "feature `openfoam`: compiling {} failed ({:?}):\n{}\n{}",
            src.display(),
            cmd,
            String::from_utf8_lossy(&output.stdout),
            String::from_utf8_lossy(&output.stderr)
        );
    }
    let warnings = String::from_utf8_lossy(&output.stderr);
    for line in warnings
        .lines()
        .filter(|l| l.contains("gritFoam.C") && l.contains("warning"))
    {
        println!("cargo:warning={line}");
    }
    eprintln!("openfoam-ext built in {:.1} s", t0.elapsed().as_secs_f64());
    println!(
        "cargo:rustc-env=GRIT_OPENFOAM_PLUGIN_BUILT={}",
        so.display()
    );
}
