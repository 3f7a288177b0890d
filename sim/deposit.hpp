#pragma once
// Preparing the settled deposit (paper Sec. 4.1): impound the water behind the closed gate,
// let the generated bodies fall and settle until their mean kinetic energy is below a threshold
// (or a time limit, then reported), and keep that state. The state is cached on disk under a key
// made of every parameter it depends on, so re-runs and sweeps over downstream parameters
// (contact models, end time, outputs) reuse it; a changed parameter gives a new key.
// Settling always runs with both contact models on, so the four contact-model cases of the
// paper start from one and the same deposit.
#include <csignal>
#include <functional>
#include <string>

#include "sim/case_file.hpp"
#include "sim/scene.hpp"

namespace surge::sim {

struct DepositInfo {
    bool used = false;        // the case asked for a settled deposit
    bool reused = false;      // loaded from the cache
    bool settled = false;     // reached the kinetic-energy threshold (else hit max_time)
    double settle_time = 0;   // simulated settling time [s]
    double wall_time = 0;     // [s] spent settling (0 when reused)
    double saved_wall_time = 0;  // [s] reused: what its settling took when it was cached
    double ke_per_body = 0;   // [J] at the end of settling
    bool interrupted = false;  // *stop was set while settling: nothing cached, scene unusable
    bool cache_rejected = false;  // a cache file was there but failed its checks: settled anew
    std::string key, file;
};

// The cache key of the deposit of case c, whose scene (as built, before settling) is `scene`.
std::string deposit_key(const Case& c, const Scene& scene);

// The cache file of case c's deposit (deposit.cache_dir/deposit-<key>.bin), and what it holds:
// nothing yet, this scene's settled deposit whole, or a file that fails its size, checksum
// or key check (damaged, or written by another build), which a run settles again.
enum class DepositCache { Missing, Usable, Unusable };
std::string deposit_file(const Case& c, const Scene& scene);
DepositCache deposit_cache_state(const Case& c, const Scene& scene);

// Settles the scene's bodies in place (or loads the cached state) and returns what happened.
// A set *stop (a signal handler's flag) ends the settling between two steps. `before`, when
// given, is told what the cache held (Missing also for `fresh`) once the file has been tried
// and before any settling, so a run can say what it is about to do without reading the file
// a second time.
DepositInfo prepare_deposit(
    const Case& c, Scene& scene, int threads, bool fresh,
    const volatile std::sig_atomic_t* stop = nullptr,
    const std::function<void(DepositCache, const std::string& file)>& before = {});

}  // namespace surge::sim
