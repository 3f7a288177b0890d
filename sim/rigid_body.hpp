#pragma once
// Rigid bodies: Koshizuka's passively moving solid model (paper Sec. 2.2, eq. 13).
//
// A body is a set of Kind::Rigid particles of equal mass m_p that keep a fixed shape. In the MPS
// step its particles are first moved exactly like fluid particles; restore_rigid_bodies() then
// replaces those candidate positions x_i and velocities v_i by the rigid motion that has the
// same linear and angular momentum (N members, r_i = x_i - x_c):
//   x_c   = (1/N) sum x_i                      (centre of mass of the candidates)        [m]
//   v_c   = (1/N) sum v_i                      (linear momentum M v_c = sum m_p v_i)     [m/s]
//   omega = m_p sum r_i x (v_i - v_c) / I      (angular momentum I omega about x_c)      [rad/s]
//   angle = angle + omega dt                                                             [rad]
//   x_i   = x_c + R(angle) ref_i,   v_i = v_c + omega x (x_i - x_c)
// with M = N m_p [kg] and I = m_p sum |ref_i|^2 [kg m^2] (point masses, the body's inertia in its
// rigid shape). Dividing by this I, rather than by the candidates' m_p sum |r_i|^2 (which
// differs from it by the candidates' small deformation), makes the restored members carry
// exactly the candidates' angular momentum. A single-particle body has I = 0: it has no
// orientation and omega stays 0.
//
// Rotation update: angle += omega dt with the new omega (the same symplectic order as the MPS
// position update x += u dt), not a least-squares fit of the rotation to the candidates. It is
// exact for a torque-free spinning body (constant omega, angle = omega t), has no atan bias and
// keeps the rotation driven by angular momentum as in the paper; the centre still follows the
// candidates' centre of mass. Positions are always regenerated from ref, so the shape is kept to
// round-off however many steps are taken.
//
// 2D: angle and omega are scalars (rotation about the out-of-plane axis); a 3D port needs a
// quaternion for the orientation and an inertia tensor here (and nowhere else in the DEM).
#include <cmath>
#include <cstdint>
#include <vector>

#include "sim/particles.hpp"
#include "sim/vec.hpp"

namespace surge::sim {

static_assert(kDim == 2, "rigid_body: 2D rotation (scalar angle/omega); 3D needs quaternions");

// R(angle) r
inline Vec rotate(const Vec& r, double angle) {
    const double c = std::cos(angle), s = std::sin(angle);
    return Vec(c * r[0] - s * r[1], s * r[0] + c * r[1]);
}
// z component of a x b
inline double cross(const Vec& a, const Vec& b) { return a[0] * b[1] - a[1] * b[0]; }
// (omega e_z) x r
inline Vec omega_cross(double omega, const Vec& r) { return Vec(-omega * r[1], omega * r[0]); }

struct RigidBodies {  // structure of arrays over bodies
    // CSR: particle indices of body b are members[member_off[b] .. member_off[b+1]). A position k
    // in `members` is the member's "slot"; DEM contact history is keyed by slots, so it survives
    // a reordering of the particle arrays as long as `members` is updated with it.
    std::vector<std::uint32_t> member_off{0}, members;
    std::vector<Vec> ref;                        // per slot: offset from the centre at angle 0 [m]
    std::vector<double> mass, inertia, density;  // per body [kg], [kg m^2], [kg/m^3]
    std::vector<Vec> xc, vc;                     // centre [m], centre velocity [m/s]
    std::vector<double> angle, omega;            // [rad], [rad/s]

    std::size_t count() const { return mass.size(); }
    std::uint32_t size_of(std::size_t b) const { return member_off[b + 1] - member_off[b]; }
    double particle_mass(std::size_t b) const { return mass[b] / size_of(b); }

    // Appends one body: Kind::Rigid particles with body id = the returned body index, at
    // centre + R(angle) (offset - mean offset), at rest. The offsets are re-centred on their mean
    // (equal-mass particles), so `centre` is the centre of mass. particle_mass [kg] is the mass of
    // one member (2D: density * l0^2 * out-of-plane thickness); density [kg/m^3] is stored for
    // the MPS part (the rigid particles' 1/rho). Throws std::invalid_argument for an empty shape
    // or non-positive density / particle mass.
    std::uint32_t add(Particles& p, const std::vector<Vec>& offsets, const Vec& centre,
                      double angle, double density, double particle_mass);
};

// Member position of slot k of body b from the body state.
inline Vec member_position(const RigidBodies& b, std::size_t body, std::size_t slot) {
    return b.xc[body] + rotate(b.ref[slot], b.angle[body]);
}

// Paper eq. 13: from the fluid-step candidates in p.x / p.v of the members, sets each body's
// x_c, v_c, omega, angle (momentum-conserving, see the top of this file) and writes the members
// back into the exact body shape (set_body_particles).
void restore_rigid_bodies(Particles& p, RigidBodies& b, double dt);

// Writes member x and v from the body state: x_i = x_c + R(angle) ref_i,
// v_i = v_c + omega x (x_i - x_c).
void set_body_particles(Particles& p, const RigidBodies& b);

}  // namespace surge::sim
