#include "sim/dem_contact.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

namespace surge::sim {

std::string check_contact_params(const DemContactParams& p) {
    std::ostringstream msg;
    auto bad = [&](const char* key, const char* rule, double value) {
        if (msg.tellp() > 0) msg << "; ";
        msg << key << " must be " << rule << " (got " << value << ")";
    };
    if (!(p.k_n >= 0)) bad("dem.k_n", ">= 0 [N/m]", p.k_n);
    if (!(p.k_s >= 0)) bad("dem.k_s", ">= 0 [N/m]", p.k_s);
    if (!(p.mu >= 0)) bad("dem.mu", ">= 0", p.mu);
    if (!(p.restitution > 0 && p.restitution <= 1))
        bad("dem.restitution", "in (0, 1]", p.restitution);
    if (!(p.tangential_damping_ratio >= 0))
        bad("dem.tangential_damping", ">= 0", p.tangential_damping_ratio);
    if (!(p.damping_mass >= 0)) bad("dem.damping_mass", ">= 0 [kg]", p.damping_mass);
    return msg.str();
}

double damping_ratio(double restitution) {
    const double l = std::log(restitution);
    return std::sqrt(l * l / (std::numbers::pi * std::numbers::pi + l * l));
}

ContactLaw ContactLaw::make(double k_n, double k_s, double zeta_n, double zeta_s, double mu,
                            double m_eff) {
    return {k_n, k_s, 2 * zeta_n * std::sqrt(m_eff * k_n), 2 * zeta_s * std::sqrt(m_eff * k_s), mu};
}

Vec contact_force(const ContactLaw& law, const Vec& n, double dn, const Vec& v_rel, double h,
                  Vec& shear, double& fn_out) {
    const double vn = v_rel.dot(n);  // > 0: separating
    // Part of the sub-step window spent in contact (see the top of the header).
    const double window = std::abs(vn) * h;
    const double in_contact = dn < 0.5 * window ? dn / window + 0.5 : 1.0;
    const double fn = law.k_n * dn - law.c_n * vn * in_contact;
    const Vec vt = v_rel - vn * n;
    shear -= shear.dot(n) * n;  // follow the rotation of the contact plane
    shear -= (law.k_s * h) * vt;
    Vec ft = shear - law.c_s * vt;
    const double limit = law.mu * std::max(fn, 0.0);
    const double ft_norm = ft.norm();
    if (ft_norm > limit) {  // sliding: the spring carries the Coulomb force
        ft *= ft_norm > 0 ? limit / ft_norm : 0.0;
        shear = ft;
    }
    fn_out = fn;
    return fn * n + ft;
}

BodyContacts::BodyContacts(const DemContactParams& params, double diameter)
    : params_(params),
      diameter_(diameter),
      zeta_n_(damping_ratio(params.restitution)),
      zeta_s_(params.tangential_damping_ratio) {}

void BodyContacts::rebuild(const MemberState& s, double skin) {
    const std::size_t n = s.x.size();
    if (ids_.size() != n) {
        ids_.resize(n);
        for (std::size_t k = 0; k < n; ++k) ids_[k] = static_cast<std::uint32_t>(k);
    }
    std::swap(old_, pairs_);
    pairs_.clear();
    const double range = diameter_ + skin;
    grid_.build(s.x, ids_, range);
    for (std::uint32_t a = 0; a < n; ++a) {
        grid_.for_each_candidate(s.x[a], range, [&](std::uint32_t c) {
            if (c > a && s.body[c] != s.body[a] && (s.x[c] - s.x[a]).squaredNorm() < range * range)
                pairs_.push_back({(std::uint64_t{a} << 32) | c, Vec::Zero()});
        });
    }
    auto by_key = [](const Pair& l, const Pair& r) { return l.key < r.key; };
    std::sort(pairs_.begin(), pairs_.end(), by_key);
    // Carry the shear history over (both lists are sorted: one merge pass).
    auto it = old_.begin();
    for (auto& pr : pairs_) {
        while (it != old_.end() && it->key < pr.key) ++it;
        if (it != old_.end() && it->key == pr.key) pr.shear = it->shear;
    }
}

void BodyContacts::accumulate(const MemberState& s, double h, BodyLoads& loads) {
    const RigidBodies& b = s.bodies;
    for (auto& pr : pairs_) {
        const auto ka = static_cast<std::uint32_t>(pr.key >> 32);
        const auto kb = static_cast<std::uint32_t>(pr.key & 0xffffffffu);
        const Vec d = s.x[ka] - s.x[kb];
        const double dist2 = d.squaredNorm();
        if (dist2 >= diameter_ * diameter_ ||
            dist2 == 0) {  // apart (or coincident: no normal defined)
            pr.shear.setZero();
            continue;
        }
        const double dist = std::sqrt(dist2);
        const Vec n = d / dist;
        const double dn = diameter_ - dist;
        const std::uint32_t A = s.body[ka], B = s.body[kb];
        const Vec c = s.x[kb] + (0.5 * dist) * n;
        const Vec ra = c - b.xc[A], rb = c - b.xc[B];
        const Vec v_rel =
            (b.vc[A] + omega_cross(b.omega[A], ra)) - (b.vc[B] + omega_cross(b.omega[B], rb));
        const double m_eff = params_.damping_mass > 0
                                 ? params_.damping_mass
                                 : b.mass[A] * b.mass[B] / (b.mass[A] + b.mass[B]);
        const ContactLaw law =
            ContactLaw::make(params_.k_n, params_.k_s, zeta_n_, zeta_s_, params_.mu, m_eff);
        double fn;
        const Vec f = contact_force(law, n, dn, v_rel, h, pr.shear, fn);
        loads.force[A] += f;
        loads.force[B] -= f;
        loads.torque[A] += cross(ra, f);
        loads.torque[B] -= cross(rb, f);
        ++loads.contacts;
        loads.max_overlap = std::max(loads.max_overlap, dn);
        if (dn > loads.body_overlap) {
            loads.body_overlap = dn;
            loads.deep_a = static_cast<int>(std::min(A, B));
            loads.deep_b = static_cast<int>(std::max(A, B));
        }
    }
}

}  // namespace surge::sim
