// grit liggghts-ext: the weak cement model as LIGGGHTS 3.8 contact sub-models.
//
//   pair_style gran model wcm tangential wcm
//   fix ID all wall/gran model wcm tangential wcm primitive type T zplane Z
//
// Normal model `wcm` (id 40): original JKR before cementation, bonds (modified JKR,
// break at point C) for every contact existing at cementation, Hertz for every contact
// made afterwards. Tangential model `wcm` (id 41): Mindlin-type spring with Coulomb
// limit mu * F_lim, F_lim = |F_el + 3 pi w R*| for JKR contacts and bonds (Thornton and
// Yin 1991), |F_el| for Hertz; unlike the stock `history` model it keeps its spring
// while a JKR contact or bond is in tension (surfacesClose).
//
// Per-contact state lives in LIGGGHTS's own contact history (so it migrates with atoms,
// crosses MPI ranks and goes into restart files):
//   wcm_state  (grit_wcm::State), wcm_a (last contact radius), wcm_flim (Coulomb base),
//   wcm_shearx/y/z (tangential spring xi; newton flag 1: negated for the partner).
//
// Sign conventions are LIGGGHTS's: en = (x_i - x_j)/|x_i - x_j|, deltan > 0 overlap,
// Fn > 0 repulsive on i along en, vn = (v_i - v_j).en.
#ifndef GRIT_WCM_MODELS_H
#define GRIT_WCM_MODELS_H

#include "wcm_kernel.h"
#include "wcm_global.h"

namespace LIGGGHTS {
namespace ContactModels {

static const int WCM = 40;
static const int WCM_TANGENTIAL = 41;

// What the normal model found for the contact it just evaluated; the tangential model,
// which LIGGGHTS calls right after it for the same contact, reads it (single-threaded).
struct WcmScratch {
    bool active;   // contact exists after this evaluation
    double kt;     // 8 G* a
    double gammat; // tangential damping coefficient
    double flim;   // Coulomb base F_lim
};
inline WcmScratch &wcm_scratch() {
    static WcmScratch s;
    return s;
}

// Kinematics of one contact, built in surfacesIntersect (from LIGGGHTS's surface model)
// or in surfacesClose (recomputed here: LIGGGHTS fills only positions there).
struct WcmKinematics {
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

inline void wcm_kinematics_intersect(const SurfacesIntersectData &sd, WcmKinematics &k) {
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
inline void wcm_kinematics_close(LAMMPS_NS::LAMMPS *lmp, const SurfacesCloseData &cd, WcmKinematics &k) {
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
class NormalModel<WCM> : public NormalModelBase {
public:
    NormalModel(LAMMPS *lmp, IContactHistorySetup *hsetup, class ContactModelBase *c)
        : NormalModelBase(lmp, hsetup, c), Yeff(NULL), betaeff(NULL), surfaceEnergy(NULL), Geff(NULL), cmb(c) {
        state_offset = hsetup->add_history_value("wcm_state", "0");
        hsetup->add_history_value("wcm_a", "0");
        hsetup->add_history_value("wcm_flim", "0");
        cmb->add_history_offset("wcm_state", state_offset);
        inst = grit_wcm::instance(lmp);
        if (!c->is_wall()) inst->pair_state_offset = state_offset;
    }

    void registerSettings(Settings &) {}
    inline void postSettings(IContactHistorySetup *, ContactModelBase *) {}

    void connectToProperties(PropertyRegistry &registry) {
        registry.registerProperty("Yeff", &MODEL_PARAMS::createYeff, "model wcm");
        registry.registerProperty("betaeff", &MODEL_PARAMS::createBetaEff, "model wcm");
        registry.registerProperty("surfaceEnergy", &MODEL_PARAMS::createSurfaceEnergy, "model wcm");
        registry.registerProperty("Geff", &MODEL_PARAMS::createGeff, "model wcm");
        registry.connect("Geff", Geff, "model wcm");
        registry.connect("Yeff", Yeff, "model wcm");
        registry.connect("betaeff", betaeff, "model wcm");
        registry.connect("surfaceEnergy", surfaceEnergy, "model wcm");
        // bonded pairs and JKR contacts in tension sit just outside contact
        neighbor->register_contact_dist_factor(1.01);
    }

    inline double stressStrainExponent() { return 1.5; }

    inline void surfacesIntersect(SurfacesIntersectData &sidata, ForceData &i_forces, ForceData &j_forces) {
        WcmKinematics k;
        wcm_kinematics_intersect(sidata, k);
        double Fn = 0.0;
        const bool active = evaluate(k, sidata.contact_history, sidata.contact_flags,
                                     sidata.computeflag && sidata.shearupdate, Fn);
        sidata.Fn = Fn;
        sidata.kt = wcm_scratch().kt;
        sidata.gammat = wcm_scratch().gammat;
        if (active) apply(k, Fn, i_forces, j_forces);
    }

    inline void surfacesClose(SurfacesCloseData &scdata, ForceData &i_forces, ForceData &j_forces) {
        wcm_scratch().active = false;
        if (!scdata.contact_history) return;
        const int state = (int)scdata.contact_history[state_offset];
        // only JKR contacts and bonds live outside contact
        if (state != grit_wcm::JKR && state != grit_wcm::BOND) {
            if (state != grit_wcm::NONE) clear(scdata.contact_history, scdata.contact_flags,
                                               scdata.computeflag && scdata.shearupdate);
            return;
        }
        WcmKinematics k;
        wcm_kinematics_close(lmp, scdata, k);
        double Fn = 0.0;
        const bool active = evaluate(k, scdata.contact_history, scdata.contact_flags,
                                     scdata.computeflag && scdata.shearupdate, Fn);
        if (active) {
            apply(k, Fn, i_forces, j_forces);
            scdata.has_force_update = true;
        }
    }

    // Cementation from an input deck (no host call): the command
    //   fix ID all property/global wcmCemented scalar 1
    // cements at the next force evaluation (sticky, like grit_wcm_cement).
    void beginPass(SurfacesIntersectData &, ForceData &, ForceData &) {
        if (inst->cemented) return;
        LAMMPS_NS::Fix *f = modify->find_fix_property("wcmCemented", "property/global", "scalar", 0, 0, "model wcm", false);
        if (f && static_cast<LAMMPS_NS::FixPropertyGlobal *>(f)->compute_scalar() > 0.0) inst->cemented = true;
    }
    void endPass(SurfacesIntersectData &, ForceData &, ForceData &) {}

private:
    // The WCM state machine and the normal force. Returns whether the contact is active
    // (then Fn, kt, gammat are set and, if update, the history is written).
    inline bool evaluate(const WcmKinematics &k, double *hist, int *flags, bool update, double &Fn) {
        using namespace grit_wcm;
        WcmScratch &out = wcm_scratch();
        out.active = false;
        const double Y = Yeff[k.itype][k.jtype];
        const double w = surfaceEnergy[k.itype][k.jtype];
        const double R = k.reff;
        const double delta = k.deltan;
        int state = hist ? (int)hist[state_offset] : NONE;
        const double a_prev = hist ? hist[state_offset + 1] : 0.0;
        const bool cemented = grit_wcm_is_cemented(inst, k.is_wall);

        if (state == JKR && cemented) state = BOND;  // cementation turns every contact into a bond
        if (state == NONE) {
            if (delta < 0.0) return false;
            state = (cemented || w <= 0.0) ? HERTZ : JKR;
        }
        double a, F_el, F_lim;
        if (state == HERTZ || w <= 0.0) {
            if (delta < 0.0) { clear(hist, flags, update); return false; }
            F_el = hertz_force(delta, R, Y, a);
            F_lim = std::fabs(F_el);
        } else {
            const double delta_break = (state == BOND) ? delta_C(R, Y, w) : delta_D(R, Y, w);
            if (delta < delta_break) { clear(hist, flags, update); return false; }  // JKR at D, bond at C
            a = jkr_contact_radius(delta, R, Y, w, a_prev);
            F_el = jkr_force(a, R, Y, w);
            // Thornton and Yin (1991): friction limit relative to the pull-off force
            F_lim = std::fabs(F_el + 2.0 * 1.5 * PI * w * R);
        }
        const double beta = betaeff[k.itype][k.jtype];
        const double Sn = 2.0 * Y * a;
        const double gamman = -2.0 * SQRT_FIVE_OVER_SIX * beta * std::sqrt(Sn * k.meff);
        Fn = F_el - gamman * k.vn;
        out.active = true;
        out.kt = 8.0 * Geff[k.itype][k.jtype] * a;
        out.gammat = -2.0 * SQRT_FIVE_OVER_SIX * beta * std::sqrt(out.kt * k.meff);
        out.flim = F_lim;
        if (update && hist) {
            hist[state_offset] = (double)state;
            hist[state_offset + 1] = a;
            hist[state_offset + 2] = F_lim;
        }
        if (flags) *flags |= CONTACT_NORMAL_MODEL;
        return true;
    }

    inline void clear(double *hist, int *flags, bool update) {
        if (update && hist) {
            hist[state_offset] = grit_wcm::NONE;
            hist[state_offset + 1] = 0.0;
            hist[state_offset + 2] = 0.0;
        }
        if (flags) *flags &= ~CONTACT_NORMAL_MODEL;
    }

    inline void apply(const WcmKinematics &k, double Fn, ForceData &i_forces, ForceData &j_forces) {
        const double f = Fn * k.area_ratio;
        for (int d = 0; d < 3; ++d) i_forces.delta_F[d] += f * k.en[d];
        if (!k.is_wall)
            for (int d = 0; d < 3; ++d) j_forces.delta_F[d] -= f * k.en[d];
    }

    double **Yeff;
    double **betaeff;
    double **surfaceEnergy;
    double **Geff;
    ContactModelBase *cmb;
    grit_wcm::Instance *inst;
    int state_offset;
};

template<>
class TangentialModel<WCM_TANGENTIAL> : public TangentialModelBase {
public:
    TangentialModel(LAMMPS *lmp, IContactHistorySetup *hsetup, class ContactModelBase *c)
        : TangentialModelBase(lmp, hsetup, c), coeffFrict(NULL), cmb(c) {
        shear_offset = hsetup->add_history_value("wcm_shearx", "1");
        hsetup->add_history_value("wcm_sheary", "1");
        hsetup->add_history_value("wcm_shearz", "1");
        c->add_history_offset("wcm_shearx", shear_offset);
    }

    inline void registerSettings(Settings &) {}
    inline void postSettings(IContactHistorySetup *, ContactModelBase *c) {
        state_offset = c->get_history_offset("wcm_state");
        if (state_offset < 0) error->all(FLERR, "tangential wcm needs normal model wcm");
    }

    inline void connectToProperties(PropertyRegistry &registry) {
        registry.registerProperty("coeffFrict", &MODEL_PARAMS::createCoeffFrict);
        registry.connect("coeffFrict", coeffFrict, "tangential wcm");
    }

    inline void surfacesIntersect(const SurfacesIntersectData &sidata, ForceData &i_forces, ForceData &j_forces) {
        if (!sidata.contact_history) return;
        WcmKinematics k;
        wcm_kinematics_intersect(sidata, k);
        step(k, sidata.contact_history, sidata.contact_flags, sidata.computeflag && sidata.shearupdate,
             i_forces, j_forces);
    }

    inline void surfacesClose(SurfacesCloseData &scdata, ForceData &i_forces, ForceData &j_forces) {
        if (!scdata.contact_history) return;
        const bool update = scdata.computeflag && scdata.shearupdate;
        if (wcm_scratch().active) {
            // JKR contact or bond in tension: the spring lives on (the stock model resets it here)
            WcmKinematics k;
            wcm_kinematics_close(lmp, scdata, k);
            step(k, scdata.contact_history, scdata.contact_flags, update, i_forces, j_forces);
            return;
        }
        if (scdata.contact_flags) *scdata.contact_flags &= ~CONTACT_TANGENTIAL_MODEL;
        if (update) {
            double *xi = &scdata.contact_history[shear_offset];
            xi[0] = xi[1] = xi[2] = 0.0;
        }
    }

    inline void beginPass(SurfacesIntersectData &, ForceData &, ForceData &) {}
    inline void endPass(SurfacesIntersectData &, ForceData &, ForceData &) {}

private:
    inline void step(const WcmKinematics &k, double *hist, int *flags, bool update,
                     ForceData &i_forces, ForceData &j_forces) {
        const WcmScratch &nm = wcm_scratch();
        if (!nm.active) {
            // the normal model ended (or never made) this contact in this pass
            if (update) hist[shear_offset] = hist[shear_offset + 1] = hist[shear_offset + 2] = 0.0;
            if (flags) *flags &= ~CONTACT_TANGENTIAL_MODEL;
            return;
        }
        const double kt = nm.kt, gammat = nm.gammat;
        if (flags) *flags |= CONTACT_TANGENTIAL_MODEL;
        const double *en = k.en;
        double xi[3] = {hist[shear_offset], hist[shear_offset + 1], hist[shear_offset + 2]};
        // project onto the current tangent plane keeping the magnitude, then integrate
        const double mag = std::sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]);
        const double xn = xi[0] * en[0] + xi[1] * en[1] + xi[2] * en[2];
        for (int d = 0; d < 3; ++d) xi[d] -= xn * en[d];
        const double mag_p = std::sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]);
        if (mag_p > 0.0) {
            const double s = mag / mag_p;
            for (int d = 0; d < 3; ++d) xi[d] *= s;
        }
        const double dt = update_dt();
        for (int d = 0; d < 3; ++d) xi[d] += k.vtr[d] * dt;

        const double flim = nm.flim;
        const double xmu = coeffFrict[k.itype][k.jtype];
        double Fs[3] = {-kt * xi[0], -kt * xi[1], -kt * xi[2]};
        const double Fs_mag = std::sqrt(Fs[0] * Fs[0] + Fs[1] * Fs[1] + Fs[2] * Fs[2]);
        const double Ft_max = xmu * flim;
        double Ft[3];
        if (Fs_mag > Ft_max) {
            if (Fs_mag > 0.0 && kt > 0.0) {
                const double ratio = Ft_max / Fs_mag;
                for (int d = 0; d < 3; ++d) {
                    Ft[d] = Fs[d] * ratio;
                    xi[d] = -Ft[d] / kt;
                }
            } else {
                Ft[0] = Ft[1] = Ft[2] = 0.0;
            }
        } else {
            for (int d = 0; d < 3; ++d) Ft[d] = Fs[d] - gammat * k.vtr[d];
        }
        if (update) {
            hist[shear_offset] = xi[0];
            hist[shear_offset + 1] = xi[1];
            hist[shear_offset + 2] = xi[2];
        }
        // torque: lever arm R - delta/2 from each centre
        const double tor[3] = {en[1] * Ft[2] - en[2] * Ft[1], en[2] * Ft[0] - en[0] * Ft[2],
                               en[0] * Ft[1] - en[1] * Ft[0]};
        const double ar = k.area_ratio;
        for (int d = 0; d < 3; ++d) {
            i_forces.delta_F[d] += Ft[d] * ar;
            i_forces.delta_torque[d] += -k.cri * tor[d] * ar;
        }
        if (!k.is_wall) {
            for (int d = 0; d < 3; ++d) {
                j_forces.delta_F[d] -= Ft[d];
                j_forces.delta_torque[d] += -k.crj * tor[d];
            }
        }
    }

    inline double update_dt() { return update->dt; }

    double **coeffFrict;
    ContactModelBase *cmb;
    int shear_offset;
    int state_offset = -1;
};

}  // namespace ContactModels
}  // namespace LIGGGHTS

#endif
