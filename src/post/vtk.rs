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
