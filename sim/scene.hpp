#pragma once
// Scene: the particles a case describes, built on one regular lattice of spacing l0 in the
// flume frame (x along the bed, y normal to it, the bed surface at y = 0), plus the walls they
// belong to. Lattice points sit at ((i + 1/2) l0, (j + 1/2) l0), so fluid fills [0, nx l0] x
// [0, H] with nx = round(L / l0) (the end wall's face, end_wall_face in case_file.hpp: 6.419 m
// for L = 6.42 m at l0 = 7 mm), and wall layers follow outside it.
#include <string>
#include <vector>

#include "sim/case_file.hpp"
#include "sim/frame.hpp"
#include "sim/particles.hpp"
#include "sim/rigid_body.hpp"

namespace surge::sim {

struct Wall {
    std::string name;         // "bed", "upstream", "end", "gate"
    double open_time = -1.0;  // a gate: removed at this time (< 0: never)
    bool open = false;        // removed: its particles take part in nothing
};

struct Scene {
    Particles particles;
    std::vector<Wall> walls;
    // Face layer (first wall layer, above the bed) of each wall, by wall index: what the load
    // probe sums.
    std::vector<std::vector<std::uint32_t>> wall_face;
    RigidBodies bodies;  // empty when the case has none
    SceneInfo info;
    int count(Kind k) const;
    int wall_index(const std::string& name) const;  // -1 when absent
};

Scene build_scene(const Case& c);

}  // namespace surge::sim
