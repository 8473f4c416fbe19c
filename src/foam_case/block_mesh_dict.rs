//! system/blockMeshDict read into a [`BlockMeshSpec`]: hex blocks with straight edges and
//! simpleGrading; curved edges, edge or multi-grading and merged patch pairs are refused.
use super::dict::{Dict, Token};
use super::Cursor;
use crate::error::Result;
use crate::mesh::{BlockMeshSpec, BlockPatch, HexBlock, PatchKind};

/// The blocks, vertices and patches of a blockMeshDict.
pub fn read_block_mesh_dict(d: &Dict) -> Result<BlockMeshSpec> {
    let scale = match d.opt_scalar("scale")? {
        Some(s) => s,
        None => d.opt_scalar("convertToMeters")?.unwrap_or(1.0),
    };
    let mut c = Cursor::new(d, "vertices")?;
    c.punct('(')?;
    let mut vertices = Vec::new();
    while !c.at_punct(')') {
        vertices.push(c.vector()?);
    }
    c.punct(')')?;

    let mut c = Cursor::new(d, "blocks")?;
    c.punct('(')?;
    let mut blocks = Vec::new();
    while !c.at_punct(')') {
        let shape = c.word()?;
        if shape != "hex" {
            return Err(c.error(format!(
                "block {}: shape '{shape}': grit's block mesher makes hex blocks only",
                blocks.len()
            )));
        }
        let v = c.labels()?;
        let vertices: [usize; 8] = v.as_slice().try_into().map_err(|_| {
            c.error(format!(
                "block {}: a hex names 8 vertices, found {}",
                blocks.len(),
                v.len()
            ))
        })?;
        if matches!(c.peek(), Some(Token::Word(w)) if w != "simpleGrading" && w != "edgeGrading") {
            c.word()?; // a cell zone name: zones do not change the mesh
        }
        let n = c.labels()?;
        let cells: [usize; 3] = n.as_slice().try_into().map_err(|_| {
            c.error(format!(
                "block {}: cells per direction need 3 numbers, found {}",
                blocks.len(),
                n.len()
            ))
        })?;
        let grading = match c.word()? {
            "simpleGrading" => {
                c.punct('(')?;
                let mut g = [0.0; 3];
                for x in g.iter_mut() {
                    if c.at_punct('(') {
                        return Err(c.error(format!(
                            "block {}: multi-grading is not supported by grit: give one \
                             expansion ratio per direction",
                            blocks.len()
                        )));
                    }
                    *x = c.num()?;
                }
                c.punct(')')?;
                g
            }
            other => {
                return Err(c.error(format!(
                    "block {}: '{other}': grit reads simpleGrading (x y z) only",
                    blocks.len()
                )))
            }
        };
        blocks.push(HexBlock {
            vertices,
            cells,
            grading,
        });
    }
    c.punct(')')?;

    for key in ["edges", "mergePatchPairs"] {
        if d.contains(key) {
            let mut c = Cursor::new(d, key)?;
            c.punct('(')?;
            if !c.at_punct(')') {
                return Err(d.error(
                    key,
                    format!(
                        "{key} must be empty: grit's block mesher has straight edges and no \
                         patch merging; mesh with blockMesh and leave constant/polyMesh in the case"
                    ),
                ));
            }
        }
    }

    let mut patches = Vec::new();
    if d.contains("patches") && !d.contains("boundary") {
        return Err(d.error(
            "patches",
            "the old `patches` syntax is not read: write a `boundary` list (name { type ...; faces (...); })",
        ));
    }
    if d.contains("boundary") {
        let mut c = Cursor::new(d, "boundary")?;
        c.punct('(')?;
        while !c.at_punct(')') {
            let name = c.word()?.to_string();
            let p = c.dict()?;
            let kind = PatchKind::parse(p.word("type")?);
            let mut f = Cursor::new(p, "faces")?;
            f.punct('(')?;
            let mut faces = Vec::new();
            while !f.at_punct(')') {
                let q = f.labels()?;
                faces.push(q.as_slice().try_into().map_err(|_| {
                    f.error(format!(
                        "patch {name}: a block face names 4 vertices, found {}",
                        q.len()
                    ))
                })?);
            }
            f.punct(')')?;
            patches.push(BlockPatch { name, kind, faces });
        }
        c.punct(')')?;
    }
    let default_patch = match d.opt_dict("defaultPatch")? {
        Some(p) => (
            p.opt_word("name")?.unwrap_or("defaultFaces").to_string(),
            PatchKind::parse(p.opt_word("type")?.unwrap_or("empty")),
        ),
        None => ("defaultFaces".to_string(), PatchKind::Empty),
    };
    Ok(BlockMeshSpec {
        scale,
        vertices,
        blocks,
        patches,
        default_patch,
    })
}
