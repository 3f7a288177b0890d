#pragma once
// Small deterministic scenes built in code for the image tests and the benchmark: a sloping bed
// of wall + dummy particles ending at a force-meter wall, a water wedge and a few plus-shaped
// pumice bodies (Fig. 10 of the paper). No solver involved, so the pictures only change when
// the renderer does.
#include <cmath>
#include <numbers>

#include "sim/frame.hpp"

namespace surge::render::test {

struct TestScene {
    sim::SceneInfo info;
    sim::Frame frame;
};

inline void add(sim::Frame& f, double x, double y, sim::Kind k, std::int32_t body = -1,
                double vx = 0.0, double vy = 0.0, float p = 0.0f) {
    sim::Vec pos, vel;
    pos << x, y;
    vel << vx, vy;
    f.x.push_back(pos);
    f.v.push_back(vel);
    f.p.push_back(p);
    f.kind.push_back(k);
    f.body.push_back(body);
}

// Bed from x0 to meter_x, a meter wall at meter_x, water of the given depth on [water_x0,
// water_x1] and `bodies` pumice crosses riding in it. Velocities and pressures vary smoothly so
// the velocity / pressure colourings have something to show.
inline TestScene flume_scene(double l0, double x0, double meter_x, double water_x0, double water_x1,
                             int water_rows, int bodies) {
    TestScene s;
    s.info.case_name = "test";
    s.info.l0 = l0;
    s.info.slope_rad = 8.0 * std::numbers::pi / 180.0;
    s.info.meter_x = meter_x;
    sim::Frame& f = s.frame;
    f.step = 1200;
    f.index = 12;
    f.time = 1.25;
    f.impact_time = 1.237;
    f.load = 3.5;
    f.load_avg = 3.1;
    const int nx = static_cast<int>(std::lround((meter_x - x0) / l0));
    for (int i = 0; i < nx; ++i) {
        const double x = x0 + (i + 0.5) * l0;
        add(f, x, -0.5 * l0, sim::Kind::Wall);
        add(f, x, -1.5 * l0, sim::Kind::Dummy);
        add(f, x, -2.5 * l0, sim::Kind::Dummy);
    }
    const int wall_rows = water_rows + 8;
    for (int j = 0; j < wall_rows + 3; ++j) {
        const double y = (j - 2.5) * l0;
        add(f, meter_x + 0.5 * l0, y, sim::Kind::Wall);
        add(f, meter_x + 1.5 * l0, y, sim::Kind::Dummy);
        add(f, meter_x + 2.5 * l0, y, sim::Kind::Dummy);
    }
    const int wx = static_cast<int>(std::lround((water_x1 - water_x0) / l0));
    for (int i = 0; i < wx; ++i) {
        // A wedge: thin at the front (right), full depth upstream.
        const double frac = 1.0 - static_cast<double>(i) / wx;
        const int rows = std::max(1, static_cast<int>(std::lround(water_rows * std::sqrt(frac))));
        for (int j = 0; j < rows; ++j) {
            const double x = water_x0 + (i + 0.5) * l0;
            const double y = (j + 0.5) * l0;
            add(f, x, y, sim::Kind::Fluid, -1, 1.5 + 0.5 * frac, 0.02 * j,
                static_cast<float>(1000.0 * 9.81 * (rows - j) * l0));
        }
    }
    // Plus-shaped bodies of 5 particles, floating in the upstream water.
    for (int b = 0; b < bodies; ++b) {
        const double cx = water_x0 + (4.0 + 6.0 * b) * l0;
        const double cy = (water_rows + 1.5 + (b % 2)) * l0;
        const double dx[5] = {0, 1, -1, 0, 0};
        const double dy[5] = {0, 0, 0, 1, -1};
        for (int k = 0; k < 5; ++k) {
            add(f, cx + dx[k] * l0, cy + dy[k] * l0, sim::Kind::Rigid, b, 1.8, 0.0, 200.0f);
        }
    }
    s.info.body_count = bodies;
    s.info.domain_min << x0, -3.0 * l0;
    s.info.domain_max << meter_x + 3.0 * l0, (wall_rows + 0.5) * l0;
    return s;
}

// A few hundred particles in the highspeed window of a 0.4 m view (l0 = 7 mm as in the paper).
inline TestScene small_scene() { return flume_scene(0.007, 0.55, 1.0, 0.62, 0.92, 6, 4); }

// Roughly n particles filling most of the highspeed window, for the benchmark: the particle
// size shrinks as n grows (a 0.45 m x 0.16 m water body).
inline TestScene bench_scene(int n) {
    const double length = 0.45;
    const double l0 = std::sqrt(length * 0.16 / n);
    const int cols = static_cast<int>(length / l0);
    const int rows = std::max(1, static_cast<int>(1.2 * n / cols));
    return flume_scene(l0, 1.0 - length - 0.05, 1.0, 1.0 - length, 1.0 - 0.01, rows,
                       std::min(20, cols / 8));
}

// Roughly n particles at the paper's size (l0 = 7 mm, water 10 cm deep) on a flume as long as
// it takes: the highspeed window then shows only the last 0.4 m of it, as in a real run.
inline TestScene paper_flume_scene(int n) {
    const double l0 = 0.007;
    const int rows = 14;
    const double length = 1.5 * n / rows * l0;  // the wedge holds about 2/3 of a full block
    return flume_scene(l0, 1.0 - length - 0.05, 1.0, 1.0 - length, 1.0 - 0.01, rows,
                       std::min(80, n / 200));
}

}  // namespace surge::render::test
