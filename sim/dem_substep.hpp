#pragma once
// DEM sub-stepping of the rigid bodies (paper Sec. 2.3, Fig. 3): the contact forces f_col
// (dem_contact) and f_fric (floor_friction) are explicit and stiff, so each MPS step dt is split
// into n sub-steps h = dt / n. Per sub-step, with the member positions from the body state:
//   F_b = sum of contact forces on body b,  T_b = sum of their torques about x_c     [N], [N m]
//   v_c += h (F_b / M_b + a_ext)            (symplectic Euler: velocity first ...)
//   omega += h T_b / I_b                    (only with torque = true)
//   x_c += h v_c,  angle += h omega         (... then position, with the new velocity)
// The paper uses n = 100 ("fixed"). "adaptive" takes the fewest sub-steps that resolve the
// shortest contact: t_c = pi sqrt(m_eff,min / k_max) is the undamped contact duration, with
// m_eff,min = M_min / 2 when body-body contacts are on (two of the lightest bodies), else M_min,
// and k_max the stiffest enabled spring; n = ceil(dt / (critical_fraction t_c)), in
// [1, max_substeps]. Stability alone would allow far longer sub-steps (h < 2 / omega = 0.64 t_c
// for one undamped contact), accuracy does not: the worst relative error of the restitution of a
// binary collision (e in {0.2, 0.5, 0.9}, over the phase of the contact events within a sub-step)
// was measured as 14% at critical_fraction 0.1, 6.7% at 0.05, 2.9% at 0.02, 1.4% at 0.01 and 0.7%
// at 0.005, always worst for e = 0.2; hence the default 0.01. For pumice bodies of the paper (28 g,
// k = 1 N/mm) and dt = 5e-4 s that is 5 sub-steps instead of 100.
//
// Kinematics in the coupled solver. The MPS step has already moved every body over dt with
// its fluid-step velocity v_f (x_i += u_i dt for each member, then restore_rigid_bodies()), so
// the contact sub-steps must not drift it a second time. With mps_moved_bodies = true, advance()
//   1. rewinds each body to where it was at the start of the step, x_c -= v_f dt and
//      angle -= omega_f dt (exact when the MPS position update is x += u' dt with the corrected
//      velocity u', as in Koshizuka's scheme);
//   2. takes the fluid step's velocity change as a uniform acceleration over the step,
//      a_f = (v_f - v_0) / dt with v_0 the velocity this substepper left the body with at the
//      end of its previous advance() (on the first call, or when the bodies have changed, v_0 =
//      v_f: the fluid impulse is applied at once), and restarts from v_0;
//   3. integrates the sub-steps as above with a_ext + a_f (and omega likewise).
// Without contacts this ends at v_f and, for n sub-steps, at x(t) + v_0 dt + a_f dt^2 (n+1)/(2n),
// which differs from the MPS position by a bounded (not accumulating) dt |v_end - v_start| / 2.
// The alternatives measured worse: adding only the contact-induced displacement to the moved
// bodies evaluates the forces up to v_f dt ahead (e = 0.9 came out as 0.72 at dt = 5e-4 s), and
// applying the fluid impulse at once each step makes a resting pile creep (0.13 mm/s for the
// 80-body pile at dt = 5e-4 s, against 2e-7 m/s in vacuum).
// mps_moved_bodies = false (default): the bodies are at x(t), as in vacuum tests.
//
// Acceleration cap (paper: 10 G on every particle): max_accel > 0 caps |F_b / M_b| of the
// contact forces of each body per sub-step (a_ext is not capped). Off by default (dem.accel_cap).
// With k = 1 N/mm, two pumice plus-bodies meeting at 1 m/s decelerate at 12.7 G each, at 2 m/s at
// 26 G; under a 10 G cap the 2 m/s meeting overlaps by 6.9 mm (about l0, instead of 4.3 mm)
// and the bodies stay stuck in each other (measured e = 0 instead of 0.2). The cap also breaks
// momentum conservation between bodies of different mass.
//
// "Contact forces do NOT rotate the body" (paper Sec. 2.3): torque = false by default; the
// bodies still turn at their current omega (from the MPS restoration).
// Contact detection uses a Verlet list of member pairs within D + skin (D the members' DEM
// diameter, dem.contact_diameter x l0; skin = 0.2 l0), rebuilt
// when a body has moved by more than skin / 2 since the last build (also by the MPS step between
// calls) or the set of bodies has changed.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "sim/dem_contact.hpp"
#include "sim/floor_friction.hpp"
#include "sim/particles.hpp"
#include "sim/rigid_body.hpp"

namespace surge::sim {

// Keys for the case file in brackets.
struct DemOptions {
    bool body_body = true;            // f_col
    bool body_floor = true;           // f_fric (and end walls, if any)
    bool torque = false;              // paper: contact forces do NOT rotate the body
    std::string mode = "adaptive";    // or "fixed"                   [dem.substep_mode]
    int fixed_substeps = 100;         // paper: 100                   [dem.fixed_substeps]
    double critical_fraction = 0.01;  // sub-step / t_c (adaptive)    [dem.critical_fraction]
    int max_substeps = 10000;         // a bound, not a case key
    bool mps_moved_bodies = false;    // true in the coupled solver (see the top of this file)
    double max_accel = 0.0;           // contact accel. cap [m/s^2], 0 = off [dem.accel_cap x g]
    double contact_diameter = 0.0;    // members' DEM diameter [m], 0: l0 [dem.contact_diameter]
};

struct DemStats {
    std::int64_t substeps_total = 0;
    int substeps_last = 0;
    std::int64_t contacts_last = 0;  // body-body + surface contacts in the last sub-step
    double max_overlap_ratio = 0;    // largest overlap / l0 seen so far (whole run)
    // Body-body contacts only, as a fraction of the contact diameter D: the deepest overlap in
    // the last advance() (its bodies, -1: none) and in the whole run. 1 is two members of
    // different bodies at one point: the contact did not stop the bodies, they pass through
    // each other (the solver's stability.max_body_overlap check).
    double body_overlap_last = 0, body_overlap_max = 0;
    int body_overlap_a = -1, body_overlap_b = -1;
    std::int64_t list_rebuilds = 0;  // Verlet list rebuilds (whole run)
};

// The members' DEM diameter D [m]: dem.contact_diameter, or the particle diameter l0.
double member_diameter(const DemOptions& opt, double l0);

// "" or one message per bad parameter ("; "-separated), each naming its key (dem.k_n, dem.k_s,
// dem.mu, dem.restitution, dem.tangential_damping, floor.k, floor.mu, floor.restitution, ...).
std::string check_dem_params(const DemContactParams& contact, const FloorParams& floor,
                             const DemOptions& opt = {});

class DemSubstepper {
public:
    DemSubstepper(DemContactParams contact, FloorParams floor, DemOptions opt, double l0);

    // Advances the bodies over dt in n sub-steps under contact forces plus a uniform external
    // acceleration a_ext [m/s^2] (gravity in vacuum tests; zero in the coupled solver, where
    // gravity is already in the MPS part). Updates b.xc, b.vc, b.angle (and b.omega if torque),
    // then writes the member particles via set_body_particles.
    void advance(Particles& p, RigidBodies& b, double dt, const Vec& external_accel);

    // fixed: fixed_substeps; adaptive: ceil(dt / (critical_fraction pi sqrt(m_eff,min / k_max))),
    // at least 1, at most max_substeps.
    int substeps_for(double dt, const RigidBodies& b) const;

    const DemStats& stats() const { return stats_; }
    // Mean force of the bodies on surface i (0: bed, 1..: end walls) over the last advance() [N].
    const std::vector<Vec>& surface_forces() const { return surface_force_; }
    const DemOptions& options() const { return opt_; }
    // Changes the options but keeps the contact history (shear springs): a settled pile stays
    // settled. A fresh DemSubstepper starts with relaxed shear springs, so a pile that rests on
    // static friction slumps a little until they are loaded again.
    void set_options(DemOptions opt) { opt_ = std::move(opt); }

private:
    void update_members(const RigidBodies& b);
    double moved_since_rebuild(const RigidBodies& b) const;
    void rebuild(const RigidBodies& b);

    DemContactParams contact_;
    FloorParams floor_;
    DemOptions opt_;
    double l0_, skin_;
    BodyContacts body_contacts_;
    FloorContacts floor_contacts_;
    BodyLoads loads_;
    DemStats stats_;
    std::vector<Vec> x_;               // member positions by slot
    std::vector<std::uint32_t> body_;  // body of each slot
    std::vector<double> reach_;        // per body: max |ref| [m]
    std::vector<Vec> xc_built_;        // body state at the last list rebuild
    std::vector<double> angle_built_;
    std::size_t bodies_seen_ = 0, members_seen_ = 0;  // at the end of the previous advance()
    std::vector<Vec> vc_end_;  // body velocities at the end of the previous advance()
    std::vector<Vec> start_xc_;  // body centres at the start of this advance()
    std::vector<double> omega_end_;
    std::vector<Vec> accel_fluid_;  // a_f per body (mps_moved_bodies)
    std::vector<double> alpha_fluid_;
    std::vector<Vec> surface_force_;
};

}  // namespace surge::sim
