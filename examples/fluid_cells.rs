//! The fluid cells of a grit fluid VTK file as a table: centre radius r (from the axis
//! x = y = 0) and height z, every scalar (void fraction, p, alpha.<phase> for two phases) and
//! the radial, azimuthal and axial components of every vector (U, Us), sorted by r, then z. For looking at where an injected fluid is, cell by cell:
//!
//!     cargo run --release --example fluid_cells -- RUN/vtk/fluid_<step>_produce_end.vtk
use vtkio::model::{Attribute, DataArray, DataSet, Piece, VertexNumbers};

fn values(a: &DataArray) -> Vec<f64> {
    a.data.clone().cast_into::<f64>().expect("numeric data")
}

fn main() {
    let path = std::env::args()
        .nth(1)
        .expect("usage: fluid_cells FLUID_VTK");
    let vtk = vtkio::Vtk::import(&path).unwrap_or_else(|e| panic!("{path}: {e:?}"));
    let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
        panic!("{path}: not an unstructured grid")
    };
    let Piece::Inline(piece) = &pieces[0] else {
        panic!("{path}: no inline piece")
    };
    let pts: Vec<f64> = piece
        .points
        .clone()
        .cast_into::<f64>()
        .expect("numeric points");
    let VertexNumbers::Legacy { vertices, .. } = &piece.cells.cell_verts else {
        panic!("{path}: not legacy cells")
    };
    // Cell centres as the mean of their 8 vertices (the O-grid's hexahedra).
    let mut centres = Vec::new();
    let mut k = 0;
    while k < vertices.len() {
        let n = vertices[k] as usize;
        let mut c = [0.0; 3];
        for &v in &vertices[k + 1..k + 1 + n] {
            for d in 0..3 {
                c[d] += pts[3 * v as usize + d] / n as f64;
            }
        }
        centres.push(c);
        k += n + 1;
    }
    let mut names = Vec::new();
    let mut cols = Vec::new();
    for a in &piece.data.cell {
        if let Attribute::DataArray(d) = a {
            let v = values(d);
            if v.len() == centres.len() {
                names.push(d.name.clone());
                cols.push(v);
            } else if v.len() == 3 * centres.len() {
                // Radial (outward), azimuthal and axial components at each centre.
                let comp = |k: usize| -> Vec<f64> {
                    v.chunks(3)
                        .zip(&centres)
                        .map(|(u, c)| {
                            let r = c[0].hypot(c[1]).max(1e-300);
                            let (er, et) = ([c[0] / r, c[1] / r], [-c[1] / r, c[0] / r]);
                            match k {
                                0 => u[0] * er[0] + u[1] * er[1],
                                1 => u[0] * et[0] + u[1] * et[1],
                                _ => u[2],
                            }
                        })
                        .collect()
                };
                for (k, axis) in ["r", "theta", "z"].iter().enumerate() {
                    names.push(format!("{}_{axis}", d.name));
                    cols.push(comp(k));
                }
            }
        }
    }
    println!("{}: {}", path, vtk.title);
    println!("r_mm,z_mm,{}", names.join(","));
    let mut order: Vec<usize> = (0..centres.len()).collect();
    let r = |c: &[f64; 3]| c[0].hypot(c[1]);
    order.sort_by(|&a, &b| {
        (r(&centres[a]), centres[a][2])
            .partial_cmp(&(r(&centres[b]), centres[b][2]))
            .expect("finite centres")
    });
    for i in order {
        let c = centres[i];
        let row: Vec<String> = cols.iter().map(|v| format!("{:.4e}", v[i])).collect();
        println!("{:.3},{:.3},{}", r(&c) * 1e3, c[2] * 1e3, row.join(","));
    }
}
