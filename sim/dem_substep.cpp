#include "sim/dem_substep.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

namespace surge::sim {

std::string check_dem_params(const DemContactParams& contact, const FloorParams& floor,
                             const DemOptions& opt) {
    std::ostringstream msg;
    auto add = [&](const std::string& m) {
        if (m.empty()) return;
        if (msg.tellp() > 0) msg << "; ";
        msg << m;
    };
    add(check_contact_params(contact));
    add(check_floor_params(floor));
    if (opt.mode != "adaptive" && opt.mode != "fixed")
        add("dem.substep_mode must be 'adaptive' or 'fixed' (got '" + opt.mode + "')");
    if (opt.fixed_substeps < 1)
        add("dem.fixed_substeps must be >= 1 (got " + std::to_string(opt.fixed_substeps) + ")");
    if (!(opt.critical_fraction > 0 && opt.critical_fraction <= 1))
        add("dem.critical_fraction must be in (0, 1] (got " +
            std::to_string(opt.critical_fraction) + ")");
    if (opt.max_substeps < 1)
        add("DEM max_substeps must be >= 1 (got " + std::to_string(opt.max_substeps) + ")");
    if (!(opt.max_accel >= 0))
        add("DEM max_accel must be >= 0, 0 = off (got " + std::to_string(opt.max_accel) + ")");
    return msg.str();
}

double member_diameter(const DemOptions& opt, double l0) {
    return opt.contact_diameter > 0 ? opt.contact_diameter : l0;
}

DemSubstepper::DemSubstepper(DemContactParams contact, FloorParams floor, DemOptions opt, double l0)
    : contact_(contact),
      floor_(std::move(floor)),
      opt_(std::move(opt)),
      l0_(l0),
      skin_(0.2 * l0),
      body_contacts_(contact_, member_diameter(opt_, l0)),
      floor_contacts_(floor_, member_diameter(opt_, l0)) {
    surface_force_.assign(floor_contacts_.surfaces(), Vec::Zero());
}

int DemSubstepper::substeps_for(double dt, const RigidBodies& b) const {
    if (opt_.mode == "fixed") return opt_.fixed_substeps;
    if (b.count() == 0 || !(dt > 0)) return 1;
    const double m_min = *std::min_element(b.mass.begin(), b.mass.end());
    const bool pairs = opt_.body_body && b.count() > 1;
    const double m_eff = pairs ? 0.5 * m_min : m_min;
    double k_max = 0;
    if (pairs) k_max = std::max({k_max, contact_.k_n, contact_.k_s});
    if (opt_.body_floor) k_max = std::max(k_max, floor_.k);
    if (!(k_max > 0)) return 1;
    const double t_c = std::numbers::pi * std::sqrt(m_eff / k_max);
    const double n = std::ceil(dt / (opt_.critical_fraction * t_c));
    return static_cast<int>(std::clamp(n, 1.0, static_cast<double>(opt_.max_substeps)));
}

void DemSubstepper::update_members(const RigidBodies& b) {
    x_.resize(b.members.size());
    body_.resize(b.members.size());
    for (std::size_t body = 0; body < b.count(); ++body)
        for (std::uint32_t k = b.member_off[body]; k < b.member_off[body + 1]; ++k) {
            x_[k] = member_position(b, body, k);
            body_[k] = static_cast<std::uint32_t>(body);
        }
}

double DemSubstepper::moved_since_rebuild(const RigidBodies& b) const {
    double worst = 0;
    for (std::size_t body = 0; body < b.count(); ++body) {
        const double turn =
            std::abs(std::remainder(b.angle[body] - angle_built_[body], 2 * std::numbers::pi));
        worst = std::max(worst, (b.xc[body] - xc_built_[body]).norm() + reach_[body] * turn);
    }
    return worst;
}

void DemSubstepper::rebuild(const RigidBodies& b) {
    body_contacts_.rebuild(MemberState{b, x_, body_}, skin_);
    xc_built_ = b.xc;
    angle_built_ = b.angle;
    ++stats_.list_rebuilds;
}

void DemSubstepper::advance(Particles& p, RigidBodies& b, double dt, const Vec& external_accel) {
    const std::size_t nb = b.count();
    std::fill(surface_force_.begin(), surface_force_.end(), Vec::Zero());
    if (nb == 0 || !(dt > 0)) {
        stats_.substeps_last = 0;
        stats_.contacts_last = 0;
        return;
    }
    const int n = substeps_for(dt, b);
    const double h = dt / n;
    reach_.assign(nb, 0.0);
    for (std::size_t body = 0; body < nb; ++body)
        for (std::uint32_t k = b.member_off[body]; k < b.member_off[body + 1]; ++k)
            reach_[body] = std::max(reach_[body], b.ref[k].norm());
    const bool bodies_changed = nb != bodies_seen_ || b.members.size() != members_seen_;
    const bool list_stale = bodies_changed || xc_built_.size() != nb;
    accel_fluid_.assign(nb, Vec::Zero());
    alpha_fluid_.assign(nb, 0.0);
    if (opt_.mps_moved_bodies) {
        const bool have_start = vc_end_.size() == nb && !bodies_changed;
        for (std::size_t body = 0; body < nb; ++body) {
            b.xc[body] -= dt * b.vc[body];
            b.angle[body] -= dt * b.omega[body];
            if (have_start) {
                accel_fluid_[body] = (b.vc[body] - vc_end_[body]) / dt;
                alpha_fluid_[body] = (b.omega[body] - omega_end_[body]) / dt;
                b.vc[body] = vc_end_[body];
                b.omega[body] = omega_end_[body];
            }
        }
    }
    const MemberState state{b, x_, body_};
    // A body that goes non-finite or travels 50 l0 within one MPS step has gone unstable (at
    // l0 = 7 mm and dt = 1 ms that is 350 m/s). The sub-steps stop there, and the solver's
    // checks after the step stop the run with a diagnostic naming the particle; going on
    // would size the contact grid to the bodies' spread (a run with bodies of 1e-8 kg/m^3
    // asked for gigabytes and died of std::bad_alloc).
    start_xc_ = b.xc;
    const double travel2 = (50.0 * l0_) * (50.0 * l0_);
    auto gone = [&]() {
        for (std::size_t body = 0; body < nb; ++body)
            if (!b.xc[body].allFinite() || !std::isfinite(b.angle[body]) ||
                (b.xc[body] - start_xc_[body]).squaredNorm() > travel2)
                return true;
        return false;
    };
    const double diameter = member_diameter(opt_, l0_);
    stats_.body_overlap_last = 0;
    stats_.body_overlap_a = stats_.body_overlap_b = -1;
    for (int step = 0; step < n; ++step) {
        if (step > 0 && gone()) break;
        update_members(b);
        if (opt_.body_body && ((step == 0 && list_stale) || moved_since_rebuild(b) > 0.5 * skin_))
            rebuild(b);
        loads_.reset(nb);
        if (opt_.body_body) body_contacts_.accumulate(state, h, loads_);
        if (opt_.body_floor) {
            floor_contacts_.accumulate(state, h, loads_);
            for (std::size_t q = 0; q < surface_force_.size(); ++q)
                surface_force_[q] += floor_contacts_.surface_force(q) * (h / dt);
        }
        for (std::size_t body = 0; body < nb; ++body) {
            Vec a = loads_.force[body] / b.mass[body];
            if (opt_.max_accel > 0 && a.norm() > opt_.max_accel) a *= opt_.max_accel / a.norm();
            b.vc[body] += h * (a + external_accel + accel_fluid_[body]);
            b.omega[body] += h * alpha_fluid_[body];
            if (opt_.torque && b.inertia[body] > 0)
                b.omega[body] += h * loads_.torque[body] / b.inertia[body];
            b.xc[body] += h * b.vc[body];
            b.angle[body] += h * b.omega[body];
        }
        stats_.max_overlap_ratio = std::max(stats_.max_overlap_ratio, loads_.max_overlap / l0_);
        if (loads_.body_overlap / diameter > stats_.body_overlap_last) {
            stats_.body_overlap_last = loads_.body_overlap / diameter;
            stats_.body_overlap_a = loads_.deep_a;
            stats_.body_overlap_b = loads_.deep_b;
        }
    }
    stats_.body_overlap_max = std::max(stats_.body_overlap_max, stats_.body_overlap_last);
    for (auto& a : b.angle) a = std::remainder(a, 2 * std::numbers::pi);
    vc_end_ = b.vc;
    omega_end_ = b.omega;
    bodies_seen_ = nb;
    members_seen_ = b.members.size();
    set_body_particles(p, b);
    stats_.substeps_total += n;
    stats_.substeps_last = n;
    stats_.contacts_last = loads_.contacts;
}

}  // namespace surge::sim
