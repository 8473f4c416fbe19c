//! Parameter sweeps over case keys: each run its own `grit run` process in its own directory
//! (one crash loses one run), K at a time, with a manifest that is rewritten atomically as
//! runs finish, `--resume` after a kill, and two ways onto a cluster that HPC users already
//! have: MPI ranks (cargo feature `mpi`) and Slurm array jobs.
pub mod exec;
pub mod manifest;
#[cfg(feature = "mpi")]
pub mod mpi;
pub mod path;
pub mod plot;
pub mod runner;
pub mod slurm;
pub mod spec;

pub use manifest::{Manifest, RunRecord, Status};
pub use runner::{run_sweep, SweepOptions, SweepReport};
pub use spec::{Mode, Sweep};

/// Ranks of the MPI job this process was started in, from the launcher's environment
/// (OpenMPI, MPICH/Hydra, PMIx, Slurm's srun); 1 when not under a launcher.
pub fn launcher_size() -> usize {
    for var in [
        "OMPI_COMM_WORLD_SIZE",
        "PMI_SIZE",
        "PMIX_SIZE",
        "MPI_LOCALNRANKS",
    ] {
        if let Some(n) = std::env::var(var)
            .ok()
            .and_then(|v| v.trim().parse::<usize>().ok())
        {
            return n;
        }
    }
    1
}
