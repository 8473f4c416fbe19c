/* grit liggghts-ext: the C ABI of grit's contact kernel (src/dem/contact/ffi.rs), which
 * build.rs compiles from grit's own Rust source into a static library linked into
 * libgrit_wcm.so. LIGGGHTS evaluates every contact with it: the contact maths exist once,
 * in Rust. A Rust test (ffi.rs) checks the constants below against the kernel's. */
#ifndef GRIT_KERNEL_H
#define GRIT_KERNEL_H

#ifdef __cplusplus
extern "C" {
#endif

#define GRIT_KERNEL_ABI_VERSION 1

/* A contact's history: GRIT_KERNEL_HISTORY_LEN doubles of LIGGGHTS's contact history. */
#define GRIT_KERNEL_HISTORY_LEN 6
#define GRIT_KERNEL_STATE 0       /* the state's code (below) */
#define GRIT_KERNEL_SQRT_A 1      /* sqrt of the contact radius [m^0.5] */
#define GRIT_KERNEL_DELTA_BREAK 2 /* overlap below which the contact ends [m] */
#define GRIT_KERNEL_XI 3          /* tangential spring, 3 values (negated for the partner) */

/* Contact states. */
#define GRIT_KERNEL_OPEN 0
#define GRIT_KERNEL_ADHESIVE 1
#define GRIT_KERNEL_BOND 2
#define GRIT_KERNEL_HERTZ 3

/* Normal models (ids of the registry in src/dem/contact/normal/mod.rs). */
#define GRIT_KERNEL_MODEL_WCM 0
#define GRIT_KERNEL_MODEL_DMT 1

/* One contact seen from body i, in grit's conventions. */
typedef struct {
    double n[3];     /* unit normal from i towards j (or the wall) */
    double delta;    /* overlap [m], positive in compression */
    double v_rel[3]; /* velocity of i's contact point relative to j's [m/s] */
    double r_eff;    /* R* (a wall: R_i) */
    double m_eff;    /* m* (a wall: m_i) */
} grit_kernel_contact;

/* Force on body i, n x F_t (each body's torque is its lever arm R - delta/2 times this),
 * and the elastic normal force. */
typedef struct {
    double f[3];
    double m[3];
    double f_el;
} grit_kernel_force_out;

typedef struct grit_kernel_law grit_kernel_law;

int grit_kernel_abi_version(void);
/* The law of normal model `model` for Y*, G*, surface energy w, friction mu and LIGGGHTS's
 * damping ratio beta (<= 0); NULL for an unknown model. */
grit_kernel_law *grit_kernel_law_new(unsigned model, double y_eff, double g_eff, double w,
                                     double mu, double beta);
void grit_kernel_law_free(grit_kernel_law *law);
/* Force of one contact; advances `hist` when update != 0. Returns 1 when the contact is
 * closed after this step (out set), 0 when open (with update, hist cleared). */
int grit_kernel_force(const grit_kernel_law *law, int cemented, const grit_kernel_contact *c,
                      double *hist, double dt, int update, grit_kernel_force_out *out);
/* Cementation of one contact (WCM: an adhesive contact becomes a bond). */
void grit_kernel_cement(unsigned model, double *hist);
/* Put a closed contact in state `state`: 1 set, 0 open or no such state for the model,
 * -1 unknown model or state. */
int grit_kernel_set_state(unsigned model, double *hist, int state);

#ifdef __cplusplus
}
#endif

#endif
