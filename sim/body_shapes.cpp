#include "sim/body_shapes.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace surge::sim {

const std::vector<std::string>& shape_names() {
    static const std::vector<std::string> names{"single", "line3", "plus", "square2x2", "disc"};
    return names;
}

namespace {

std::vector<Vec> lattice_shape(const std::string& name, double l0, double radius) {
    static_assert(kDim == 2, "make_shape: 2D lattice shapes; add 3D ones for a 3D port");
    if (name == "single") return {Vec(0, 0)};
    if (name == "line3") return {Vec(-l0, 0), Vec(0, 0), Vec(l0, 0)};
    if (name == "plus") return {Vec(0, 0), Vec(l0, 0), Vec(-l0, 0), Vec(0, l0), Vec(0, -l0)};
    if (name == "square2x2") {
        const double a = 0.5 * l0;
        return {Vec(-a, -a), Vec(a, -a), Vec(-a, a), Vec(a, a)};
    }
    if (name == "disc") {
        if (!(radius > 0)) throw std::invalid_argument("shape 'disc' needs a radius > 0");
        // Tolerance so that a radius of exactly k l0 includes the lattice points on the circle.
        const double r_tol = radius + 1e-9 * l0;
        const int n = static_cast<int>(std::floor(r_tol / l0));
        std::vector<Vec> out;
        for (int j = -n; j <= n; ++j)
            for (int i = -n; i <= n; ++i) {
                const Vec q(i * l0, j * l0);
                if (q.norm() <= r_tol) out.push_back(q);
            }
        return out;
    }
    std::ostringstream msg;
    msg << "unknown body shape '" << name << "' (known:";
    for (const auto& s : shape_names()) msg << ' ' << s;
    msg << ')';
    throw std::invalid_argument(msg.str());
}

}  // namespace

std::vector<Vec> make_shape(const std::string& name, double l0, double radius) {
    if (!(l0 > 0)) throw std::invalid_argument("make_shape: l0 must be > 0");
    std::vector<Vec> out = lattice_shape(name, l0, radius);
    Vec mean = Vec::Zero();
    for (const auto& q : out) mean += q;
    mean /= static_cast<double>(out.size());
    for (auto& q : out) q -= mean;
    return out;
}

std::string check_shape(const std::vector<Vec>& offsets, double l0) {
    if (!(l0 > 0)) return "l0 must be > 0";
    if (offsets.empty()) return "body shape has no particles";
    const std::size_t n = offsets.size();
    for (std::size_t i = 0; i < n; ++i)
        if (!offsets[i].allFinite()) return "particle " + std::to_string(i) + " is not finite";
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = i + 1; j < n; ++j) {
            const double d = (offsets[i] - offsets[j]).norm();
            if (d < 0.5 * l0) {
                std::ostringstream msg;
                msg << "particles " << i << " and " << j << " overlap (distance " << d / l0
                    << " l0 < 0.5 l0)";
                return msg.str();
            }
        }
    // Connectivity: flood fill from particle 0 over edges shorter than 1.5 l0.
    std::vector<char> seen(n, 0);
    std::vector<std::size_t> stack{0};
    seen[0] = 1;
    while (!stack.empty()) {
        const std::size_t i = stack.back();
        stack.pop_back();
        for (std::size_t j = 0; j < n; ++j)
            if (!seen[j] && (offsets[i] - offsets[j]).norm() < 1.5 * l0) {
                seen[j] = 1;
                stack.push_back(j);
            }
    }
    for (std::size_t j = 0; j < n; ++j)
        if (!seen[j])
            return "particle " + std::to_string(j) +
                   " is not connected to particle 0 (no chain of neighbours closer than 1.5 l0)";
    return "";
}

}  // namespace surge::sim
