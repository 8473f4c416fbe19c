//! VTK particle files (legacy binary, opened by ParaView): points with radius, velocity,
//! N_b, N_c, ring id and size class.
use crate::dem::{ContactCounts, Vec3};
use crate::error::{GritError, Result};
use std::path::Path;
use vtkio::model::*;

pub struct ParticleFields<'a> {
    pub id: &'a [u64],
    pub x: &'a [Vec3],
    pub v: &'a [Vec3],
    pub r: &'a [f64],
    pub class: &'a [u16],
    pub counts: &'a ContactCounts,
    /// Ring id (1-based; 0 outside the sample).
    pub ring: &'a [u32],
}

pub fn write_particles(path: &Path, title: &str, p: &ParticleFields) -> Result<()> {
    let n = p.x.len();
    let points: Vec<f64> = p.x.iter().flat_map(|x| x.iter().copied()).collect();
    let cells = Cells {
        cell_verts: VertexNumbers::Legacy {
            num_cells: n as u32,
            vertices: (0..n as u32).flat_map(|i| [1, i]).collect(),
        },
        types: vec![CellType::Vertex; n],
    };
    let vel: Vec<f64> = p.v.iter().flat_map(|v| v.iter().copied()).collect();
    let attrs = Attributes {
        point: vec![
            Attribute::scalars("radius", 1).with_data(p.r.to_vec()),
            Attribute::vectors("velocity").with_data(vel),
            Attribute::scalars("N_b", 1)
                .with_data(p.counts.n_b.iter().map(|&b| b as i32).collect::<Vec<_>>()),
            Attribute::scalars("N_c", 1)
                .with_data(p.counts.n_c.iter().map(|&b| b as i32).collect::<Vec<_>>()),
            Attribute::scalars("ring", 1)
                .with_data(p.ring.iter().map(|&b| b as i32).collect::<Vec<_>>()),
            Attribute::scalars("class", 1)
                .with_data(p.class.iter().map(|&b| b as i32).collect::<Vec<_>>()),
            Attribute::scalars("id", 1)
                .with_data(p.id.iter().map(|&b| b as i64).collect::<Vec<_>>()),
        ],
        cell: vec![],
    };
    let vtk = Vtk {
        version: Version::new((4, 2)),
        title: title.to_string(),
        byte_order: ByteOrder::BigEndian,
        file_path: None,
        data: DataSet::inline(UnstructuredGridPiece {
            points: points.into(),
            cells,
            data: attrs,
        }),
    };
    vtk.export(path).map_err(|e| {
        GritError::io(
            format!("When writing {}", path.display()),
            std::io::Error::other(format!("{e:?}")),
        )
    })
}

/// Point lists of the cells as VTK hexahedra (8 points: a face, then the points joined to it
/// by an edge), or `None` for a cell that is not a hexahedron (6 quads, 8 points).
fn hex_cells(mesh: &crate::mesh::PolyMesh) -> Vec<Option<[usize; 8]>> {
    (0..mesh.n_cells())
        .map(|c| {
            let faces = mesh.cell_faces_of(c);
            if faces.len() != 6 || faces.iter().any(|&f| mesh.faces[f].len() != 4) {
                return None;
            }
            let f0 = faces[0];
            // VTK wants the base face's normal pointing into the cell (towards points 4-7):
            // a face's point order gives a normal out of its owner.
            let mut base: Vec<usize> = mesh.faces[f0].clone();
            if mesh.owner[f0] == c {
                base.reverse();
            }
            let mut hex = [0usize; 8];
            for (k, &v) in base.iter().enumerate() {
                hex[k] = v;
                let mut found = None;
                'faces: for &f in &faces[1..] {
                    let pts = &mesh.faces[f];
                    for i in 0..4 {
                        let (a, b) = (pts[i], pts[(i + 1) % 4]);
                        let w = if a == v {
                            b
                        } else if b == v {
                            a
                        } else {
                            continue;
                        };
                        if !base.contains(&w) {
                            found = Some(w);
                            break 'faces;
                        }
                    }
                }
                hex[k + 4] = found?;
            }
            Some(hex)
        })
        .collect()
}

/// The cell fields of a fluid VTK file.
pub struct FluidCellFields<'a> {
    pub eps: &'a [f64],
    pub u: &'a [Vec3],
    pub p: &'a [f64],
    /// Cell-averaged particle velocity U_s.
    pub u_p: &'a [Vec3],
    /// Two phases: the name of phase 1 and its volume fraction α.
    pub alpha: Option<(&'a str, &'a [f64])>,
}

/// Fluid cells in a legacy VTK file: void fraction, U, p, the cell-averaged particle velocity
/// and, for two phases, alpha. Non-hexahedral cells are skipped (the O-grid has none).
pub fn write_fluid_cells(
    path: &Path,
    title: &str,
    mesh: &crate::mesh::PolyMesh,
    f: &FluidCellFields,
) -> Result<()> {
    let FluidCellFields {
        eps,
        u,
        p,
        u_p,
        alpha,
    } = *f;
    let hexes = hex_cells(mesh);
    let keep: Vec<usize> = (0..mesh.n_cells())
        .filter(|&c| hexes[c].is_some())
        .collect();
    let points: Vec<f64> = mesh.points.iter().flat_map(|x| x.iter().copied()).collect();
    let mut vertices = Vec::with_capacity(keep.len() * 9);
    for &c in &keep {
        vertices.push(8u32);
        vertices.extend(hexes[c].expect("kept").iter().map(|&v| v as u32));
    }
    let cells = Cells {
        cell_verts: VertexNumbers::Legacy {
            num_cells: keep.len() as u32,
            vertices,
        },
        types: vec![CellType::Hexahedron; keep.len()],
    };
    let pick = |v: &[f64]| keep.iter().map(|&c| v[c]).collect::<Vec<f64>>();
    let pick3 = |v: &[Vec3]| keep.iter().flat_map(|&c| v[c]).collect::<Vec<f64>>();
    let mut cell = vec![
        Attribute::scalars("voidfraction", 1).with_data(pick(eps)),
        Attribute::vectors("U").with_data(pick3(u)),
        Attribute::scalars("p", 1).with_data(pick(p)),
        Attribute::vectors("Us").with_data(pick3(u_p)),
    ];
    // Two phases: the volume fraction of phase 1 as OpenFOAM names it (alpha.<phase1>).
    if let Some((name, a)) = alpha {
        cell.push(Attribute::scalars(format!("alpha.{name}"), 1).with_data(pick(a)));
    }
    let attrs = Attributes {
        point: vec![],
        cell,
    };
    let vtk = Vtk {
        version: Version::new((4, 2)),
        title: title.to_string(),
        byte_order: ByteOrder::BigEndian,
        file_path: None,
        data: DataSet::inline(UnstructuredGridPiece {
            points: points.into(),
            cells,
            data: attrs,
        }),
    };
    vtk.export(path).map_err(|e| {
        GritError::io(
            format!("When writing {}", path.display()),
            std::io::Error::other(format!("{e:?}")),
        )
    })
}
