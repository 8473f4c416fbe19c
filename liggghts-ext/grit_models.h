// grit liggghts-ext: grit's contact laws as one LIGGGHTS 3.8 normal model.
//
//   fix m6 all property/global gritNormalModel scalar ID   (a grit NormalModel id; 0 = wcm)
//   pair_style gran model grit
//   fix ID all wall/gran model grit primitive type T zplane Z
//
// Normal model `grit` (id 40) hands every contact to grit's contact kernel (grit_kernel.h:
// the Rust of src/dem/contact, linked into this library): the normal model of the id (the
// weak cement model by default, DMT, ...), the LIGGGHTS hertz damping and the tangential
// spring with its Coulomb limit, so it carries the tangential force and torque itself
// (LIGGGHTS's tangential slot is off). Contacts in tension (JKR, bonds) live just outside
// contact, in surfacesClose.
//
// Per-contact state is LIGGGHTS's own contact history (it migrates with atoms, crosses MPI
// ranks and goes into restart files), in the kernel's layout: grit_state, grit_sqrt_a,
// grit_delta_break, grit_xi_x/y/z (the spring; newton flag 1: negated for the partner).
//
// LIGGGHTS's conventions: en = (x_i - x_j)/|x_i - x_j|, deltan > 0 overlap,
// vn = (v_i - v_j).en; grit's normal points from i to j (n = -en).
#ifndef GRIT_MODELS_H
#define GRIT_MODELS_H

#include "grit_kernel.h"
#include "wcm_global.h"

#include <vector>

namespace LIGGGHTS {
namespace ContactModels {

static const int GRIT = 40;

// Kinematics of one contact, built in surfacesIntersect (from LIGGGHTS's surface model)
// or in surfacesClose (recomputed here: LIGGGHTS fills only positions there).
struct GritKinematics {
    double en[3];
    double deltan;
    double vn;
    double vtr[3];
    double cri, crj;
    double reff, meff;
    int itype, jtype;
    bool is_wall;
    double area_ratio;
};

inline void grit_kinematics_intersect(const SurfacesIntersectData &sd, GritKinematics &k) {
    k.en[0] = sd.en[0]; k.en[1] = sd.en[1]; k.en[2] = sd.en[2];
    k.deltan = sd.deltan;
    k.vn = sd.vn;
    k.vtr[0] = sd.vtr1; k.vtr[1] = sd.vtr2; k.vtr[2] = sd.vtr3;
    k.cri = sd.cri; k.crj = sd.crj;
    k.reff = sd.is_wall ? sd.radi : sd.radi * sd.radj / (sd.radi + sd.radj);
    k.meff = sd.meff;
    k.itype = sd.itype; k.jtype = sd.jtype;
    k.is_wall = sd.is_wall;
    k.area_ratio = sd.is_wall ? sd.area_ratio : 1.0;
}

// Same quantities as LIGGGHTS's default surface model computes on contact, for a pair
// just outside contact. For walls LIGGGHTS passes the full SurfacesIntersectData with
// en, deltan (negative here) and meff already set.
inline void grit_kinematics_close(LAMMPS_NS::LAMMPS *lmp, const SurfacesCloseData &cd, GritKinematics &k) {
    double **omega = lmp->atom->omega;
    const double *om_i = omega[cd.i];
    const double zero[3] = {0.0, 0.0, 0.0};
    const double *om_j = zero;
    double r;
    if (cd.is_wall) {
        const SurfacesIntersectData &sd = static_cast<const SurfacesIntersectData &>(cd);
        k.en[0] = sd.en[0]; k.en[1] = sd.en[1]; k.en[2] = sd.en[2];
        k.deltan = sd.deltan;
        k.meff = sd.meff;
        r = sd.r;
        k.reff = cd.radi;
    } else {
        r = std::sqrt(cd.rsq);
        const double rinv = 1.0 / r;
        k.en[0] = cd.delta[0] * rinv; k.en[1] = cd.delta[1] * rinv; k.en[2] = cd.delta[2] * rinv;
        k.deltan = cd.radsum - r;
        const double *rmass = lmp->atom->rmass;
        const double mi = rmass[cd.i], mj = rmass[cd.j];
        k.meff = mi * mj / (mi + mj);
        k.reff = cd.radi * cd.radj / (cd.radi + cd.radj);
        om_j = omega[cd.j];
    }
    const double vr[3] = {cd.v_i[0] - cd.v_j[0], cd.v_i[1] - cd.v_j[1], cd.v_i[2] - cd.v_j[2]};
    k.vn = vr[0] * k.en[0] + vr[1] * k.en[1] + vr[2] * k.en[2];
    const double vt[3] = {vr[0] - k.vn * k.en[0], vr[1] - k.vn * k.en[1], vr[2] - k.vn * k.en[2]};
    const double rinv = 1.0 / r;
    double wr[3];
    if (cd.is_wall) {
        k.cri = cd.radi - 0.5 * k.deltan;
        k.crj = 0.0;
        for (int d = 0; d < 3; ++d) wr[d] = k.cri * om_i[d] * rinv;
    } else {
        k.cri = cd.radi - 0.5 * k.deltan;
        k.crj = cd.radj - 0.5 * k.deltan;
        for (int d = 0; d < 3; ++d) wr[d] = (k.cri * om_i[d] + k.crj * om_j[d]) * rinv;
    }
    const double *dl = cd.delta;
    k.vtr[0] = vt[0] - (dl[2] * wr[1] - dl[1] * wr[2]);
    k.vtr[1] = vt[1] - (dl[0] * wr[2] - dl[2] * wr[0]);
    k.vtr[2] = vt[2] - (dl[1] * wr[0] - dl[0] * wr[1]);
    k.itype = cd.itype; k.jtype = cd.jtype;
    k.is_wall = cd.is_wall;
    k.area_ratio = cd.is_wall ? cd.area_ratio : 1.0;
}

template<>
class NormalModel<GRIT> : public NormalModelBase {
public:
    NormalModel(LAMMPS *lmp, IContactHistorySetup *hsetup, class ContactModelBase *c)
        : NormalModelBase(lmp, hsetup, c), Yeff(NULL), betaeff(NULL), surfaceEnergy(NULL), Geff(NULL),
          coeffFrict(NULL), model(-1) {
        offset = hsetup->add_history_value("grit_state", "0");
        hsetup->add_history_value("grit_sqrt_a", "0");
        hsetup->add_history_value("grit_delta_break", "0");
        hsetup->add_history_value("grit_xi_x", "1");
        hsetup->add_history_value("grit_xi_y", "1");
        hsetup->add_history_value("grit_xi_z", "1");
        c->add_history_offset("grit_state", offset);
        inst = grit_wcm::instance(lmp);
        if (!c->is_wall()) inst->pair_state_offset = offset;
    }
    ~NormalModel() { free_laws(); }

    void registerSettings(Settings &) {}
    inline void postSettings(IContactHistorySetup *, ContactModelBase *) {}

    void connectToProperties(PropertyRegistry &registry) {
        registry.registerProperty("Yeff", &MODEL_PARAMS::createYeff, "model grit");
        registry.registerProperty("betaeff", &MODEL_PARAMS::createBetaEff, "model grit");
        registry.registerProperty("surfaceEnergy", &MODEL_PARAMS::createSurfaceEnergy, "model grit");
        registry.registerProperty("Geff", &MODEL_PARAMS::createGeff, "model grit");
        registry.registerProperty("coeffFrict", &MODEL_PARAMS::createCoeffFrict, "model grit");
        registry.connect("Geff", Geff, "model grit");
        registry.connect("Yeff", Yeff, "model grit");
        registry.connect("betaeff", betaeff, "model grit");
        registry.connect("surfaceEnergy", surfaceEnergy, "model grit");
        registry.connect("coeffFrict", coeffFrict, "model grit");
        // bonded pairs and JKR contacts in tension sit just outside contact
        neighbor->register_contact_dist_factor(1.01);
    }

    inline double stressStrainExponent() { return 1.5; }

    inline void surfacesIntersect(SurfacesIntersectData &sidata, ForceData &i_forces, ForceData &j_forces) {
        GritKinematics k;
        grit_kinematics_intersect(sidata, k);
        if (!sidata.contact_history) return;
        if (duplicate(sidata, k, sidata.contact_history)) return;
        evaluate(k, sidata.contact_history, sidata.contact_flags, sidata.computeflag && sidata.shearupdate,
                 i_forces, j_forces, sidata.Fn);
    }

    inline void surfacesClose(SurfacesCloseData &scdata, ForceData &i_forces, ForceData &j_forces) {
        if (!scdata.contact_history) return;
        if ((int)scdata.contact_history[offset] == GRIT_KERNEL_OPEN) return;
        GritKinematics k;
        grit_kinematics_close(lmp, scdata, k);
        if (duplicate(scdata, k, scdata.contact_history)) return;
        double Fn = 0.0;
        if (evaluate(k, scdata.contact_history, scdata.contact_flags,
                     scdata.computeflag && scdata.shearupdate, i_forces, j_forces, Fn))
            scdata.has_force_update = true;
    }

    // Cementation from an input deck (no host call): the command
    //   fix ID all property/global wcmCemented scalar 1
    // cements at the next force evaluation (sticky, like grit_wcm_cement).
    void beginPass(SurfacesIntersectData &, ForceData &, ForceData &) {
        if (model < 0) model = grit_wcm::normal_model(lmp);
        if (inst->cemented) return;
        LAMMPS_NS::Fix *f = modify->find_fix_property("wcmCemented", "property/global", "scalar", 0, 0, "model grit", false);
        if (f && static_cast<LAMMPS_NS::FixPropertyGlobal *>(f)->compute_scalar() > 0.0) inst->cemented = true;
    }
    void endPass(SurfacesIntersectData &, ForceData &, ForceData &) {}

private:
    // One contact of a grain with a plane of a mesh, as the wall pass of this step saw it.
    struct MeshContact {
        long step;
        const void *mesh;
        int tri;
        double en[3];
        double deltan;
        double *hist;
    };

    // LIGGGHTS visits a mesh's triangles in index order and adds a new face contact with a
    // triangle unless a contact with a coplanar neighbour was already handled earlier in the
    // same pass (FixContactHistoryMesh::handleContact). A grain that crosses the shared edge
    // of two coplanar triangles onto the one of lower index therefore keeps both contacts,
    // with the same normal and overlap, and would feel its contact with the plate twice
    // (docs/cross-check.md, "At full scale"). The second is the same contact: it gives no
    // force and takes the history the first has just advanced, so that either carries on
    // alone when the grain has left the other. Returns whether `hist` is such a second one.
    inline bool duplicate(const SurfacesCloseData &cd, const GritKinematics &k, double *hist) {
        if (!cd.is_wall || !cd.mesh || cd.i < 0) return false;
        const long now = (long)update->ntimestep;
        if ((int)seen.size() <= cd.i) seen.resize((size_t)(atom->nmax > cd.i ? atom->nmax : cd.i + 1));
        std::vector<MeshContact> &s = seen[cd.i];
        if (!s.empty() && s[0].step != now) s.clear();
        for (size_t m = 0; m < s.size(); ++m)
            if (s[m].hist == hist || (s[m].mesh == (const void *)cd.mesh && s[m].tri == cd.j)) {
                // the same contact again: a new pass in this step
                s.clear();
                break;
            }
        const double tol = 1e-12 * cd.radi;
        for (size_t m = 0; m < s.size(); ++m) {
            const MeshContact &c = s[m];
            if (c.mesh == (const void *)cd.mesh && fabs(c.deltan - k.deltan) <= tol &&
                fabs(c.en[0] - k.en[0]) <= 1e-12 && fabs(c.en[1] - k.en[1]) <= 1e-12 &&
                fabs(c.en[2] - k.en[2]) <= 1e-12) {
                for (int v = 0; v < HISTORY; ++v) hist[offset + v] = c.hist[offset + v];
                return true;
            }
        }
        MeshContact c = {now, (const void *)cd.mesh, cd.j, {k.en[0], k.en[1], k.en[2]}, k.deltan, hist};
        s.push_back(c);
        return false;
    }

    // The kernel's force on the contact, applied to both bodies; whether it is closed.
    inline bool evaluate(const GritKinematics &k, double *hist, int *flags, bool update,
                         ForceData &i_forces, ForceData &j_forces, double &Fn) {
        grit_kernel_contact c;
        for (int d = 0; d < 3; ++d) {
            c.n[d] = -k.en[d];
            c.v_rel[d] = k.vn * k.en[d] + k.vtr[d];
        }
        c.delta = k.deltan;
        c.r_eff = k.reff;
        c.m_eff = k.meff;
        grit_kernel_force_out out;
        const int closed = grit_kernel_force(law(k.itype, k.jtype), grit_wcm_is_cemented(inst, k.is_wall) ? 1 : 0,
                                             &c, hist, update_dt(), update ? 1 : 0, &out);
        if (!closed) {
            if (flags) *flags &= ~CONTACT_NORMAL_MODEL;
            return false;
        }
        if (flags) *flags |= CONTACT_NORMAL_MODEL;
        // the normal force along en, damping included (LIGGGHTS's Fn)
        Fn = -(out.f[0] * c.n[0] + out.f[1] * c.n[1] + out.f[2] * c.n[2]);
        const double ar = k.area_ratio;
        for (int d = 0; d < 3; ++d) {
            i_forces.delta_F[d] += out.f[d] * ar;
            i_forces.delta_torque[d] += k.cri * out.m[d] * ar;
        }
        if (!k.is_wall) {
            for (int d = 0; d < 3; ++d) {
                j_forces.delta_F[d] -= out.f[d];
                j_forces.delta_torque[d] += k.crj * out.m[d];
            }
        }
        return true;
    }

    // The kernel law of a type pair, made on first use from LIGGGHTS's material matrices
    // (which hold only the types atoms and walls use).
    inline const grit_kernel_law *law(int itype, int jtype) {
        const int n = atom->ntypes + 1;
        if (laws.empty()) {
            if (model < 0) model = grit_wcm::normal_model(lmp);
            laws.assign((size_t)(n * n), (grit_kernel_law *)NULL);
        }
        grit_kernel_law *&l = laws[itype * n + jtype];
        if (!l) {
            l = grit_kernel_law_new((unsigned)model, Yeff[itype][jtype], Geff[itype][jtype],
                                    surfaceEnergy[itype][jtype], coeffFrict[itype][jtype], betaeff[itype][jtype]);
            if (!l) error->all(FLERR, "model grit: gritNormalModel is not a grit normal model id");
        }
        return l;
    }
    void free_laws() {
        for (size_t k = 0; k < laws.size(); ++k) grit_kernel_law_free(laws[k]);
        laws.clear();
    }

    inline double update_dt() { return update->dt; }

    double **Yeff;
    double **betaeff;
    double **surfaceEnergy;
    double **Geff;
    double **coeffFrict;
    grit_wcm::Instance *inst;
    int offset;
    int model;
    std::vector<grit_kernel_law *> laws;
    // The contact history values from `offset` on (registered in the constructor).
    static const int HISTORY = 6;
    // Mesh contacts of this step, by local atom index.
    std::vector<std::vector<MeshContact> > seen;
};

}  // namespace ContactModels
}  // namespace LIGGGHTS

#endif
