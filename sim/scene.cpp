#include "sim/scene.hpp"

#include <algorithm>
#include <cmath>
#include <random>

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

struct PlacedBody {
    Vec centre;
    double angle;
    Vec velocity;
};

std::vector<Vec> body_points(const std::vector<Vec>& shape, const Vec& c, double angle) {
    std::vector<Vec> pts;
    for (const auto& o : shape) pts.push_back(c + rotate(o, angle));
    return pts;
}

// Explicit [[body]] entries, then bodies.count more at random (seeded) in the region, each
// accepted only when its particles keep l0 from every particle already placed.
std::vector<PlacedBody> place_bodies(const Case& c, const std::vector<Vec>& shape) {
    const Params& P = c.params;
    const double l0 = P.real("particles.l0");
    std::vector<PlacedBody> out;
    std::vector<Vec> taken;
    for (const auto& b : c.bodies) {
        out.push_back({Vec(b.x, b.y), b.angle, Vec(b.vx, b.vy)});
        for (const auto& q : body_points(shape, out.back().centre, b.angle)) taken.push_back(q);
    }
    const int n = static_cast<int>(P.integer("bodies.count"));
    if (n == 0) return out;
    double reach = 0;
    for (const auto& o : shape) reach = std::max(reach, o.norm());
    const double m = reach + 0.5 * l0;
    std::mt19937_64 rng(static_cast<std::uint64_t>(P.integer("bodies.seed")));
    std::uniform_real_distribution<double> ux(P.real("bodies.region_x0") + m,
                                              P.real("bodies.region_x1") - m);
    std::uniform_real_distribution<double> uy(P.real("bodies.region_y0") + m,
                                              P.real("bodies.region_y1") - m);
    std::uniform_real_distribution<double> ua(0.0, 2.0 * M_PI);
    const double l02 = l0 * l0;
    for (int k = 0; k < n; ++k) {
        bool ok = false;
        for (int attempt = 0; attempt < 5000 && !ok; ++attempt) {
            const Vec centre(ux(rng), uy(rng));
            const double angle = ua(rng);
            const auto pts = body_points(shape, centre, angle);
            ok = true;
            for (const auto& q : pts) {
                for (const auto& t : taken)
                    if ((q - t).squaredNorm() < l02) {
                        ok = false;
                        break;
                    }
                if (!ok) break;
            }
            if (ok) {
                out.push_back({centre, angle, Vec::Zero()});
                taken.insert(taken.end(), pts.begin(), pts.end());
            }
        }
        if (!ok)
            throw CaseError(key_where(c, "bodies.count") + ": bodies.count = " + std::to_string(n) +
                            ": only " + std::to_string(k) +
                            " bodies fit in the region bodies.region_* without overlap; expected a "
                            "larger region or fewer bodies");
    }
    return out;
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
    const int nx = static_cast<int>(std::lround(L / l0));  // end_wall_face = nx l0
    const int ny = static_cast<int>(std::lround(H / l0));

    Scene s;
    s.walls = {{"bed"}, {"upstream"}, {"end"}};
    const bool gate = case_has_gate(P);
    if (gate) s.walls.push_back({"gate", P.real("flume.gate_open_time")});
    s.wall_face.resize(s.walls.size());
    Particles& p = s.particles;

    // Bodies are placed first so that fluid lattice points they cover are left out.
    const bool has_bodies = P.integer("bodies.count") > 0 || !c.bodies.empty();
    const std::vector<Vec> shape = has_bodies ? case_body_shape(c) : std::vector<Vec>{};
    const std::vector<PlacedBody> placed = has_bodies ? place_bodies(c, shape)
                                                      : std::vector<PlacedBody>{};
    std::vector<Vec> body_pts;
    for (const auto& b : placed)
        for (const auto& q : body_points(shape, b.centre, b.angle)) body_pts.push_back(q);
    auto covered = [&](const Vec& x) {
        for (const auto& q : body_pts)
            if ((q - x).squaredNorm() < 0.81 * l0 * l0) return true;
        return false;
    };

    // Fluid first (block order, then lattice order): deterministic and contiguous.
    auto in_fluid_block = [&](double x, double y) {
        for (const auto& b : c.fluid)
            if (b.contains(x, y)) return true;
        return false;
    };
    int displaced = 0;  // lattice points of the blocks that bodies cover
    for (int i = 0; i < nx; ++i)
        for (int j = 0; j < ny; ++j) {
            const double x = (i + 0.5) * l0, y = (j + 0.5) * l0;
            if (!in_fluid_block(x, y)) continue;
            if (!body_pts.empty() && covered(Vec(x, y))) {
                ++displaced;
                continue;
            }
            p.add(Vec(x, y), Kind::Fluid);
        }
    // The paper drops the bodies into the impounded water (Sec. 4.1), so the water keeps its
    // volume and its level rises. Bodies generated inside the water would instead take their
    // place from it (~8 lattice points a body, a quarter of the water for 80 bodies): the
    // displaced points are put back on top, the lowest free points (in the lab frame's
    // elevation) above the blocks' x range first, as water poured in would settle.
    if (displaced > 0 && P.flag("bodies.displace_water")) {
        double bx0 = 1e300, bx1 = -1e300;
        for (const auto& b : c.fluid) {
            bx0 = std::min(bx0, b.x0);
            bx1 = std::max(bx1, b.x1);
        }
        const double gate_x = gate ? P.real("flume.gate_x") : L;
        const double slope = P.real("physics.slope_deg") * M_PI / 180.0;
        struct Free {
            double z;
            int i, j;
        };
        std::vector<Free> free;
        for (int i = 0; i < nx; ++i)
            for (int j = 0; j < ny; ++j) {
                const double x = (i + 0.5) * l0, y = (j + 0.5) * l0;
                if (x < bx0 || x > bx1 || x >= gate_x || in_fluid_block(x, y)) continue;
                if (!body_pts.empty() && covered(Vec(x, y))) continue;
                free.push_back({y * std::cos(slope) - x * std::sin(slope), i, j});
            }
        std::sort(free.begin(), free.end(), [](const Free& a, const Free& b) {
            return a.z != b.z ? a.z < b.z : (a.i != b.i ? a.i < b.i : a.j < b.j);
        });
        if (static_cast<int>(free.size()) < displaced)
            throw CaseError(key_where(c, "bodies.displace_water") +
                            ": bodies.displace_water: the " + std::to_string(displaced) +
                            " fluid particles the bodies displace do not fit above the water "
                            "(flume.height too small?)");
        std::sort(free.begin(), free.begin() + displaced, [](const Free& a, const Free& b) {
            return a.i != b.i ? a.i < b.i : a.j < b.j;  // lattice order, as above
        });
        for (int k = 0; k < displaced; ++k)
            p.add(Vec((free[k].i + 0.5) * l0, (free[k].j + 0.5) * l0), Kind::Fluid);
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
            if (d == 1) s.wall_face[wall].push_back(id);
        }

    if (gate) {
        // A wall of `layers` columns whose upstream face is at gate_x; fluid must be upstream.
        const int g = static_cast<int>(std::lround(P.real("flume.gate_x") / l0));
        const int gw = static_cast<int>(s.walls.size()) - 1;
        for (int i = g; i < std::min(g + layers, nx); ++i)
            for (int j = 0; j < ny; ++j) {
                const double x = (i + 0.5) * l0, y = (j + 0.5) * l0;
                bool fluid_here = false;
                for (const auto& b : c.fluid) fluid_here |= b.contains(x, y);
                if (fluid_here) continue;
                const int d = i - g + 1;
                const auto id = static_cast<std::uint32_t>(p.size());
                p.add(Vec(x, y), d <= nw ? Kind::Wall : Kind::Dummy, -1, gw);
                if (d == 1) s.wall_face[gw].push_back(id);
            }
    }

    // Rigid bodies last: particle mass = density l0^2 thickness.
    const double rho_s = P.real("bodies.density");
    const double m_p = rho_s * l0 * l0 * P.real("physics.thickness");
    for (const auto& b : placed) {
        const std::uint32_t id = s.bodies.add(p, shape, b.centre, b.angle, rho_s, m_p);
        s.bodies.vc[id] = b.velocity;
    }
    if (!placed.empty()) set_body_particles(p, s.bodies);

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
    info.meter_x = end ? end_wall_face(P) : 0.0;
    info.body_count = static_cast<int>(s.bodies.count());
    return s;
}

}  // namespace surge::sim
