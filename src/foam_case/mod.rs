//! Reading an OpenFOAM case directory (system/, constant/, 0/) into a grit fluid run.
mod block_mesh_dict;
mod case_dir;
mod cursor;
pub mod dict;
mod set_fields;

pub use case_dir::{is_foam_case, read_case, FoamCase};
use cursor::Cursor;
