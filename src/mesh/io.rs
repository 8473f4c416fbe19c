//! Read and write `constant/polyMesh` in OpenFOAM's ASCII format
//! (files `points`, `faces`, `owner`, `neighbour`, `boundary`). Binary files are refused
//! with a message saying how to convert them (`foamFormatConvert -constant` with
//! `writeFormat ascii`).
use super::poly_mesh::{Patch, PatchKind, PolyMesh};
use crate::error::{GritError, Result};
use crate::vec3::Vec3;
use std::fmt::Write as _;
use std::path::Path;

fn header(class: &str, object: &str, note: Option<&str>) -> String {
    let mut s = String::new();
    s.push_str(
        "/*--------------------------------*- C++ -*----------------------------------*\\\n",
    );
    s.push_str("  Written by grit (OpenFOAM polyMesh, ASCII)\n");
    s.push_str(
        "\\*---------------------------------------------------------------------------*/\n",
    );
    s.push_str("FoamFile\n{\n    version     2.0;\n    format      ascii;\n");
    let _ = writeln!(s, "    class       {class};");
    if let Some(n) = note {
        let _ = writeln!(s, "    note        \"{n}\";");
    }
    s.push_str("    location    \"constant/polyMesh\";\n");
    let _ = writeln!(s, "    object      {object};");
    s.push_str(
        "}\n// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //\n\n",
    );
    s
}

/// Write the mesh into `dir` (normally `<case>/constant/polyMesh`), creating it.
pub fn write_poly_mesh(mesh: &PolyMesh, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir)
        .map_err(|e| GritError::io(format!("When creating {}", dir.display()), e))?;
    let note = format!(
        "nPoints:{}  nCells:{}  nFaces:{}  nInternalFaces:{}",
        mesh.points.len(),
        mesh.n_cells(),
        mesh.n_faces(),
        mesh.n_internal_faces()
    );
    let mut s = header("vectorField", "points", None);
    let _ = writeln!(s, "{}\n(", mesh.points.len());
    for p in &mesh.points {
        let _ = writeln!(s, "({:e} {:e} {:e})", p[0], p[1], p[2]);
    }
    s.push_str(")\n");
    write(dir, "points", &s)?;

    let mut s = header("faceList", "faces", None);
    let _ = writeln!(s, "{}\n(", mesh.n_faces());
    for f in &mesh.faces {
        let _ = write!(s, "{}(", f.len());
        for (i, v) in f.iter().enumerate() {
            let _ = write!(s, "{}{}", if i > 0 { " " } else { "" }, v);
        }
        s.push_str(")\n");
    }
    s.push_str(")\n");
    write(dir, "faces", &s)?;

    for (name, list) in [("owner", &mesh.owner), ("neighbour", &mesh.neighbour)] {
        let mut s = header("labelList", name, Some(&note));
        let _ = writeln!(s, "{}\n(", list.len());
        for v in list.iter() {
            let _ = writeln!(s, "{v}");
        }
        s.push_str(")\n");
        write(dir, name, &s)?;
    }

    let mut s = header("polyBoundaryMesh", "boundary", None);
    let _ = writeln!(s, "{}\n(", mesh.patches.len());
    for p in &mesh.patches {
        let _ = writeln!(
            s,
            "    {}\n    {{\n        type            {};\n        nFaces          {};\n        startFace       {};\n    }}",
            p.name,
            p.kind.as_str(),
            p.size,
            p.start
        );
    }
    s.push_str(")\n");
    write(dir, "boundary", &s)
}

fn write(dir: &Path, name: &str, s: &str) -> Result<()> {
    let p = dir.join(name);
    std::fs::write(&p, s).map_err(|e| GritError::io(format!("When writing {}", p.display()), e))
}

/// Read `points`, `faces`, `owner`, `neighbour` and `boundary` from `dir`.
pub fn read_poly_mesh(dir: &Path) -> Result<PolyMesh> {
    let points = {
        let t = tokens(dir, "points")?;
        let mut c = Cursor::new(&t, dir, "points");
        let n = c.count()?;
        c.expect("(")?;
        let mut v: Vec<Vec3> = Vec::with_capacity(n);
        for _ in 0..n {
            c.expect("(")?;
            let p = [c.num()?, c.num()?, c.num()?];
            c.expect(")")?;
            v.push(p);
        }
        c.expect(")")?;
        v
    };
    let faces = {
        let t = tokens(dir, "faces")?;
        let mut c = Cursor::new(&t, dir, "faces");
        let n = c.count()?;
        c.expect("(")?;
        let mut v = Vec::with_capacity(n);
        for _ in 0..n {
            v.push(c.label_list()?);
        }
        c.expect(")")?;
        v
    };
    let owner = {
        let t = tokens(dir, "owner")?;
        Cursor::new(&t, dir, "owner").label_list()?
    };
    let neighbour = {
        let t = tokens(dir, "neighbour")?;
        Cursor::new(&t, dir, "neighbour").label_list()?
    };
    let patches = {
        let t = tokens(dir, "boundary")?;
        let mut c = Cursor::new(&t, dir, "boundary");
        let n = c.count()?;
        c.expect("(")?;
        let mut v = Vec::with_capacity(n);
        for _ in 0..n {
            let name = c.word()?.to_string();
            c.expect("{")?;
            let (mut kind, mut size, mut start) = (None, None, None);
            let mut depth = 1;
            while depth > 0 {
                let w = c.word()?;
                match w {
                    "{" => depth += 1,
                    "}" => depth -= 1,
                    "type" if depth == 1 => kind = Some(PatchKind::parse(c.word()?)),
                    "nFaces" if depth == 1 => size = Some(c.num()? as usize),
                    "startFace" if depth == 1 => start = Some(c.num()? as usize),
                    _ => {}
                }
            }
            let miss = |k: &str| {
                GritError::invalid(
                    format!("{}/boundary/{name}/{k}", dir.display()),
                    "missing",
                    "every patch needs type, nFaces and startFace",
                )
            };
            v.push(Patch {
                kind: kind.ok_or_else(|| miss("type"))?,
                size: size.ok_or_else(|| miss("nFaces"))?,
                start: start.ok_or_else(|| miss("startFace"))?,
                name,
            });
        }
        v
    };
    PolyMesh::new(points, faces, owner, neighbour, patches)
}

/// Tokenise an OpenFOAM ASCII file, dropping comments and the FoamFile header.
fn tokens(dir: &Path, name: &str) -> Result<Vec<String>> {
    let mut path = dir.join(name);
    if !path.exists() && dir.join(format!("{name}.gz")).exists() {
        return Err(GritError::invalid(
            path.display().to_string(),
            "gzip",
            "compressed polyMesh files are not read: gunzip them first",
        ));
    }
    if !path.exists() {
        path = dir.join(name);
    }
    let text = std::fs::read_to_string(&path)
        .map_err(|e| GritError::io(format!("When reading {}", path.display()), e))?;
    let mut out = Vec::new();
    let b = text.as_bytes();
    let mut i = 0;
    let mut cur = String::new();
    let flush = |cur: &mut String, out: &mut Vec<String>| {
        if !cur.is_empty() {
            out.push(std::mem::take(cur));
        }
    };
    while i < b.len() {
        let ch = b[i] as char;
        if ch == '/' && i + 1 < b.len() && b[i + 1] == b'/' {
            flush(&mut cur, &mut out);
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
            continue;
        }
        if ch == '/' && i + 1 < b.len() && b[i + 1] == b'*' {
            flush(&mut cur, &mut out);
            i += 2;
            while i + 1 < b.len() && !(b[i] == b'*' && b[i + 1] == b'/') {
                i += 1;
            }
            i += 2;
            continue;
        }
        if ch == '"' {
            flush(&mut cur, &mut out);
            let s = i;
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += 1;
            }
            out.push(text[s..(i + 1).min(b.len())].to_string());
            i += 1;
            continue;
        }
        if ch.is_whitespace() {
            flush(&mut cur, &mut out);
        } else if "(){};".contains(ch) {
            flush(&mut cur, &mut out);
            out.push(ch.to_string());
        } else {
            cur.push(ch);
        }
        i += 1;
    }
    flush(&mut cur, &mut out);
    // Drop `FoamFile { ... }`, refusing binary format.
    if let Some(pos) = out.iter().position(|t| t == "FoamFile") {
        let mut j = pos + 1;
        let mut depth = 0;
        let mut fmt = None;
        while j < out.len() {
            match out[j].as_str() {
                "{" => depth += 1,
                "}" => {
                    depth -= 1;
                    if depth == 0 {
                        break;
                    }
                }
                "format" => fmt = out.get(j + 1).cloned(),
                _ => {}
            }
            j += 1;
        }
        if fmt.as_deref() == Some("binary") {
            return Err(GritError::invalid(
                path.display().to_string(),
                "format binary",
                "only ASCII polyMesh is read: set writeFormat ascii in system/controlDict and run foamFormatConvert -constant",
            ));
        }
        out.drain(pos..=j.min(out.len() - 1));
    }
    Ok(out)
}

struct Cursor<'a> {
    t: &'a [String],
    i: usize,
    what: String,
}

impl<'a> Cursor<'a> {
    fn new(t: &'a [String], dir: &Path, name: &str) -> Self {
        Cursor {
            t,
            i: 0,
            what: dir.join(name).display().to_string(),
        }
    }
    fn err(&self, msg: &str) -> GritError {
        GritError::invalid(
            self.what.clone(),
            format!("token {}", self.i),
            msg.to_string(),
        )
    }
    fn word(&mut self) -> Result<&'a str> {
        let w = self
            .t
            .get(self.i)
            .ok_or_else(|| self.err("unexpected end of file"))?;
        self.i += 1;
        Ok(w.as_str())
    }
    fn expect(&mut self, s: &str) -> Result<()> {
        let w = self.word()?;
        if w == s {
            Ok(())
        } else {
            Err(self.err(&format!("expected '{s}', found '{w}'")))
        }
    }
    fn num(&mut self) -> Result<f64> {
        let w = self.word()?.trim_end_matches(';');
        w.parse::<f64>()
            .map_err(|_| self.err(&format!("expected a number, found '{w}'")))
    }
    fn count(&mut self) -> Result<usize> {
        let w = self.word()?;
        w.parse::<usize>()
            .map_err(|_| self.err(&format!("expected a list size, found '{w}'")))
    }
    /// `N ( a b c )`, where "N(" may be glued (`4(0 1 2 3)`), or the uniform form `N{v}`.
    fn label_list(&mut self) -> Result<Vec<usize>> {
        let n = self.count()?;
        if self.t.get(self.i).map(|s| s.as_str()) == Some("{") {
            self.i += 1;
            let v = self.num()? as usize;
            self.expect("}")?;
            return Ok(vec![v; n]);
        }
        self.expect("(")?;
        let mut v = Vec::with_capacity(n);
        for _ in 0..n {
            v.push(self.num()? as usize);
        }
        self.expect(")")?;
        Ok(v)
    }
}
