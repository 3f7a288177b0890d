#pragma once
// Which thread handles which rows, the same in every stage of a step.
//
// On this project's 2-core machines a cache line that one core wrote and the other then reads
// or writes crosses between the cores, at ~100 times the cost of a hit. The per-row arrays a
// step writes are large (a pair list of ~20 bytes per neighbour candidate, the PPE matrix of 12
// bytes per non-zero), so when the rows of a stage go to the threads in another way than the
// rows of the stage before (a dynamic schedule, or each loop its own static cut), about half of
// those lines cross every step: the PND loop took as long with two threads as with one
// (dam break, 2026-12-24: each thread busy 0.29 s in the PND for 793 steps, as long as one
// thread alone for all of them, and half that on a second pass over the same rows). So the
// rows are cut once and every stage keeps the cut: a thread reads the rows it wrote itself.
//
// The list is cut into segments, segment s = positions [cut[s], cut[s+1]), owned by thread
// s % team of the team the cut was made for (with fewer threads in the region, by that modulo
// the threads present). Which thread computes a row changes no result: every loop that uses a
// split computes each row from data it does not write, and sums nothing across rows in
// floating point.
#include <algorithm>
#include <cstddef>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace surge::sim {

struct ThreadSplit {
    int team = 1;
    std::vector<std::ptrdiff_t> cut{0, 0};  // segment s = [cut[s], cut[s+1])

    std::size_t segments() const { return cut.size() - 1; }
    std::ptrdiff_t size() const { return cut.back(); }

    // One segment per thread, n positions in equal shares.
    static ThreadSplit even(std::ptrdiff_t n, int team) { return parts({n}, team); }
    // The list as consecutive parts of the given lengths (e.g. the mobile particles, then the
    // walls), each cut into `team` equal shares: thread t owns share t of every part.
    static ThreadSplit parts(const std::vector<std::ptrdiff_t>& lengths, int team) {
        ThreadSplit s;
        s.team = std::max(team, 1);
        s.cut.assign(1, 0);
        std::ptrdiff_t base = 0;
        for (const std::ptrdiff_t len : lengths) {
            for (int t = 1; t <= s.team; ++t) s.cut.push_back(base + len * t / s.team);
            base += len;
        }
        return s;
    }

    // The same with each part cut at equal shares of the weight(k) of its positions (a row's
    // expected cost), instead of equal counts.
    template <class W>
    static ThreadSplit parts(const std::vector<std::ptrdiff_t>& lengths, int team, W&& weight) {
        if (team <= 1) return parts(lengths, 1);  // nothing to weigh
        ThreadSplit s;
        s.team = team;
        s.cut.assign(1, 0);
        std::ptrdiff_t base = 0;
        for (const std::ptrdiff_t len : lengths) {
            double total = 0;
            for (std::ptrdiff_t k = base; k < base + len; ++k) total += weight(k);
            double sum = 0;
            std::ptrdiff_t k = base;
            for (int t = 1; t < s.team; ++t) {
                const double target = total * t / s.team;
                while (k < base + len && sum + 0.5 * weight(k) < target) sum += weight(k++);
                s.cut.push_back(k);
            }
            base += len;
            s.cut.push_back(base);
        }
        return s;
    }

    // The thread of a region of nt threads that owns segment s.
    int owner(std::size_t s, int nt) const {
        return static_cast<int>(s % static_cast<std::size_t>(team)) % std::max(nt, 1);
    }
    // f(lo, hi) for the segments thread t (of nt) owns, in order.
    template <class F>
    void for_each_range(int t, int nt, F&& f) const {
        for (std::size_t s = 0; s < segments(); ++s)
            if (owner(s, nt) == t) f(cut[s], cut[s + 1]);
    }
    // f(k) for the positions k thread t (of nt) owns, segment by segment, in order.
    template <class F>
    void for_each(int t, int nt, F&& f) const {
        for_each_range(t, nt, [&f](std::ptrdiff_t lo, std::ptrdiff_t hi) {
            for (std::ptrdiff_t k = lo; k < hi; ++k) f(k);
        });
    }
};

// The calling thread's number and its team's size (0 and 1 outside a parallel region).
inline int thread_id() {
#ifdef _OPENMP
    return omp_get_thread_num();
#else
    return 0;
#endif
}
inline int team_size() {
#ifdef _OPENMP
    return omp_get_num_threads();
#else
    return 1;
#endif
}

// f(k) for every position of the split, each by the thread that owns it, in one parallel
// region of split.team threads (serial for one).
template <class F>
void for_owned(const ThreadSplit& split, F&& f) {
#pragma omp parallel num_threads(split.team) if (split.team > 1)
    split.for_each(thread_id(), team_size(), f);
}

}  // namespace surge::sim
