// grit liggghts-ext: registers the weak cement model into Debian's unmodified
// libliggghts 3.8 at load time and exports the C entry points of grit_wcm.h.
//
// Built by grit's build.rs (cargo feature `liggghts`) against /usr/include/liggghts,
// with the generated style_*.h headers libliggghts-dev lacks. No LIGGGHTS source here.

// pair_gran_base.h includes the stub fix_insert_stream_predefined.h: the real class first
#include "fix_insert_stream.h"
#include "pair.h"
#include "comm.h"
#include "memory.h"
#include "granular_pair_style.h"
#include "granular_wall.h"
#include "contact_models.h"
#include "pair_gran_base.h"
#include "fix_wall_gran_base.h"

#include "atom.h"
#include "error.h"
#include "fix_external.h"
#include "fix_mesh.h"
#include "fix_mesh_surface.h"
#include "mesh_module_stress.h"
#include "abstract_mesh.h"
#include "fix_property_atom.h"
#include "fix_property_global.h"
#include "fix_wall_gran.h"
#include "force.h"
#include "global_properties.h"
#include "lammps.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair_gran.h"
#include "update.h"

#include <algorithm>
#include <climits>
#include <cstring>
#include <unistd.h>
#include <map>
#include <string>

#include "grit_wcm.h"
#include "grit_models.h"

#define GRIT_WCM_API extern "C" __attribute__((visibility("default")))

using namespace LAMMPS_NS;
using namespace LIGGGHTS;
using namespace LIGGGHTS::ContactModels;

namespace grit_wcm {

static std::map<LAMMPS *, Instance> &instances() {
    static std::map<LAMMPS *, Instance> m;
    return m;
}

Instance *instance(LAMMPS *lmp) { return &instances()[lmp]; }

int normal_model(LAMMPS *lmp) {
    Fix *f = lmp->modify->find_fix_property("gritNormalModel", "property/global", "scalar", 0, 0, "model grit", false);
    return f ? (int)static_cast<FixPropertyGlobal *>(f)->compute_scalar() : GRIT_KERNEL_MODEL_WCM;
}

static std::string &last_error() {
    static std::string e;
    return e;
}

static int fail(int code, const std::string &msg) {
    last_error() = msg;
    return code;
}

template<typename CM>
static PairStyles::IGranularPairStyle *create_pair(LAMMPS *lmp, PairGran *parent, const int64_t hash) {
    return new PairStyles::Granular<CM>(lmp, parent, hash);
}

template<typename CM>
static Walls::IGranularWall *create_wall(LAMMPS *lmp, FixWallGran *parent, const int64_t hash) {
    return new Walls::Granular<CM>(lmp, parent, hash);
}

// Every normal x tangential x cohesion x rolling x surface combination must be
// registered explicitly: the generic fallback only knows the stock ids.
template<int M, int T, int C, int R, int S>
static void register_combination() {
    typedef GranStyle<M, T, C, R, S> Style;
    typedef ContactModel<Style> CM;
    PairStyles::Factory::instance().addStyle("gran", Style::HASHCODE, &create_pair<CM>);
    Walls::Factory::instance().addStyle("gran", Style::HASHCODE, &create_wall<CM>);
}

static bool registered = false;

static void register_all() {
    if (registered) return;
    registered = true;
    ContactModels::Factory &f = ContactModels::Factory::instance();
    f.addNormalModel("grit", GRIT);
    register_combination<GRIT, TANGENTIAL_OFF, COHESION_OFF, ROLLING_OFF, SURFACE_DEFAULT>();
}

// Registration at dlopen.
struct AutoRegister {
    AutoRegister() { register_all(); }
};
static AutoRegister auto_register;

// fix external pf/callback: fill fext for local atoms from the per-tag table.
static void external_callback(void *ptr, bigint, int nlocal, int *tag, double **, double **fext) {
    Instance *inst = static_cast<Instance *>(ptr);
    const std::vector<double> &f = inst->fext;
    const size_t ntag = f.size() / 3;
    for (int i = 0; i < nlocal; ++i) {
        const size_t t = (size_t)tag[i];
        if (t < ntag) {
            fext[i][0] = f[3 * t];
            fext[i][1] = f[3 * t + 1];
            fext[i][2] = f[3 * t + 2];
        } else {
            fext[i][0] = fext[i][1] = fext[i][2] = 0.0;
        }
    }
}

// The rank that found a per-atom or per-pair value broadcasts its n values to every rank
// (collective); returns false when no rank found one.
static bool from_owner(LAMMPS *lmp, bool found, double *vals, int n) {
    int me = 0, owner = -1;
    MPI_Comm_rank(lmp->world, &me);
    const int mine = found ? me : -1;
    MPI_Allreduce(&mine, &owner, 1, MPI_INT, MPI_MAX, lmp->world);
    if (owner < 0) return false;
    MPI_Bcast(vals, n, MPI_DOUBLE, owner, lmp->world);
    return true;
}

static PairGran *pair_gran(LAMMPS *lmp) {
    if (!lmp->force->pair || !lmp->force->pair_style) return NULL;
    if (std::strncmp(lmp->force->pair_style, "gran", 4) != 0) return NULL;
    return static_cast<PairGran *>(lmp->force->pair);
}

}  // namespace grit_wcm

using namespace grit_wcm;

GRIT_WCM_API int grit_wcm_abi_version(void) { return 4; }

GRIT_WCM_API void grit_wcm_register(void) { register_all(); }

GRIT_WCM_API int grit_wcm_cement(void *ptr, int include_walls) {
    LAMMPS *lmp = static_cast<LAMMPS *>(ptr);
    Instance *inst = instance(lmp);
    inst->cemented = true;
    inst->cement_walls = include_walls != 0;
    // Eagerly cement the pair contacts (the kernel also does it lazily, which covers walls
    // and contacts on other ranks).
    PairGran *pg = pair_gran(lmp);
    if (!pg || inst->pair_state_offset < 0 || !pg->list || !pg->listgranhistory) return 0;
    NeighList *list = pg->list;
    const int dnum = pg->dnum();
    for (int ii = 0; ii < list->inum; ++ii) {
        const int i = list->ilist[ii];
        double *hist = pg->listgranhistory->firstdouble[i];
        for (int jj = 0; jj < list->numneigh[i]; ++jj) {
            grit_kernel_cement((unsigned)normal_model(lmp), &hist[dnum * jj + inst->pair_state_offset]);
        }
    }
    return 0;
}

GRIT_WCM_API int grit_wcm_is_cemented_c(void *ptr) {
    return instance(static_cast<LAMMPS *>(ptr))->cemented ? 1 : 0;
}

GRIT_WCM_API int grit_wcm_set_external_forces(void *ptr, const char *fix_id, int n, const int *tags,
                                              const double *forces) {
    LAMMPS *lmp = static_cast<LAMMPS *>(ptr);
    Instance *inst = instance(lmp);
    const int ifix = lmp->modify->find_fix(fix_id);
    if (ifix < 0) return fail(-1, std::string("no fix with id ") + fix_id);
    Fix *fix = lmp->modify->fix[ifix];
    if (std::strcmp(fix->style, "external") != 0)
        return fail(-2, std::string("fix ") + fix_id + " is not of style external");
    int maxtag = 0;
    for (int k = 0; k < n; ++k) {
        if (tags[k] < 0) return fail(-3, "negative atom tag");
        if (tags[k] > maxtag) maxtag = tags[k];
    }
    std::vector<double> fext(3 * (size_t)(maxtag + 1), 0.0);
    for (int k = 0; k < n; ++k)
        for (int d = 0; d < 3; ++d) fext[3 * (size_t)tags[k] + d] = forces[3 * k + d];
    // The new forces act from the next half-step on: the total force of the last step
    // carries the old ones (a run without set-up integrates with it first), so it takes
    // the difference now; a set-up recomputes it with the new ones anyway.
    const std::vector<double> &old = inst->fext;
    Atom *atom = lmp->atom;
    for (int i = 0; i < atom->nlocal; ++i) {
        const size_t t = (size_t)atom->tag[i];
        for (int d = 0; d < 3; ++d) {
            const double was = 3 * t + d < old.size() ? old[3 * t + d] : 0.0;
            const double now = 3 * t + d < fext.size() ? fext[3 * t + d] : 0.0;
            atom->f[i][d] += now - was;
        }
    }
    inst->fext.swap(fext);
    static_cast<FixExternal *>(fix)->set_callback(&external_callback, inst);
    return 0;
}

GRIT_WCM_API int grit_wcm_counts(void *ptr, int len, int *n_b, int *n_c, long *n_bonds, long *n_contacts) {
    LAMMPS *lmp = static_cast<LAMMPS *>(ptr);
    Instance *inst = instance(lmp);
    for (int t = 0; t < len; ++t) n_b[t] = n_c[t] = 0;
    *n_bonds = *n_contacts = 0;
    PairGran *pg = pair_gran(lmp);
    if (!pg) return fail(-1, "pair style is not gran");
    if (inst->pair_state_offset < 0) return fail(-2, "pair style gran does not use model grit");
    if (!pg->list || !pg->listgranhistory) return 0;  // before the first run
    if (lmp->force->newton_pair) return fail(-3, "counts need newton_pair off");
    const int model = normal_model(lmp);
    NeighList *list = pg->list;
    const int dnum = pg->dnum();
    const int nlocal = lmp->atom->nlocal;
    const int *tag = lmp->atom->tag;
    for (int ii = 0; ii < list->inum; ++ii) {
        const int i = list->ilist[ii];
        const double *hist = pg->listgranhistory->firstdouble[i];
        const int *jlist = list->firstneigh[i];
        for (int jj = 0; jj < list->numneigh[i]; ++jj) {
            double h[GRIT_KERNEL_HISTORY_LEN];
            std::memcpy(h, &hist[dnum * jj + inst->pair_state_offset], sizeof h);
            if ((int)h[GRIT_KERNEL_STATE] == GRIT_KERNEL_OPEN) continue;
            if (inst->cemented) grit_kernel_cement((unsigned)model, h);
            const int s = (int)h[GRIT_KERNEL_STATE];
            const int j = jlist[jj] & NEIGHMASK;
            int *cnt = (s == GRIT_KERNEL_BOND) ? n_b : n_c;
            // newton off: a pair with a ghost is also in the other owner's list
            if (tag[i] < len) cnt[tag[i]]++;
            if (j < nlocal) {
                if (tag[j] < len) cnt[tag[j]]++;
                if (s == GRIT_KERNEL_BOND) (*n_bonds)++; else (*n_contacts)++;
            } else if (tag[i] < tag[j]) {
                if (s == GRIT_KERNEL_BOND) (*n_bonds)++; else (*n_contacts)++;
            }
        }
    }
    // a pair across two ranks: each owner counted its own atom, the lower tag the pair
    MPI_Allreduce(MPI_IN_PLACE, n_b, len, MPI_INT, MPI_SUM, lmp->world);
    MPI_Allreduce(MPI_IN_PLACE, n_c, len, MPI_INT, MPI_SUM, lmp->world);
    MPI_Allreduce(MPI_IN_PLACE, n_bonds, 1, MPI_LONG, MPI_SUM, lmp->world);
    MPI_Allreduce(MPI_IN_PLACE, n_contacts, 1, MPI_LONG, MPI_SUM, lmp->world);
    return 0;
}

GRIT_WCM_API int grit_wcm_pair_state(void *ptr, int ti, int tj, double *a) {
    LAMMPS *lmp = static_cast<LAMMPS *>(ptr);
    Instance *inst = instance(lmp);
    PairGran *pg = pair_gran(lmp);
    if (!pg || inst->pair_state_offset < 0 || !pg->list || !pg->listgranhistory) return -1;
    NeighList *list = pg->list;
    const int dnum = pg->dnum();
    const int *tag = lmp->atom->tag;
    double found[2] = {-1.0, 0.0};  // state, contact radius
    for (int ii = 0; ii < list->inum && found[0] < 0; ++ii) {
        const int i = list->ilist[ii];
        const int *jlist = list->firstneigh[i];
        for (int jj = 0; jj < list->numneigh[i]; ++jj) {
            const int j = jlist[jj] & NEIGHMASK;
            if ((tag[i] == ti && tag[j] == tj) || (tag[i] == tj && tag[j] == ti)) {
                const double *h = &pg->listgranhistory->firstdouble[i][dnum * jj];
                found[0] = h[inst->pair_state_offset];
                found[1] = h[inst->pair_state_offset + GRIT_KERNEL_SQRT_A] * h[inst->pair_state_offset + GRIT_KERNEL_SQRT_A];
                break;
            }
        }
    }
    if (!from_owner(lmp, found[0] >= 0, found, 2)) return -1;
    if (a) *a = found[1];
    return (int)found[0];
}

GRIT_WCM_API long grit_wcm_set_pair_states(void *ptr, int n, const int *ti, const int *tj,
                                           const int *states) {
    LAMMPS *lmp = static_cast<LAMMPS *>(ptr);
    Instance *inst = instance(lmp);
    PairGran *pg = pair_gran(lmp);
    if (!pg || inst->pair_state_offset < 0 || !pg->list || !pg->listgranhistory)
        return fail(-1, "the pair style is not gran with model grit (no pair history)");
    const int model = normal_model(lmp);
    std::map<std::pair<int, int>, int> want;
    for (int k = 0; k < n; ++k) {
        if (states[k] < GRIT_KERNEL_OPEN || states[k] > GRIT_KERNEL_HERTZ) return fail(-2, "pair state out of range");
        want[std::make_pair(std::min(ti[k], tj[k]), std::max(ti[k], tj[k]))] = states[k];
    }
    NeighList *list = pg->list;
    const int dnum = pg->dnum();
    const int *tag = lmp->atom->tag;
    const int nlocal = lmp->atom->nlocal;
    long set = 0;
    for (int ii = 0; ii < list->inum; ++ii) {
        const int i = list->ilist[ii];
        const int *jlist = list->firstneigh[i];
        for (int jj = 0; jj < list->numneigh[i]; ++jj) {
            const int j = jlist[jj] & NEIGHMASK;
            const std::pair<int, int> key(std::min(tag[i], tag[j]), std::max(tag[i], tag[j]));
            const std::map<std::pair<int, int>, int>::const_iterator w = want.find(key);
            if (w == want.end()) continue;
            double *h = &pg->listgranhistory->firstdouble[i][dnum * jj];
            if (grit_kernel_set_state((unsigned)model, &h[inst->pair_state_offset], w->second) != 1) continue;
            // newton off: a pair across ranks sits in both ranks' lists; count it once
            if (j < nlocal || tag[i] < tag[j]) ++set;
        }
    }
    MPI_Allreduce(MPI_IN_PLACE, &set, 1, MPI_LONG, MPI_SUM, lmp->world);
    return set;
}

GRIT_WCM_API int grit_wcm_wall_state(void *ptr, const char *fix_id, int t, double *a, double *xi3) {
    LAMMPS *lmp = static_cast<LAMMPS *>(ptr);
    const int ifix = lmp->modify->find_fix(fix_id);
    if (ifix < 0) return fail(-2, std::string("no fix with id ") + fix_id);
    Fix *fix = lmp->modify->fix[ifix];
    if (std::strncmp(fix->style, "wall/gran", 9) != 0) return fail(-3, "not a wall/gran fix");
    FixWallGran *wall = static_cast<FixWallGran *>(fix);
    const int off = wall->get_history_offset("grit_state");
    const std::string hist_id = std::string("history_") + fix_id;
    const int ih = lmp->modify->find_fix(hist_id.c_str());
    if (off < 0 || ih < 0) return fail(-4, "wall has no model grit history");
    FixPropertyAtom *hist = static_cast<FixPropertyAtom *>(lmp->modify->fix[ih]);
    double found[5] = {-1.0, 0.0, 0.0, 0.0, 0.0};  // state, contact radius, spring
    for (int i = 0; i < lmp->atom->nlocal; ++i) {
        if (lmp->atom->tag[i] != t) continue;
        const double *h = hist->array_atom[i];
        found[0] = h[off + GRIT_KERNEL_STATE];
        found[1] = h[off + GRIT_KERNEL_SQRT_A] * h[off + GRIT_KERNEL_SQRT_A];
        for (int d = 0; d < 3; ++d) found[2 + d] = h[off + GRIT_KERNEL_XI + d];
        break;
    }
    if (!from_owner(lmp, found[0] >= 0, found, 5)) return -1;
    if (a) *a = found[1];
    if (xi3)
        for (int d = 0; d < 3; ++d) xi3[d] = found[2 + d];
    return (int)found[0];
}

GRIT_WCM_API int grit_wcm_mesh_z_range(void *ptr, const char *fix_id, double *zmin, double *zmax) {
    LAMMPS *lmp = static_cast<LAMMPS *>(ptr);
    const int ifix = lmp->modify->find_fix(fix_id);
    if (ifix < 0) return fail(-1, std::string("no fix with id ") + fix_id);
    Fix *fix = lmp->modify->fix[ifix];
    if (std::strncmp(fix->style, "mesh/surface", 12) != 0)
        return fail(-2, std::string("fix ") + fix_id + " is not a mesh/surface fix");
    AbstractMesh *mesh = static_cast<FixMesh *>(fix)->mesh();
    double lo = 1e300, hi = -1e300, x[3];
    for (int i = 0; i < mesh->sizeLocal(); ++i) {
        for (int j = 0; j < mesh->numNodes(); ++j) {
            mesh->node_slow(i, j, x);
            if (x[2] < lo) lo = x[2];
            if (x[2] > hi) hi = x[2];
        }
    }
    MPI_Allreduce(&lo, zmin, 1, MPI_DOUBLE, MPI_MIN, lmp->world);
    MPI_Allreduce(&hi, zmax, 1, MPI_DOUBLE, MPI_MAX, lmp->world);
    return 0;
}

GRIT_WCM_API int grit_wcm_mesh_stress(void *ptr, int mode) {
    LAMMPS *lmp = static_cast<LAMMPS *>(ptr);
    Modify *modify = lmp->modify;
    for (int k = 0; k < modify->nfix; ++k) {
        Fix *fix = modify->fix[k];
        if (std::strncmp(fix->style, "mesh/surface", 12) != 0) continue;
        MeshModuleStress *s =
            dynamic_cast<MeshModuleStress *>(static_cast<FixMeshSurface *>(fix)->get_module("stress"));
        if (!s) continue;
        double *f = s->f_total_ptr(), *t = s->torque_total_ptr();
        if (mode == 0) {
            for (int d = 0; d < 3; ++d) f[d] = t[d] = 0.0;
        } else {
            MPI_Allreduce(MPI_IN_PLACE, f, 3, MPI_DOUBLE, MPI_SUM, lmp->world);
            MPI_Allreduce(MPI_IN_PLACE, t, 3, MPI_DOUBLE, MPI_SUM, lmp->world);
        }
    }
    return 0;
}

GRIT_WCM_API int grit_wcm_mpi_init(int *rank, int *size) {
    int started = 0;
    MPI_Initialized(&started);
    if (!started && MPI_Init(NULL, NULL) != MPI_SUCCESS) return fail(-1, "MPI_Init failed");
    MPI_Comm_rank(MPI_COMM_WORLD, rank);
    MPI_Comm_size(MPI_COMM_WORLD, size);
    return 0;
}

GRIT_WCM_API int grit_wcm_mpi_bcast(void *buf, long n, int idle) {
    char *p = static_cast<char *>(buf);
    while (n > 0) {
        const int part = n > INT_MAX ? INT_MAX : (int)n;
        MPI_Request req;
        if (MPI_Ibcast(p, part, MPI_BYTE, 0, MPI_COMM_WORLD, &req) != MPI_SUCCESS)
            return fail(-1, "MPI_Ibcast failed");
        // waiting for grit's next request: sleep between tests instead of spinning on a
        // core that grit's own exchange and fluid step need (up to 1 ms of latency)
        int done = 0;
        useconds_t nap = 20;
        while (!done) {
            MPI_Test(&req, &done, MPI_STATUS_IGNORE);
            if (!done && idle) {
                usleep(nap);
                if (nap < 1000) nap *= 2;
            }
        }
        p += part;
        n -= part;
    }
    return 0;
}

GRIT_WCM_API void grit_wcm_mpi_finalize(void) {
    int done = 0;
    MPI_Finalized(&done);
    if (!done) MPI_Finalize();
}

GRIT_WCM_API long grit_wcm_gather(void *ptr, const double **rows) {
    LAMMPS *lmp = static_cast<LAMMPS *>(ptr);
    Instance *inst = instance(lmp);
    Atom *atom = lmp->atom;
    const int W = GRIT_WCM_GATHER_WIDTH;
    const int nlocal = atom->nlocal;
    // MPI counts are ints: every rank learns the total and gives up together
    long total = (long)W * nlocal;
    MPI_Allreduce(MPI_IN_PLACE, &total, 1, MPI_LONG, MPI_SUM, lmp->world);
    if (total > INT_MAX)
        return fail(-1, "too many atoms to gather on rank 0 (at most 2^31 / 15 = 1.4e8)");
    std::vector<double> &mine = inst->gather_local;
    mine.assign((size_t)W * nlocal, 0.0);
    for (int i = 0; i < nlocal; ++i) {
        double *r = &mine[(size_t)W * i];
        r[0] = atom->tag[i];
        for (int d = 0; d < 3; ++d) {
            r[1 + d] = atom->x[i][d];
            r[4 + d] = atom->v[i][d];
            r[7 + d] = atom->f[i][d];
            if (atom->omega) r[10 + d] = atom->omega[i][d];
        }
        if (atom->radius) r[13] = atom->radius[i];
        if (atom->rmass) r[14] = atom->rmass[i];
    }
    int me = 0, np = 1;
    MPI_Comm_rank(lmp->world, &me);
    MPI_Comm_size(lmp->world, &np);
    const int count = W * nlocal;
    std::vector<int> counts(np), displs(np);
    MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, lmp->world);
    for (int r = 0, at = 0; r < np; ++r) {
        displs[r] = at;
        at += counts[r];
    }
    if (me == 0) inst->gathered.assign((size_t)total, 0.0);
    MPI_Gatherv(mine.data(), count, MPI_DOUBLE, me == 0 ? inst->gathered.data() : NULL,
                counts.data(), displs.data(), MPI_DOUBLE, 0, lmp->world);
    *rows = me == 0 ? inst->gathered.data() : NULL;
    return me == 0 ? total / W : 0;
}

GRIT_WCM_API void grit_wcm_forget(void *ptr) { instances().erase(static_cast<LAMMPS *>(ptr)); }

GRIT_WCM_API const char *grit_wcm_last_error(void) { return last_error().c_str(); }
