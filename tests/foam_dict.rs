//! Every dictionary of OpenFOAM's stock damBreak tutorial, as Debian's openfoam-examples
//! installs it, read by `Dict::read`, and the values interFoam runs with checked; plus
//! `#includeEtc` against Debian's openfoam etc/. Needs the packages (the `openfoam` feature).
#![cfg(feature = "openfoam")]
use grit::foam_case::dict::{Dict, FieldValue, Token};
use std::path::{Path, PathBuf};

const DAM_BREAK: &str =
    "/usr/share/doc/openfoam-examples/examples/multiphase/interFoam/laminar/damBreak/damBreak";

/// The tutorial's directory; a missing package fails the test (it does not skip).
fn case() -> PathBuf {
    let dir = PathBuf::from(DAM_BREAK);
    assert!(
        dir.join("system/controlDict").is_file(),
        "{DAM_BREAK} is missing: apt-get install openfoam-examples"
    );
    dir
}

fn read(path: &Path) -> Dict {
    Dict::read(path).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn every_dam_break_dictionary_reads() {
    let case = case();
    let mut n = 0;
    for sub in ["system", "constant", "0"] {
        let mut files: Vec<PathBuf> = std::fs::read_dir(case.join(sub))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.is_file())
            .collect();
        files.sort();
        for f in files {
            let d = read(&f);
            let object = d.dict("FoamFile").unwrap().word("object").unwrap();
            let name = f.file_name().unwrap().to_str().unwrap();
            assert!(name.starts_with(object), "{}: object {object}", f.display());
            n += 1;
        }
    }
    // system: blockMeshDict controlDict decomposeParDict fvSchemes fvSolution sampling
    // setFieldsDict; constant: g transportProperties turbulenceProperties; 0: U alpha.water
    // alpha.water.orig p_rgh
    assert_eq!(n, 14);
}

#[test]
fn dam_break_values() {
    let case = case();
    let control = read(&case.join("system/controlDict"));
    assert_eq!(control.scalar("endTime").unwrap(), 1.0);
    assert_eq!(control.scalar("maxCo").unwrap(), 1.0);
    assert_eq!(control.word("writeControl").unwrap(), "adjustable");
    // `#sinclude "sampling"` is present here
    let sets = control
        .dict("functions")
        .unwrap()
        .dict("sampleSets")
        .unwrap();
    assert_eq!(sets.word("type").unwrap(), "sets");
    assert_eq!(
        sets.get("type").unwrap().file(),
        case.join("system/sampling")
    );

    let solution = read(&case.join("system/fvSolution"));
    let solvers = solution.dict("solvers").unwrap();
    let alpha = solvers.dict("alpha.water").unwrap();
    assert_eq!(alpha.label("nAlphaCorr").unwrap(), 2);
    assert!(alpha.switch("MULESCorr").unwrap());
    assert_eq!(alpha.scalar("cAlpha").unwrap(), 1.0);
    let fin = solvers.dict("p_rghFinal").unwrap();
    assert_eq!(fin.scalar("tolerance").unwrap(), 1e-7);
    assert_eq!(fin.scalar("relTol").unwrap(), 0.0);
    assert_eq!(
        solution
            .dict("PIMPLE")
            .unwrap()
            .label("nCorrectors")
            .unwrap(),
        3
    );

    let mesh = read(&case.join("system/blockMeshDict"));
    assert_eq!(mesh.scalar("scale").unwrap(), 0.146);
    let vertices = mesh.tokens("vertices").unwrap();
    assert_eq!(vertices.len(), 2 + 24 * 5);
    let patches = mesh
        .tokens("boundary")
        .unwrap()
        .iter()
        .filter(|t| matches!(t, Token::Dict(_)))
        .count();
    assert_eq!(patches, 4);

    let transport = read(&case.join("constant/transportProperties"));
    assert_eq!(transport.dict("water").unwrap().scalar("nu").unwrap(), 1e-6);
    assert_eq!(transport.dict("air").unwrap().scalar("rho").unwrap(), 1.0);
    assert_eq!(transport.scalar("sigma").unwrap(), 0.07);
    assert_eq!(
        read(&case.join("constant/g")).vector("value").unwrap(),
        [0.0, -9.81, 0.0]
    );

    let u = read(&case.join("0/U"));
    assert_eq!(
        u.field("internalField").unwrap(),
        FieldValue::UniformVector([0.0; 3])
    );
    let p = read(&case.join("0/p_rgh"));
    let atmosphere = p.dict("boundaryField").unwrap().dict("atmosphere").unwrap();
    assert_eq!(atmosphere.word("type").unwrap(), "totalPressure");
    assert_eq!(
        atmosphere.field("p0").unwrap(),
        FieldValue::UniformScalar(0.0)
    );
    for alpha in ["0/alpha.water", "0/alpha.water.orig"] {
        let a = read(&case.join(alpha));
        let atm = a.dict("boundaryField").unwrap().dict("atmosphere").unwrap();
        assert_eq!(
            atm.field("inletValue").unwrap(),
            FieldValue::UniformScalar(0.0)
        );
    }
}

/// `#includeEtc "caseDicts/setConstraintTypes"`, as many tutorials' 0/ files write it, from
/// Debian's /usr/share/openfoam/etc (its `value $internalField;` expands from the field).
#[test]
fn include_etc_set_constraint_types() {
    let etc = Path::new("/usr/share/openfoam/etc/caseDicts/setConstraintTypes");
    assert!(
        etc.is_file(),
        "{} is missing: apt-get install openfoam",
        etc.display()
    );
    let text = "internalField uniform 3;\n\
                boundaryField\n{\n    #includeEtc \"caseDicts/setConstraintTypes\"\n}\n";
    let d = Dict::parse(text, Path::new("/case/0/p")).unwrap_or_else(|e| panic!("{e}"));
    let bf = d.dict("boundaryField").unwrap();
    assert_eq!(bf.dict("wedge").unwrap().word("type").unwrap(), "wedge");
    let processor = bf.dict("processor").unwrap();
    assert_eq!(
        processor.field("value").unwrap(),
        FieldValue::UniformScalar(3.0)
    );
    let from = processor.get("value").unwrap().file();
    assert!(
        from.ends_with("etc/caseDicts/setConstraintTypes"),
        "{}",
        from.display()
    );
}
