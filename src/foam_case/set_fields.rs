//! system/setFieldsDict applied to the initial fields, as the tutorials' Allrun runs setFields
//! before the solver: the default values everywhere, then each region's values in the cells
//! whose centres it contains (boxToCell, sphereToCell, cylinderToCell).
use super::dict::Dict;
use super::Cursor;
use crate::error::Result;
use crate::mesh::PolyMesh;
use crate::vec3::*;

/// The initial fields setFields may change: α of phase 1 and U.
pub struct InitialFields {
    /// `alpha.<phase 1>`.
    pub alpha_name: String,
    pub alpha: Vec<f64>,
    pub u: Vec<Vec3>,
}

impl InitialFields {
    /// Set the fields a `fieldValues` list names in the cells `inside` selects.
    fn set(
        &mut self,
        c: &mut Cursor,
        inside: &dyn Fn(Vec3) -> bool,
        mesh: &PolyMesh,
    ) -> Result<()> {
        c.punct('(')?;
        while !c.at_punct(')') {
            let kind = c.word()?;
            let name = c.word()?.to_string();
            match (kind, name == self.alpha_name, name == "U") {
                ("volScalarFieldValue", true, _) => {
                    let v = c.num()?;
                    for (a, &x) in self.alpha.iter_mut().zip(&mesh.cell_centres) {
                        if inside(x) {
                            *a = v;
                        }
                    }
                }
                ("volVectorFieldValue", _, true) => {
                    let v = c.vector()?;
                    for (u, &x) in self.u.iter_mut().zip(&mesh.cell_centres) {
                        if inside(x) {
                            *u = v;
                        }
                    }
                }
                _ => {
                    return Err(c.error(format!(
                        "{kind} {name}: grit sets volScalarFieldValue {} and volVectorFieldValue U only",
                        self.alpha_name
                    )))
                }
            }
        }
        c.punct(')')
    }
}

/// Apply `d` (a setFieldsDict) to `fields` on `mesh`.
pub fn apply(d: &Dict, mesh: &PolyMesh, fields: &mut InitialFields) -> Result<()> {
    if d.contains("defaultFieldValues") {
        let mut c = Cursor::new(d, "defaultFieldValues")?;
        fields.set(&mut c, &|_| true, mesh)?;
    }
    if !d.contains("regions") {
        return Ok(());
    }
    let mut c = Cursor::new(d, "regions")?;
    c.punct('(')?;
    while !c.at_punct(')') {
        let source = c.word()?.to_string();
        let r = c.dict()?;
        let inside = region(&source, r)?;
        let mut v = Cursor::new(r, "fieldValues")?;
        fields.set(&mut v, inside.as_ref(), mesh)?;
    }
    c.punct(')')
}

/// The cell-centre test of a topoSet cell source.
fn region(source: &str, r: &Dict) -> Result<Box<dyn Fn(Vec3) -> bool>> {
    match source {
        "boxToCell" => {
            let mut boxes = Vec::new();
            let key = if r.contains("box") { "box" } else { "boxes" };
            let mut c = Cursor::new(r, key)?;
            let nested = key == "boxes";
            if nested {
                c.punct('(')?;
            }
            while !c.done() && !c.at_punct(')') {
                boxes.push((c.vector()?, c.vector()?));
                if !nested {
                    break;
                }
            }
            Ok(Box::new(move |x| {
                boxes
                    .iter()
                    .any(|(lo, hi)| (0..3).all(|k| lo[k] <= x[k] && x[k] <= hi[k]))
            }))
        }
        "sphereToCell" => {
            let key = if r.contains("origin") {
                "origin"
            } else {
                "centre"
            };
            let (o, rad) = (r.vector(key)?, r.scalar("radius")?);
            Ok(Box::new(move |x| norm(sub(x, o)) <= rad))
        }
        "cylinderToCell" => {
            let (p1, p2, rad) = (r.vector("p1")?, r.vector("p2")?, r.scalar("radius")?);
            let axis = sub(p2, p1);
            let len2 = dot(axis, axis);
            Ok(Box::new(move |x| {
                let d = sub(x, p1);
                let t = dot(d, axis);
                t >= 0.0 && t <= len2 && dot(d, d) - t * t / len2 <= rad * rad
            }))
        }
        other => Err(r.error(
            "fieldValues",
            format!(
                "region source '{other}': grit selects cells with boxToCell, sphereToCell and \
                 cylinderToCell"
            ),
        )),
    }
}
