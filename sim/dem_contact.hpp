#pragma once
// Body-body contact f_col (paper Sec. 2.3.1): DEM between rigid particles of DIFFERENT bodies.
//
// Two member particles i (body A) and j (body B) of DEM diameter D (dem.contact_diameter x l0; l0
// by default) touch when their centre distance d < D. With n = (x_i - x_j) / d (unit normal
// towards i), overlap dn = D - d [m], contact
// point c = midpoint, and v = v_A(c) - v_B(c) the relative velocity of the two bodies' material
// points at c (v_X(c) = v_cX + omega_X x (c - x_cX)), the force on A (minus that on B) is
//   normal:     f_n = k_n dn - c_n (v . n)                                                [N]
//   tangential: s  <- s - k_s (v_t h)      incremental shear spring, v_t = v - (v . n) n
//               f_s = s - c_s v_t,   |f_s| <= mu max(f_n, 0)  (Coulomb; when it slides, s = f_s)
//   F = f_n n + f_s
// This is the paper's incremental form e(t+h) = e(t) + k delta, d = c delta / h, f = e + d, with
// the normal spring written directly as k_n dn (the same for a linear spring, and no drift). s is
// kept per contact, keyed by the ordered pair of member slots, across sub-steps and MPS steps;
// it is re-projected onto the current tangent each sub-step and dropped when the pair separates.
//
// Damping from the restitution coefficient e (paper eq. 25), with the pair's effective mass made
// of the BODY masses (the bodies move rigidly): m_eff = M_A M_B / (M_A + M_B),
//   h_n = sqrt((ln e)^2 / (pi^2 + (ln e)^2)),  c_n = 2 h_n sqrt(m_eff k_n),
//   c_s = 2 h_s sqrt(m_eff k_s), h_s = tangential damping ratio (paper 0.1).
// eq. 25 is exact for a linear spring-dashpot whose contact ends when the overlap does.
//
// "No tension" is implemented as in the paper's DEM formulation: no force once the overlap is
// gone (the spring never pulls). While overlapping, f_n = spring + dashpot may be slightly
// negative in the last moments of a rebound; it is NOT clamped to >= 0, because that clamp ends
// the contact early and raises the restitution well above e (the contact ODE gives e = 0.2 ->
// 0.325, 0.5 -> 0.55, 0.9 -> 0.902), which would break eq. 25. The Coulomb limit uses max(f_n, 0).
//
// Sub-step event correction: a contact begins/ends inside a sub-step, but symplectic Euler
// applies the force at x_n over the whole window [t_n - h/2, t_n + h/2]. For the spring that is
// harmless (k dn is small at the event), for the dashpot it is a first-order error with a large
// constant. The dashpot force is therefore scaled by the part of that window spent in contact,
// min(1, dn / (|v.n| h) + 1/2); away from contact events the factor is 1. Measured worst
// restitution error over the event phase (e = 0.2): 29% -> 14% at h = t_c/10, 5.4% -> 2.9% at
// t_c/50, 2.2% -> 1.4% at t_c/100 (t_c = pi sqrt(m_eff / k_n)).
//
// Parameters (SI; paper values): k_n = k_s = 1000 N/m (1 N/mm), mu = 0.5, e = 0.2, h_s = 0.1.
// Candidate pairs come from a CellGrid over the member particles only (cell = D + skin),
// rebuilt by the caller when bodies have moved more than skin/2 (Verlet list).
#include <cstdint>
#include <string>
#include <vector>

#include "sim/neighbor_grid.hpp"
#include "sim/rigid_body.hpp"
#include "sim/vec.hpp"

namespace surge::sim {

// Keys for the case file in brackets.
struct DemContactParams {
    double k_n = 1000.0;                    // normal spring [N/m]     [dem.k_n]
    double k_s = 1000.0;                    // shear spring [N/m]      [dem.k_s]
    double mu = 0.5;                        // Coulomb friction [-]    [dem.mu]
    double restitution = 0.2;               // e in (0, 1] [-]         [dem.restitution]
    double tangential_damping_ratio = 0.1;  // h_s >= 0 [-]            [dem.tangential_damping]
    // The mass m in the dashpots' c = 2 h sqrt(m k) [kg]: 0 takes the contact's effective mass
    // (the two bodies' reduced mass), so that one contact returns the restitution e; > 0 a
    // fixed mass, the paper's particle mass (dem.damping_mass = "particle").
    double damping_mass = 0.0;
};

// "" or one message per bad parameter ("; "-separated), each naming its key.
std::string check_contact_params(const DemContactParams& p);

// Paper eq. 25: damping ratio of the linear spring-dashpot with restitution e in (0, 1].
double damping_ratio(double restitution);

// Coefficients of one contact for its effective mass.
struct ContactLaw {
    double k_n, k_s, c_n, c_s, mu;
    static ContactLaw make(double k_n, double k_s, double zeta_n, double zeta_s, double mu,
                           double m_eff);
};

// The spring-dashpot law above, shared by body-body and body-wall contacts. n: unit normal
// towards the first body; dn > 0: overlap [m]; v_rel: velocity of the first body's contact point
// relative to the second's [m/s]; h: sub-step [s]; shear: the contact's shear spring force [N],
// updated. Returns the force on the first body [N]; fn_out receives f_n.
Vec contact_force(const ContactLaw& law, const Vec& n, double dn, const Vec& v_rel, double h,
                  Vec& shear, double& fn_out);

// Per sub-step input of the contact models: member positions by slot and the body of each slot.
struct MemberState {
    const RigidBodies& bodies;
    const std::vector<Vec>& x;               // per slot [m]
    const std::vector<std::uint32_t>& body;  // per slot
};

// Per sub-step output: force and torque on each body, plus contact statistics.
struct BodyLoads {
    std::vector<Vec> force;      // [N]
    std::vector<double> torque;  // about the body centre [N m]
    std::int64_t contacts = 0;
    double max_overlap = 0;  // [m], body-body and surface contacts
    // The deepest body-body overlap [m] and its two bodies (deep_a < deep_b; -1: none).
    double body_overlap = 0;
    int deep_a = -1, deep_b = -1;
    void reset(std::size_t bodies) {
        force.assign(bodies, Vec::Zero());
        torque.assign(bodies, 0.0);
        contacts = 0;
        max_overlap = 0;
        body_overlap = 0;
        deep_a = deep_b = -1;
    }
};

// Body-body contacts with their shear-spring history.
class BodyContacts {
public:
    BodyContacts(const DemContactParams& params, double diameter);

    // diameter: the members' DEM diameter D [m].
    // Candidate pairs: member slots of different bodies closer than D + skin. Shear springs of
    // pairs that are still candidates are carried over.
    void rebuild(const MemberState& s, double skin);

    // Adds this sub-step's contact forces to `loads` and advances the shear springs.
    void accumulate(const MemberState& s, double h, BodyLoads& loads);

private:
    struct Pair {
        std::uint64_t key;  // slot_a << 32 | slot_b, slot_a < slot_b
        Vec shear;          // on slot_a's body [N]
    };
    DemContactParams params_;
    double diameter_, zeta_n_, zeta_s_;
    std::vector<Pair> pairs_;  // sorted by key
    std::vector<Pair> old_;    // scratch for rebuild
    std::vector<std::uint32_t> ids_;
    CellGrid grid_;
};

}  // namespace surge::sim
