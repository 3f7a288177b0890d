#include "sim/scene.hpp"

#include <algorithm>
#include <cmath>

namespace surge::sim {

int Scene::count(Kind k) const {
    return static_cast<int>(std::count(particles.kind.begin(), particles.kind.end(), k));
}

int Scene::wall_index(const std::string& name) const {
    for (std::size_t i = 0; i < walls.size(); ++i)
        if (walls[i].name == name) return static_cast<int>(i);
    return -1;
}

namespace {

bool in_block(const FluidBlock& b, double x, double y) {
    if (x < b.x0 || x > b.x1 || y < b.y0) return false;
    if (b.shape == "rect") return y < b.y1;
    const double s = (x - b.x0) / (b.x1 - b.x0);
    return y < b.y0 + b.depth_upstream + s * (b.depth_downstream - b.depth_upstream);
}

}  // namespace

Scene build_scene(const Case& c) {
    static_assert(kDim == 2, "build_scene: the lattice below is 2D");
    const Params& P = c.params;
    const double l0 = P.real("particles.l0");
    const double L = P.real("flume.length"), H = P.real("flume.height");
    const int nw = static_cast<int>(P.integer("flume.wall_layers"));
    const int nd = static_cast<int>(P.integer("flume.dummy_layers"));
    const int layers = nw + nd;
    const bool up = P.flag("flume.upstream_wall"), end = P.flag("flume.end_wall");
    const int nx = static_cast<int>(std::lround(L / l0));
    const int ny = static_cast<int>(std::lround(H / l0));

    Scene s;
    s.walls = {{"bed"}, {"upstream"}, {"end"}};
    const bool gate = P.real("flume.gate_open_time") > 0.0;
    if (gate) s.walls.push_back({"gate", P.real("flume.gate_open_time")});
    s.wall_face.resize(s.walls.size());
    Particles& p = s.particles;

    // Fluid first (block order, then lattice order): deterministic and contiguous.
    for (int i = 0; i < nx; ++i)
        for (int j = 0; j < ny; ++j) {
            const double x = (i + 0.5) * l0, y = (j + 0.5) * l0;
            for (const auto& b : c.fluid)
                if (in_block(b, x, y)) {
                    p.add(Vec(x, y), Kind::Fluid);
                    break;
                }
        }

    // Walls: lattice points outside [0, L] x [0, H] within `layers` of it. The layer index is the
    // Chebyshev distance (in lattice steps) to the fluid region, so corners are filled too.
    const int i_lo = up ? -layers : 0, i_hi = end ? nx + layers : nx;
    for (int i = i_lo; i < i_hi; ++i)
        for (int j = -layers; j < ny; ++j) {
            const int dx = i < 0 ? -i : (i >= nx ? i - nx + 1 : 0);
            const int dy = j < 0 ? -j : 0;
            const int d = std::max(dx, dy);
            if (d == 0) continue;
            int wall = 0;  // bed
            if (dx > 0 && dy == 0) wall = i < 0 ? 1 : 2;
            const Kind k = d <= nw ? Kind::Wall : Kind::Dummy;
            const auto id = static_cast<std::uint32_t>(p.size());
            p.add(Vec((i + 0.5) * l0, (j + 0.5) * l0), k, -1, wall);
            if (d == 1 && wall != 0) s.wall_face[wall].push_back(id);
            if (d == 1 && wall == 0) s.wall_face[0].push_back(id);
        }

    if (gate) {
        // A wall of `layers` columns whose upstream face is at gate_x; fluid must be upstream.
        const int g = static_cast<int>(std::lround(P.real("flume.gate_x") / l0));
        const int gw = static_cast<int>(s.walls.size()) - 1;
        for (int i = g; i < std::min(g + layers, nx); ++i)
            for (int j = 0; j < ny; ++j) {
                const double x = (i + 0.5) * l0, y = (j + 0.5) * l0;
                bool fluid_here = false;
                for (const auto& b : c.fluid) fluid_here |= in_block(b, x, y);
                if (fluid_here) continue;
                const int d = i - g + 1;
                const auto id = static_cast<std::uint32_t>(p.size());
                p.add(Vec(x, y), d <= nw ? Kind::Wall : Kind::Dummy, -1, gw);
                if (d == 1) s.wall_face[gw].push_back(id);
            }
    }

    SceneInfo& info = s.info;
    info.case_name = c.name;
    info.l0 = l0;
    info.slope_rad = P.real("physics.slope_deg") * M_PI / 180.0;
    info.domain_min = Vec::Constant(1e300);
    info.domain_max = Vec::Constant(-1e300);
    for (const auto& x : p.x) {
        info.domain_min = info.domain_min.cwiseMin(x);
        info.domain_max = info.domain_max.cwiseMax(x);
    }
    info.meter_x = end ? L : 0.0;
    info.body_count = 0;
    return s;
}

}  // namespace surge::sim
