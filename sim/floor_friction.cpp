#include "sim/floor_friction.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace surge::sim {

std::string check_floor_params(const FloorParams& p) {
    std::ostringstream msg;
    auto bad = [&](const std::string& key, const char* rule, double value) {
        if (msg.tellp() > 0) msg << "; ";
        msg << key << " must be " << rule << " (got " << value << ")";
    };
    if (!(p.k >= 0)) bad("floor.k", ">= 0 [N/m]", p.k);
    if (!(p.mu >= 0)) bad("floor.mu", ">= 0", p.mu);
    if (!(p.restitution > 0 && p.restitution <= 1))
        bad("floor.restitution", "in (0, 1]", p.restitution);
    if (!(p.tangential_damping_ratio >= 0))
        bad("floor.tangential_damping", ">= 0", p.tangential_damping_ratio);
    if (!(p.wall_mu >= 0)) bad("end-wall mu", ">= 0", p.wall_mu);
    if (!(p.damping_mass >= 0)) bad("dem.damping_mass", ">= 0 [kg]", p.damping_mass);
    for (std::size_t i = 0; i < p.end_walls.size(); ++i) {
        const auto& w = p.end_walls[i];
        const std::string key = "floor.end_walls[" + std::to_string(i) + "]";
        if (w.facing != 1 && w.facing != -1) bad(key + ".facing", "+1 or -1", w.facing);
        if (!std::isfinite(w.x)) bad(key + ".x", "finite", w.x);
    }
    return msg.str();
}

FloorContacts::FloorContacts(const FloorParams& params, double diameter)
    : params_(params),
      diameter_(diameter),
      zeta_n_(damping_ratio(params.restitution)),
      zeta_s_(params.tangential_damping_ratio) {
    planes_.push_back({Vec(0, 0), Vec(0, 1), params.mu});
    for (const auto& w : params.end_walls)
        planes_.push_back({Vec(w.x, 0), Vec(w.facing, 0), params.wall_mu});
    surface_force_.assign(planes_.size(), Vec::Zero());
}

void FloorContacts::accumulate(const MemberState& s, double h, BodyLoads& loads) {
    const RigidBodies& b = s.bodies;
    const std::size_t np = planes_.size();
    // Bodies are only ever appended, so old slots keep their history when this grows.
    if (shear_.size() != s.x.size() * np) shear_.resize(s.x.size() * np, Vec::Zero());
    std::fill(surface_force_.begin(), surface_force_.end(), Vec::Zero());
    const double radius = 0.5 * diameter_;
    for (std::size_t k = 0; k < s.x.size(); ++k) {
        for (std::size_t q = 0; q < np; ++q) {
            if (q == 0 && !params_.bed) continue;
            const Plane& pl = planes_[q];
            Vec& shear = shear_[k * np + q];
            const double gap = (s.x[k] - pl.point).dot(pl.normal);  // centre height over surface
            if (gap >= radius) {
                shear.setZero();
                continue;
            }
            const std::uint32_t body = s.body[k];
            const Vec c = s.x[k] - gap * pl.normal;
            const Vec r = c - b.xc[body];
            const Vec v = b.vc[body] + omega_cross(b.omega[body], r);
            const double m = params_.damping_mass > 0 ? params_.damping_mass : b.mass[body];
            const ContactLaw law =
                ContactLaw::make(params_.k, params_.k, zeta_n_, zeta_s_, pl.mu, m);
            double fn;
            const Vec f = contact_force(law, pl.normal, radius - gap, v, h, shear, fn);
            loads.force[body] += f;
            loads.torque[body] += cross(r, f);
            surface_force_[q] -= f;
            ++loads.contacts;
            loads.max_overlap = std::max(loads.max_overlap, radius - gap);
        }
    }
}

}  // namespace surge::sim
