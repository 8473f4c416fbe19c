//! Snapshots of the native DEM state (particles, contact histories with their bonds, walls,
//! time): written atomically (write, then rename), read back bit for bit.
use super::NativeDem;
use crate::error::{GritError, Result};
use std::io::{BufReader, BufWriter, Write};
use std::path::Path;

/// Format tag: bump when the layout of the DEM state changes.
const MAGIC: &str = "grit-native-dem-v3";

pub fn save(dem: &NativeDem, path: &Path) -> Result<()> {
    let tmp = path.with_extension("tmp");
    let err =
        |e: std::io::Error| GritError::io(format!("When writing snapshot {}", path.display()), e);
    {
        let mut w = BufWriter::new(std::fs::File::create(&tmp).map_err(err)?);
        bincode::serialize_into(&mut w, &(MAGIC, dem))
            .map_err(|e| err(std::io::Error::other(e.to_string())))?;
        w.flush().map_err(err)?;
        w.get_ref().sync_all().map_err(err)?;
    }
    std::fs::rename(&tmp, path).map_err(err)
}

pub fn load(path: &Path) -> Result<NativeDem> {
    let err = |m: String| GritError::CaseFile {
        path: path.display().to_string(),
        message: m,
    };
    let f = std::fs::File::open(path)
        .map_err(|e| GritError::io(format!("When reading snapshot {}", path.display()), e))?;
    // The format name first: an older format is named, not misread.
    let mut r = BufReader::new(f);
    let magic: String = bincode::deserialize_from(&mut r)
        .map_err(|e| err(format!("not a grit DEM snapshot ({e})")))?;
    if magic != MAGIC {
        return Err(err(format!(
            "snapshot format {magic}, this grit reads {MAGIC}: write it again with this grit"
        )));
    }
    bincode::deserialize_from(&mut r).map_err(|e| err(format!("damaged snapshot ({e})")))
}
