#pragma once
// Particle storage: one structure of arrays, kind is data (not a class per kind) so a loop over
// all particles stays one loop and the rigid kind can reuse every fluid kernel.
#include <cstdint>
#include <string>
#include <vector>

#include "sim/vec.hpp"

namespace surge::sim {

enum class Kind : std::uint8_t {
    Fluid = 0,  // moves, takes part in PND, PPE and gradient
    Wall = 1,   // fixed, in the PPE (its pressure is what the load probe sums)
    Dummy = 2,  // fixed, outside the PPE: only fills the PND near walls
    Rigid = 3,  // member of a rigid body: computed like fluid, then restored to the body shape
};

const char* kind_name(Kind k);

inline bool is_mobile(Kind k) { return k == Kind::Fluid || k == Kind::Rigid; }

struct Particles {
    std::vector<Vec> x;           // position, flume frame [m]
    std::vector<Vec> v;           // velocity [m/s]
    std::vector<double> p;        // pressure [Pa]
    std::vector<double> n;        // particle number density (dimensionless)
    std::vector<Kind> kind;
    std::vector<std::int32_t> body;  // rigid body index, -1 when not rigid
    std::vector<std::int32_t> wall;  // index into Scene::walls for wall/dummy particles, else -1

    std::size_t size() const { return x.size(); }
    void add(const Vec& pos, Kind k, std::int32_t body_id = -1, std::int32_t wall_id = -1) {
        x.push_back(pos);
        v.push_back(Vec::Zero());
        p.push_back(0.0);
        n.push_back(0.0);
        kind.push_back(k);
        body.push_back(body_id);
        wall.push_back(wall_id);
    }
};

}  // namespace surge::sim
