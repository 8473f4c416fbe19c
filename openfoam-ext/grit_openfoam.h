/* grit OpenFOAM plugin: C ABI of the model-A (VOF) solver in gritFoam.C.
 *
 * One handle per case directory. Every entry point returns 0 on success and nonzero on
 * failure, with the message in grit_of_last_error(); nothing calls exit(). OpenFOAM is not
 * thread-safe: drive every handle from one thread. WM_PROJECT_DIR must be set before this
 * library (and with it libOpenFOAM.so) is loaded.
 *
 * Arrays: cell fields are n_cells scalars or 3 n_cells doubles (x0 y0 z0 x1 ...). Face fluxes
 * are n_faces doubles in polyMesh order (internal faces, then each patch's faces; faces of
 * empty patches are 0).
 */
#ifndef GRIT_OPENFOAM_H
#define GRIT_OPENFOAM_H

#ifdef __cplusplus
extern "C" {
#endif

/* 2: constant/gritProperties needs voidFractionRate (positions | solidFlux). */
#define GRIT_OF_ABI_VERSION 2
/* Number of doubles grit_of_post_solve writes into its report array. */
#define GRIT_OF_REPORT_LEN 16

typedef struct GritOf GritOf;

int grit_of_abi_version(void);

/* Open the case (system/, constant/, 0/ as written by grit's src/openfoam). Returns NULL on
 * failure with the message copied into err (err_len bytes, NUL-terminated). */
GritOf* grit_of_create(const char* case_dir, char* err, int err_len);
void grit_of_destroy(GritOf* h);
const char* grit_of_last_error(const GritOf* h);

/* n_cells, n_faces, n_internal_faces, two_phase (0/1). */
int grit_of_sizes(const GritOf* h, int* out4);
double grit_of_time(const GritOf* h);
int grit_of_set_dt(GritOf* h, double dt);

/* Start a time step with this step's coupling fields (eps [n], ksl [n], f_explicit [3n],
 * u_p_avg [3n]); two-phase runs then solve the alpha equation (MULES). */
int grit_of_pre_solve(GritOf* h, const double* eps, const double* ksl,
                      const double* f_explicit, const double* u_p_avg);
int grit_of_momentum_predictor(GritOf* h);
int grit_of_pressure_corrector(GritOf* h);
/* Derived fields; writes GRIT_OF_REPORT_LEN doubles:
 * [0] U initial residual (max cmpt) [1] U final [2] U iterations (max cmpt)
 * [3] p first initial [4] p first final [5] p first iterations
 * [6] p last initial [7] p last final [8] p last iterations [9] p iterations (sum)
 * [10] continuity error max |div(phi) + V ddt(eps)| dt / V  [11] max 0.5 dt sum|phi| / V
 * [12] min alpha [13] max alpha [14] sum(eps alpha V) [15] sum(eps (1 - alpha) V) */
int grit_of_post_solve(GritOf* h, double* report, int n);

/* Cell fields: "U" "p" "p_rgh" "alpha" "grad_p" "div_tau" "C" "V" "rho" "mu" "eps". */
int grit_of_get_cell_field(const GritOf* h, const char* name, double* out, int n_values);
/* Initial conditions before the first step: "U" (3n), "alpha" (n). */
int grit_of_set_cell_field(GritOf* h, const char* name, const double* values, int n_values);
/* Face fluxes [m^3/s]: "phi" (superficial volumetric), "alphaPhi" (phase 1), "phiAlpha" (the
 * volumetric flux the alpha equation of this step used; phase 2 moved phiAlpha - alphaPhi). */
int grit_of_get_face_flux(const GritOf* h, const char* name, double* out, int n_values);

#ifdef __cplusplus
}
#endif
#endif
