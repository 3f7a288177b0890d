#include "sim/probes.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace surge::sim {

double LoadProbe::sample(const Particles& p) const {
    double s = 0;
    for (auto i : face) s += std::max(p.p[i], 0.0);
    return s * l0 * width;
}

double PointProbe::sample(const Particles& p) const {
    if (spec.kind == "front") {
        double xmax = -std::numeric_limits<double>::infinity();
        for (std::size_t i = 0; i < p.size(); ++i)
            if (p.kind[i] == Kind::Fluid) xmax = std::max(xmax, p.x[i].x());
        return std::isfinite(xmax) ? xmax - spec.origin : 0.0;
    }
    if (spec.kind == "body_vx") {  // mean member velocity = the centre's (rigid motion)
        double sum = 0;
        int n = 0;
        for (std::size_t i = 0; i < p.size(); ++i)
            if (p.kind[i] == Kind::Rigid && p.body[i] == spec.body) {
                sum += p.v[i].x();
                ++n;
            }
        return n ? sum / n : 0.0;
    }
    const Vec c(spec.x, spec.y);
    const double r2 = spec.radius * spec.radius;
    double sum = 0;
    int n = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
        if (p.kind[i] == Kind::Fluid && (p.x[i] - c).squaredNorm() < r2) {
            sum += p.p[i];
            ++n;
        }
    return n ? sum / n : 0.0;
}

double centred_average(const std::vector<double>& v, std::size_t i, int window) {
    const std::size_t k = std::min({static_cast<std::size_t>(window / 2), i, v.size() - 1 - i});
    double s = 0;
    for (std::size_t j = i - k; j <= i + k; ++j) s += v[j];
    return s / static_cast<double>(2 * k + 1);
}

std::vector<double> moving_average(const std::vector<double>& v, int window) {
    std::vector<double> out(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) out[i] = centred_average(v, i, window);
    return out;
}

double flow_depth(const Scene& s, double x0, double x1, double l0) {
    const Particles& p = s.particles;
    const double col = 2.0 * l0, gap = 1.5 * l0;
    const auto ncol = static_cast<std::size_t>(std::max(1.0, std::ceil((x1 - x0) / col)));
    std::vector<std::vector<double>> heights(ncol);
    for (std::size_t i = 0; i < p.size(); ++i) {
        if (!is_mobile(p.kind[i])) continue;
        const double x = p.x[i].x();
        if (x <= x0 || x > x1) continue;
        const auto c = std::min(ncol - 1, static_cast<std::size_t>((x - x0) / col));
        heights[c].push_back(p.x[i].y());
    }
    double depth = 0;
    for (auto& h : heights) {
        std::sort(h.begin(), h.end());
        // The column's flow: from a particle on the bed up through gaps of at most 1.5 l0.
        if (h.empty() || h.front() > gap) continue;
        double top = h.front();
        for (double y : h) {
            if (y - top > gap) break;
            top = y;
        }
        depth = std::max(depth, top + 0.5 * l0);
    }
    return depth;
}

SurgeMeasures surge_measures(const Scene& s, double l0, double window, double bed_reach) {
    SurgeMeasures m;
    const Particles& p = s.particles;
    double xf = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < p.size(); ++i)
        if (is_mobile(p.kind[i])) xf = std::max(xf, p.x[i].x());
    if (!std::isfinite(xf)) return m;
    m.front_x = xf;
    m.front_depth = flow_depth(s, xf - window, xf, l0);
    const RigidBodies& b = s.bodies;
    if (b.count() == 0) return m;
    int in = 0;
    for (std::size_t k = 0; k < b.count(); ++k)
        if (b.xc[k].x() > xf - window) ++in;
    m.front_body_share = static_cast<double>(in) / b.count();
    // On the bed: a member within the floor contact's reach.
    std::vector<char> on_bed(b.count(), 0);
    for (std::size_t i = 0; i < p.size(); ++i)
        if (p.kind[i] == Kind::Rigid && p.x[i].y() < bed_reach) on_bed[p.body[i]] = 1;
    m.bodies_on_bed_share =
        static_cast<double>(std::count(on_bed.begin(), on_bed.end(), 1)) / b.count();
    return m;
}

LoadFigures load_figures(const std::vector<double>& t, const std::vector<double>& avg,
                         double impact_threshold) {
    LoadFigures f;
    if (t.empty()) return f;
    std::size_t imp = t.size();
    for (std::size_t i = 0; i < t.size(); ++i)
        if (avg[i] > impact_threshold) {
            imp = i;
            break;
        }
    const double t_end = t.back();
    double sum = 0;
    int n = 0;
    for (std::size_t i = 0; i < t.size(); ++i)
        if (t[i] >= t_end - 0.1 * (t_end - t.front())) {
            sum += avg[i];
            ++n;
        }
    f.final_load = n ? sum / n : 0.0;
    if (imp == t.size()) return f;
    f.impact_time = t[imp];
    std::size_t ip = imp;
    for (std::size_t i = imp; i < t.size(); ++i)
        if (avg[i] > avg[ip]) ip = i;
    f.peak_load = avg[ip];
    f.peak_time = t[ip];
    f.peak_time_after_impact = t[ip] - f.impact_time;
    // Rise time: first crossing of 10 % and of 90 % of the peak. Searched from the start of
    // the record, not from the impact: with a peak under 10 x the impact threshold the 10 %
    // crossing comes before the impact (otherwise no earlier sample reaches it).
    double t10 = -1, t90 = -1;
    for (std::size_t i = 0; i <= ip; ++i) {
        if (t10 < 0 && avg[i] >= 0.1 * f.peak_load) t10 = t[i];
        if (t90 < 0 && avg[i] >= 0.9 * f.peak_load) t90 = t[i];
    }
    if (t10 >= 0 && t90 >= 0) f.rise_time = t90 - t10;
    return f;
}

StillWaterLoad still_water_load(const Params& P, const Scene& s) {
    StillWaterLoad out;
    const double theta = P.real("physics.slope_deg") * M_PI / 180.0;
    const bool upstream = P.flag("flume.upstream_wall");
    if (P.str("load.wall") != "end" || !P.flag("flume.end_wall") || theta < 0.0 ||
        (theta == 0.0 && !upstream))
        return out;
    const double l0 = P.real("particles.l0"), rho = P.real("fluid.density");
    const double g = P.real("physics.gravity"), width = P.real("load.width");
    const double L = end_wall_face(P);  // from the upstream wall's face at x = 0
    // The load of a pool of area A, or NaN where it would spill over the bed's upstream end.
    auto load = [&](double A) {
        const double t = std::tan(theta);
        double h = theta > 0.0 ? std::sqrt(2.0 * A * t) : 0.0;
        if (theta == 0.0 || h / t > L) {
            if (!upstream) return std::numeric_limits<double>::quiet_NaN();
            h = A / L + 0.5 * L * t;
        }
        return 0.5 * rho * g * std::cos(theta) * h * h * width;
    };
    const double fluid_area = s.count(Kind::Fluid) * l0 * l0;
    double body_mass = 0;  // [kg] over physics.thickness
    for (double m : s.bodies.mass) body_mass += m;
    const double body_area = body_mass / (rho * P.real("physics.thickness"));
    out.fluid = load(fluid_area);
    out.with_bodies = load(fluid_area + body_area);
    return out;
}

}  // namespace surge::sim
