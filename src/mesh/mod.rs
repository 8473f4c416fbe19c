//! Finite-volume mesh in OpenFOAM polyMesh layout, its ASCII I/O, and the generators of the
//! sample cylinder (O-grid), of test boxes and of blockMeshDict's hex blocks.
pub mod block_mesh;
pub mod cell_size;
pub mod hex_builder;
pub mod io;
pub mod ogrid;
pub mod poly_mesh;

pub use block_mesh::{block_mesh, BlockMeshSpec, BlockPatch, HexBlock};
pub use cell_size::{CellSizeCheck, CellSizeVerdict};
pub use hex_builder::{box_mesh, build_hex_mesh, graded_nodes};
pub use io::{read_poly_mesh, write_poly_mesh};
pub use ogrid::{AnnulusParams, OGridParams};
pub use poly_mesh::{Patch, PatchKind, PolyMesh};
