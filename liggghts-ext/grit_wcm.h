/* grit liggghts-ext: C entry points of the extension (loaded next to libliggghts).
 * `lmp` is the handle lammps_open / lammps_open_no_mpi returned.
 * Functions returning int return 0 on success and a negative code on failure;
 * grit_wcm_last_error() then says why. */
#ifndef GRIT_WCM_H
#define GRIT_WCM_H

#ifdef __cplusplus
extern "C" {
#endif

/* Version of this C interface (bumped when a signature changes). */
int grit_wcm_abi_version(void);
/* Register the `wcm` keywords and model combinations in the factories (idempotent;
 * also done by a static initializer when the library is loaded). */
void grit_wcm_register(void);
/* Cementation: every existing contact becomes a bond (particle-wall ones too when
 * include_walls != 0); every later contact is Hertz. */
int grit_wcm_cement(void *lmp, int include_walls);
int grit_wcm_is_cemented_c(void *lmp);
/* External per-atom forces by atom tag (3 per entry, n entries), added every step by
 * `fix ID group external pf/callback 1 1` (fix_id) until replaced; they act from the next
 * half-step on (the total force of the last step takes the difference at once). */
int grit_wcm_set_external_forces(void *lmp, const char *fix_id, int n, const int *tags,
                                 const double *forces);
/* Per-atom bond and contact counts from the pair contact history, indexed by tag:
 * n_b[tag] bonds, n_c[tag] unbonded (JKR or Hertz) contacts, for tags < len.
 * Also returns the totals of pair bonds and contacts in *n_bonds, *n_contacts.
 * Summed over every rank (collective). */
int grit_wcm_counts(void *lmp, int len, int *n_b, int *n_c, long *n_bonds, long *n_contacts);
/* Normal state (grit_wcm State: 0 none, 1 JKR, 2 bond, 3 Hertz) and contact radius of the
 * pair history entry between tags ti and tj; -1 when there is none (over every rank,
 * collective). */
int grit_wcm_pair_state(void *lmp, int ti, int tj, double *a);
/* Set the normal state of the pair history entries between tags ti[k] and tj[k] to
 * states[k] (0-3 as above) where the pair is in contact (state not 0); every rank's
 * entries (collective). Returns the number of pairs set, each counted once, or a negative
 * code. The forces follow the new states from the next force evaluation on. */
long grit_wcm_set_pair_states(void *lmp, int n, const int *ti, const int *tj, const int *states);
/* State, contact radius and tangential spring of the primitive wall fix `fix_id` with atom
 * tag (from the rank that owns the atom, collective); -1 when there is none. */
int grit_wcm_wall_state(void *lmp, const char *fix_id, int tag, double *a, double *xi3);
/* Lowest and highest node height of the mesh of fix `fix_id` (mesh/surface styles; over
 * every rank's elements, collective). */
int grit_wcm_mesh_z_range(void *lmp, const char *fix_id, double *zmin, double *zmax);
/* The force and torque totals of every mesh/surface/stress fix (what f_ID[1..6] read):
 * mode 0 sets them to zero on this rank, mode 1 sums them over the ranks (collective).
 * LIGGGHTS's run set-up adds this rank's wall forces to the totals the last step left, so
 * a run whose set-up should give the totals of the current state goes: mode 0, `run 0`,
 * mode 1, then `run N pre no`. */
int grit_wcm_mesh_stress(void *lmp, int mode);
/* MPI on MPI_COMM_WORLD, for a worker started alone or by mpirun: initialise MPI unless
 * something already has, and give this process's rank and the number of ranks. */
int grit_wcm_mpi_init(int *rank, int *size);
/* Broadcast n bytes from rank 0 to every rank (collective). idle != 0: the other ranks
 * sleep while they wait (for a request from grit) instead of spinning on a core. */
int grit_wcm_mpi_bcast(void *buf, long n, int idle);
/* MPI_Finalize, once, after the last instance is closed. */
void grit_wcm_mpi_finalize(void);
/* Every atom of every rank, on rank 0 (collective): GRIT_WCM_GATHER_WIDTH doubles per atom,
 * tag, x[3], v[3], f[3], omega[3], radius, rmass, in rank order. Returns the atom count on
 * rank 0 and 0 on the others (negative on failure); *rows stays valid until the next call. */
#define GRIT_WCM_GATHER_WIDTH 15
long grit_wcm_gather(void *lmp, const double **rows);
/* Drop the per-instance state (call before lammps_close). */
void grit_wcm_forget(void *lmp);
const char *grit_wcm_last_error(void);

#ifdef __cplusplus
}
#endif

#endif
