#include "sim/deposit.hpp"

#include <charconv>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "sim/run.hpp"
#include "sim/solver.hpp"
#include "sim/thread_tuner.hpp"

namespace fs = std::filesystem;

namespace surge::sim {
namespace {

// Parameters that only matter after t = 0 (or not at all for the physics of settling).
bool downstream_only(const std::string& key) {
    static const char* prefixes[] = {"case.", "time.", "output.", "probes.", "load.",
                                     "stability.", "render.", "parallel.", "dem.body_body",
                                     "dem.body_floor", "dem.torque", "dem.substep_mode",
                                     "dem.fixed_substeps", "flume.gate_open_time",
                                     "deposit.cache_dir"};
    for (const char* p : prefixes)
        if (key.rfind(p, 0) == 0) return true;
    return false;
}

std::uint64_t fnv1a(const std::string& s) {
    std::uint64_t h = 1469598103934665603ull;
    for (unsigned char ch : s) {
        h ^= ch;
        h *= 1099511628211ull;
    }
    return h;
}

// "SRG2": the layout below, ending with a checksum of all that precedes it and of the
// deposit's key, so a damaged or foreign file is settled again instead of used.
constexpr std::uint32_t kMagic = 0x32475253;

// The file's bytes without the checksum.
std::string encode(const Scene& s, const DepositInfo& info) {
    std::string out;
    const Particles& p = s.particles;
    const RigidBodies& b = s.bodies;
    auto put = [&](const void* d, std::size_t n) { out.append(static_cast<const char*>(d), n); };
    const std::uint64_t n = p.size(), nb = b.count();
    put(&kMagic, sizeof kMagic);
    put(&n, sizeof n);
    put(&nb, sizeof nb);
    put(p.x.data(), n * sizeof(Vec));
    put(p.v.data(), n * sizeof(Vec));
    put(p.p.data(), n * sizeof(double));
    put(b.xc.data(), nb * sizeof(Vec));
    put(b.vc.data(), nb * sizeof(Vec));
    put(b.angle.data(), nb * sizeof(double));
    put(b.omega.data(), nb * sizeof(double));
    const std::uint8_t settled = info.settled;
    put(&settled, 1);
    put(&info.settle_time, sizeof(double));
    put(&info.ke_per_body, sizeof(double));
    put(&info.wall_time, sizeof(double));
    return out;
}

// Returns "" or why the file could not be written.
std::string save(const std::string& file, const Scene& s, const DepositInfo& info) {
    std::string bytes = encode(s, info);
    const std::uint64_t sum = fnv1a(bytes + info.key);
    bytes.append(reinterpret_cast<const char*>(&sum), sizeof sum);
    // Two runs settling the same deposit at once (a bench with several jobs) each write a copy
    // of their own and rename it: one whole file stays.
    try {
        write_file_atomic(file, bytes);
    } catch (const std::runtime_error& e) {
        return e.what();
    }
    return "";
}

// false: no file, or one that is not this scene's deposit whole (size, checksum, key).
bool load(const std::string& file, Scene& s, DepositInfo& info) {
    std::ifstream f(file, std::ios::binary);
    if (!f) return false;
    std::ostringstream all;
    all << f.rdbuf();
    const std::string bytes = all.str();
    const std::size_t n = s.particles.size(), nb = s.bodies.count();
    const std::size_t body = encode(s, info).size();  // this scene's layout, checksum aside
    if (bytes.size() != body + sizeof(std::uint64_t)) return false;
    std::uint64_t sum = 0;
    std::memcpy(&sum, bytes.data() + body, sizeof sum);
    if (sum != fnv1a(bytes.substr(0, body) + info.key)) return false;
    const char* at = bytes.data();
    auto get = [&](void* d, std::size_t k) {
        std::memcpy(d, at, k);
        at += k;
    };
    std::uint32_t magic = 0;
    std::uint64_t fn = 0, fnb = 0;
    get(&magic, sizeof magic);
    get(&fn, sizeof fn);
    get(&fnb, sizeof fnb);
    if (magic != kMagic || fn != n || fnb != nb) return false;
    Scene copy = s;
    get(copy.particles.x.data(), n * sizeof(Vec));
    get(copy.particles.v.data(), n * sizeof(Vec));
    get(copy.particles.p.data(), n * sizeof(double));
    get(copy.bodies.xc.data(), nb * sizeof(Vec));
    get(copy.bodies.vc.data(), nb * sizeof(Vec));
    get(copy.bodies.angle.data(), nb * sizeof(double));
    get(copy.bodies.omega.data(), nb * sizeof(double));
    std::uint8_t settled = 0;
    get(&settled, 1);
    get(&info.settle_time, sizeof(double));
    get(&info.ke_per_body, sizeof(double));
    get(&info.saved_wall_time, sizeof(double));  // the settling's cost, saved by the reuse
    info.settled = settled != 0;
    s = std::move(copy);
    return true;
}

// A parameter's value in the key: reals in their shortest exact form, so values that differ
// in the 13th digit (and settle differently) get keys of their own.
std::string key_text(const ParamValue& v) {
    if (const auto* d = std::get_if<double>(&v)) {
        char buf[32];
        const auto r = std::to_chars(buf, buf + sizeof buf, *d);
        return std::string(buf, r.ptr);
    }
    return format_value(v);
}

}  // namespace

std::string deposit_key(const Case& c, const Scene& scene) {
    std::ostringstream os;
    // The second line names the solver's arithmetic: a change that alters a settled deposit's
    // bits (the CG's block-by-block sums of 2026-12-17, the coarse PPE level in band order of
    // 2026-12-18) changes it, so an older cached deposit is not reused for a run that a fresh
    // clone would settle differently.
    os << SURGE_VERSION
       << "\nsettled with the defaults of every downstream key, bed in the DEM; CG sums by block;"
          " coarse PPE level in band order\n";
    for (const auto& [k, v] : c.params.values())
        if (!downstream_only(k)) os << k << "=" << key_text(v) << "\n";
    os.precision(17);
    for (const auto& b : c.fluid)
        os << b.shape << b.x0 << "," << b.x1 << "," << b.y0 << "," << b.y1 << ","
           << b.depth_upstream << "," << b.depth_downstream << "\n";
    for (const auto& b : c.bodies)
        os << b.x << "," << b.y << "," << b.angle << "," << b.vx << "," << b.vy << "\n";
    // The scene before settling, particle by particle: the file holds positions by index, so
    // a change in how a scene is generated (another order of its particles, a body placed
    // elsewhere by the same parameters) must not reuse a deposit settled from the old one.
    const Particles& p = scene.particles;
    const RigidBodies& b = scene.bodies;
    std::string initial;
    auto put = [&](const void* d, std::size_t n) {
        initial.append(static_cast<const char*>(d), n);
    };
    put(p.x.data(), p.size() * sizeof(Vec));
    put(p.kind.data(), p.size() * sizeof(Kind));
    put(b.xc.data(), b.count() * sizeof(Vec));
    put(b.angle.data(), b.count() * sizeof(double));
    os << "scene " << p.size() << " " << b.count() << " " << fnv1a(initial) << "\n";
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(fnv1a(os.str())));
    return buf;
}

namespace {
// The cache file of a deposit with this key.
std::string file_of(const Params& P, const std::string& key) {
    return (fs::path(P.str("deposit.cache_dir")) / ("deposit-" + key + ".bin")).string();
}
}  // namespace

std::string deposit_file(const Case& c, const Scene& scene) {
    return file_of(c.params, deposit_key(c, scene));
}

DepositCache deposit_cache_state(const Case& c, const Scene& scene) {
    DepositInfo info;
    info.key = deposit_key(c, scene);
    const std::string file = file_of(c.params, info.key);
    std::error_code ec;
    if (!fs::exists(file, ec)) return DepositCache::Missing;
    Scene copy = scene;
    return load(file, copy, info) ? DepositCache::Usable : DepositCache::Unusable;
}

DepositInfo prepare_deposit(const Case& c, Scene& scene, int threads, bool fresh,
                            const volatile std::sig_atomic_t* stop,
                            const std::function<void(DepositCache, const std::string&)>& before) {
    DepositInfo info;
    const Params& P = c.params;
    if (!P.flag("deposit.settle") || scene.bodies.count() == 0) return info;
    info.used = true;
    info.key = deposit_key(c, scene);
    const fs::path dir = P.str("deposit.cache_dir");
    info.file = file_of(P, info.key);
    if (!fresh) {
        if (load(info.file, scene, info)) {
            info.reused = true;
            if (before) before(DepositCache::Usable, info.file);
            return info;
        }
        std::error_code ec;
        info.cache_rejected = fs::exists(info.file, ec);
    }
    if (before)
        before(info.cache_rejected ? DepositCache::Unusable : DepositCache::Missing, info.file);
    const auto start = std::chrono::steady_clock::now();
    // One deposit is shared by every case with the same key, and the key leaves out the
    // downstream-only parameters; so the settling takes the table's defaults for all of them
    // (time stepping, DEM sub-steps, torque), not the case's, with both contact models on.
    // Before, whichever case settled first decided the deposit: debris_floor_friction's smaller
    // dt_max, or debris_collision's f_fric off, which also took the bed out of the DEM.
    Params settle_params = P;
    const Params defaults;
    for (const auto& [k, v] : defaults.values())
        if (downstream_only(k)) settle_params.set(k, v, "deposit settling");
    settle_params.set("dem.body_body", true, "deposit settling");
    settle_params.set("dem.body_floor", true, "deposit settling");
    Solver solver(scene, SolverConfig::from(settle_params, threads));
    solver.set_gates_enabled(false);
    const double t_max = P.real("deposit.max_time"), thr = P.real("deposit.ke_per_body");
    ThreadTuner tuner(ThreadTuner::from(P, threads));  // parallel.adapt_threads
    while (solver.time() < t_max) {
        if (stop && *stop) {
            info.interrupted = true;
            return info;
        }
        const int team = tuner.team();
        solver.set_threads(team);
        solver.step(t_max - solver.time());
        tuner.record(team, solver.stats().step_seconds_last);
        info.ke_per_body = solver.body_kinetic_energy();
        // At least 0.2 s, so bodies released at rest have started to fall before we judge them.
        if (solver.time() > 0.2 && info.ke_per_body < thr) {
            info.settled = true;
            break;
        }
    }
    info.settle_time = solver.time();
    info.wall_time =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    // Start the run from rest: the fluid keeps its settled positions and pressure.
    for (auto& v : scene.particles.v) v = Vec::Zero();
    for (auto& v : scene.bodies.vc) v = Vec::Zero();
    for (auto& w : scene.bodies.omega) w = 0;
    // The cache is an optimisation: a failed write is no error, but it is said, and
    // summary.json's deposit.file is then empty (the next run settles again).
    std::error_code ec;
    fs::create_directories(dir, ec);
    const std::string err = ec ? dir.string() + ": " + ec.message() : save(info.file, scene, info);
    if (!err.empty()) {
        std::cerr << "surge: the settled deposit is not cached (" << err
                  << "); the next run settles it again\n";
        info.file.clear();
    }
    return info;
}

}  // namespace surge::sim
