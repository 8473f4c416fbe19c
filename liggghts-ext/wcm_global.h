// grit liggghts-ext: per-LAMMPS-instance state of the extension (cementation flag,
// where the WCM state sits in the pair history, external forces from the host).
#ifndef GRIT_WCM_GLOBAL_H
#define GRIT_WCM_GLOBAL_H

#include <vector>

namespace LAMMPS_NS { class LAMMPS; }

namespace grit_wcm {

struct Instance {
    bool cemented = false;        // `cement` happened: new contacts are Hertz, JKR contacts become bonds
    bool cement_walls = true;     // whether particle-wall JKR contacts become bonds too
    int pair_state_offset = -1;   // offset of "wcm_state" in the pair contact history
    std::vector<double> fext;     // external force per atom tag, 3 per tag (index = tag)
    std::vector<double> gather_local;  // this rank's atoms packed for grit_wcm_gather
    std::vector<double> gathered;      // every rank's atoms (rank 0)
};

// One per LAMMPS instance, created on first use; the pointer stays valid until the
// instance is forgotten (grit_wcm_forget).
Instance *instance(LAMMPS_NS::LAMMPS *lmp);

// The grit normal model id of the deck (`fix ... property/global gritNormalModel scalar ID`;
// none: the weak cement model).
int normal_model(LAMMPS_NS::LAMMPS *lmp);

}  // namespace grit_wcm

inline bool grit_wcm_is_cemented(grit_wcm::Instance *inst, bool is_wall) {
    return inst->cemented && (!is_wall || inst->cement_walls);
}

#endif
