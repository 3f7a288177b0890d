#pragma once
// Body-floor contact f_fric (paper Sec. 2.3.2, eq. 21): each rigid particle against the bed.
//
// Flume frame: the bed SURFACE is the line y = 0 (bed wall particles sit at y = -l0/2 and below).
// A member particle of DEM diameter D (dem.contact_diameter x l0; l0 by default) at height y
// touches it when y < D/2; overlap dn = D/2 - y
// [m], normal n = (0, 1), contact point c = (x, 0). With v = v_c + omega x (c - x_c) the body's
// velocity at c, the force on the body is the law of dem_contact.hpp (contact_force):
//   f_n = k dn - c_n (v . n),  s <- s - k (v_t h),  f_s = s - c_s v_t,  |f_s| <= mu max(f_n, 0)
//   c_n = 2 h_n sqrt(M k), h_n from the restitution (eq. 25); c_s = 2 h_s sqrt(M k)
// with m_eff = M, the mass of the particle's body (the floor does not move), and one spring
// constant k for normal and shear. The shear spring s is kept per (member slot, surface) while
// in contact, across sub-steps and MPS steps, and dropped when the particle lifts off.
//
// The paper writes eq. 21, f_x = sum(-f_n sin th + f_s cos th), f_y = sum(f_n cos th + f_s sin th),
// only because it works in the lab frame, where the bed is inclined by th. Here the forces are
// computed in the flume frame, where the bed is y = 0: f_n is along y and f_s along x directly,
// and gravity carries the slope (g (sin th, -cos th)).
//
// End walls (floor.end_walls, on by default): vertical surfaces x = x_w facing +x (bodies on the
// x > x_w side) or -x (bodies on x < x_w), with the same k, restitution and damping and their
// own friction wall_mu (0, not a case key: the paper's force-meter wall is frictionless).
//
// Parameters (SI): k = 1000 N/m (1 N/mm) and mu = 10.0 are the paper's (Sec. 4.4, which gives
// the bed nothing else); e = 0.2 and h_s = 0.1 are its body-body values (Sec. 4.3), assumed.
#include <string>
#include <vector>

#include "sim/dem_contact.hpp"
#include "sim/vec.hpp"

namespace surge::sim {

struct EndWall {
    double x = 0.0;   // surface position [m] (wall particles sit at x -/+ l0/2 and beyond)
    int facing = +1;  // +1: the surface looks towards +x (bodies at x > x_w); -1: towards -x
    std::string wall;  // the scene's wall it is ("upstream", "end"), for the load probe
};

// Keys for the case file in brackets.
struct FloorParams {
    double k = 1000.0;                      // normal and shear spring [N/m]  [floor.k]
    double mu = 10.0;                       // bed friction [-]               [floor.mu]
    double restitution = 0.2;               // e in (0, 1] [-]          [floor.restitution]
    double tangential_damping_ratio = 0.1;  // h_s >= 0 [-]      [floor.tangential_damping]
    double damping_mass = 0.0;              // as DemContactParams::damping_mass; 0: the body's mass
    std::vector<EndWall> end_walls{};       // none by default
    bool bed = true;                        // false: end walls only (f_fric off, walls on)
    double wall_mu = 0.0;                   // end-wall friction [-] (not a case key)
};

// "" or one message per bad parameter ("; "-separated), each naming its key.
std::string check_floor_params(const FloorParams& p);

class FloorContacts {
public:
    FloorContacts(const FloorParams& params, double diameter);

    // Adds this sub-step's bed (and end-wall) forces to `loads`, advances the shear springs, and
    // records the force of the bodies on each surface (surface_force()).
    void accumulate(const MemberState& s, double h, BodyLoads& loads);

    // Surfaces: 0 is the bed, 1.. the end walls in the order given.
    std::size_t surfaces() const { return planes_.size(); }
    // Force of the bodies ON surface i in the last accumulate() [N].
    const Vec& surface_force(std::size_t i) const { return surface_force_[i]; }

private:
    struct Plane {
        Vec point, normal;  // normal points to the side the bodies are on
        double mu;
    };
    FloorParams params_;
    double diameter_, zeta_n_, zeta_s_;
    std::vector<Plane> planes_;
    std::vector<Vec> shear_;  // [slot * planes + plane]
    std::vector<Vec> surface_force_;
};

}  // namespace surge::sim
