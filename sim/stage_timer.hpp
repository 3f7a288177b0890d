#pragma once
// Wall time per stage of the step, for summary.json ("time per stage") and profiling.
#include <array>
#include <chrono>
#include <string_view>

namespace surge::sim {

enum class Stage { Neighbours, Explicit, Collision, Pnd, PpeAssembleSolve, Gradient, Rigid, Dem, Probes, Output, kCount };

inline constexpr std::array<std::string_view, static_cast<int>(Stage::kCount)> kStageNames = {
    "neighbours", "explicit", "collision", "pnd", "ppe", "gradient", "rigid", "dem", "probes",
    "output"};

class StageTimer {
public:
    using Clock = std::chrono::steady_clock;
    struct Scope {
        StageTimer& t;
        Stage s;
        Clock::time_point start = Clock::now();
        ~Scope() { t.add(s, std::chrono::duration<double>(Clock::now() - start).count()); }
    };
    Scope scope(Stage s) { return Scope{*this, s}; }
    void add(Stage s, double seconds) {
        seconds_[static_cast<int>(s)] += seconds;
        ++calls_[static_cast<int>(s)];
    }
    double seconds(Stage s) const { return seconds_[static_cast<int>(s)]; }
    long calls(Stage s) const { return calls_[static_cast<int>(s)]; }

private:
    std::array<double, static_cast<int>(Stage::kCount)> seconds_{};
    std::array<long, static_cast<int>(Stage::kCount)> calls_{};
};

}  // namespace surge::sim
