#include "sim/rigid_body.hpp"

#include <numbers>
#include <stdexcept>

namespace surge::sim {

std::uint32_t RigidBodies::add(Particles& p, const std::vector<Vec>& offsets, const Vec& centre,
                               double angle0, double density0, double particle_mass0) {
    if (offsets.empty()) throw std::invalid_argument("RigidBodies::add: empty shape");
    if (!(density0 > 0)) throw std::invalid_argument("RigidBodies::add: density must be > 0");
    if (!(particle_mass0 > 0))
        throw std::invalid_argument("RigidBodies::add: particle mass must be > 0");
    const auto id = static_cast<std::uint32_t>(count());
    Vec mean = Vec::Zero();
    for (const auto& q : offsets) mean += q;
    mean /= static_cast<double>(offsets.size());
    double sum_r2 = 0;
    for (const auto& q : offsets) {
        const Vec r = q - mean;
        ref.push_back(r);
        sum_r2 += r.squaredNorm();
        members.push_back(static_cast<std::uint32_t>(p.size()));
        p.add(centre + rotate(r, angle0), Kind::Rigid, static_cast<std::int32_t>(id));
    }
    member_off.push_back(static_cast<std::uint32_t>(members.size()));
    mass.push_back(particle_mass0 * static_cast<double>(offsets.size()));
    inertia.push_back(particle_mass0 * sum_r2);
    density.push_back(density0);
    xc.push_back(centre);
    vc.push_back(Vec::Zero());
    angle.push_back(angle0);
    omega.push_back(0.0);
    return id;
}

void restore_rigid_bodies(Particles& p, RigidBodies& b, double dt) {
    for (std::size_t body = 0; body < b.count(); ++body) {
        const std::uint32_t k0 = b.member_off[body], k1 = b.member_off[body + 1];
        const double inv_n = 1.0 / static_cast<double>(k1 - k0);
        Vec x_mean = Vec::Zero(), v_mean = Vec::Zero();
        for (std::uint32_t k = k0; k < k1; ++k) {
            x_mean += p.x[b.members[k]];
            v_mean += p.v[b.members[k]];
        }
        x_mean *= inv_n;
        v_mean *= inv_n;
        double spin = 0;  // angular momentum about x_mean per unit particle mass
        for (std::uint32_t k = k0; k < k1; ++k) {
            const std::uint32_t i = b.members[k];
            spin += cross(p.x[i] - x_mean, p.v[i] - v_mean);
        }
        b.xc[body] = x_mean;
        b.vc[body] = v_mean;
        b.omega[body] = b.inertia[body] > 0 ? b.particle_mass(body) * spin / b.inertia[body] : 0;
        // Wrapped so cos/sin keep full precision over long spinning runs.
        b.angle[body] = std::remainder(b.angle[body] + b.omega[body] * dt, 2 * std::numbers::pi);
    }
    set_body_particles(p, b);
}

void set_body_particles(Particles& p, const RigidBodies& b) {
    for (std::size_t body = 0; body < b.count(); ++body) {
        const double c = std::cos(b.angle[body]), s = std::sin(b.angle[body]);
        for (std::uint32_t k = b.member_off[body]; k < b.member_off[body + 1]; ++k) {
            const Vec& r0 = b.ref[k];
            const Vec r(c * r0[0] - s * r0[1], s * r0[0] + c * r0[1]);
            const std::uint32_t i = b.members[k];
            p.x[i] = b.xc[body] + r;
            p.v[i] = b.vc[body] + omega_cross(b.omega[body], r);
        }
    }
}

}  // namespace surge::sim
