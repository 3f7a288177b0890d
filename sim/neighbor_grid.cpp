#include "sim/neighbor_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace surge::sim {

void CellGrid::build(const std::vector<Vec>& x, const std::vector<std::uint32_t>& ids,
                     double cell) {
    cell_ = cell;
    sorted_.clear();
    if (ids.empty()) return;
    Vec lo = Vec::Constant(std::numeric_limits<double>::max());
    Vec hi = Vec::Constant(std::numeric_limits<double>::lowest());
    for (auto i : ids) {
        lo = lo.cwiseMin(x[i]);
        hi = hi.cwiseMax(x[i]);
    }
    origin_ = lo;
    std::size_t cells = 1;
    for (int a = 0; a < kDim; ++a) {
        dims_[a] = std::max(1, static_cast<int>(std::floor((hi[a] - lo[a]) / cell_)) + 1);
        cells *= static_cast<std::size_t>(dims_[a]);
    }
    start_.assign(cells + 1, 0);
    cell_of_.resize(ids.size());
    for (std::size_t k = 0; k < ids.size(); ++k) {
        const Vec& p = x[ids[k]];
        std::uint32_t c = 0, stride = 1;
        for (int a = 0; a < kDim; ++a) {
            c += static_cast<std::uint32_t>(cell_coord(p[a], a)) * stride;
            stride *= static_cast<std::uint32_t>(dims_[a]);
        }
        cell_of_[k] = c;
        ++start_[c + 1];
    }
    for (std::size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
    sorted_.resize(ids.size());
    std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
    // Stable: particles of one cell keep the order of `ids`, so the result is deterministic.
    for (std::size_t k = 0; k < ids.size(); ++k) sorted_[fill[cell_of_[k]]++] = ids[k];
}

void NeighborList::build(const std::vector<Vec>& x, const std::vector<std::uint32_t>& ids,
                         const std::vector<std::uint32_t>& owners, double radius,
                         const ThreadSplit& split) {
    // Cells of half the radius: the 5 x 5 cells searched cover 30 % less area than 3 x 3 cells
    // of the full radius, so fewer candidates are tested.
    grid_.build(x, ids, 0.5 * radius);
    const std::size_t n = x.size();
    const double r2 = radius * radius;
    const auto m = static_cast<std::ptrdiff_t>(owners.size());
    if (split.size() != m)
        throw std::logic_error("NeighborList::build: the thread split covers " +
                               std::to_string(split.size()) + " positions, not the " +
                               std::to_string(m) + " owners");
    // One distance pass: each particle writes its neighbours into a fixed-size slot of a scratch
    // buffer; the slots are then packed into the CSR list. A particle with more neighbours than
    // its slot (a crushed cluster) makes this build fall back to counting first, and the slot
    // grows to the largest count plus a margin for the next builds. It starts at 48, above the
    // lattice's 36 within 3.6 l0 (re 3.1 l0 plus the 0.5 l0 skin).
    constexpr std::uint32_t kSlotStart = 48, kSlotMargin = 8;
    const std::uint32_t slot = std::max(slot_, kSlotStart);
    const std::size_t stride = slot + 1;  // + a last entry that takes the writes past the slot
    count_.assign(n, 0);
    scratch_.resize(static_cast<std::size_t>(m) * stride);
    std::uint32_t most = 0;
#pragma omp parallel num_threads(split.team) if (split.team > 1) reduction(max : most)
    {
        // Local copies: the loop then keeps them in registers.
        std::uint32_t* const scratch = scratch_.data();
        std::uint32_t* const count = count_.data();
        const Vec* const xp = x.data();
        const std::uint32_t* const own = owners.data();
        std::uint32_t top = 0;
        split.for_each_range(thread_id(), team_size(), [&](std::ptrdiff_t lo, std::ptrdiff_t hi) {
            for (std::ptrdiff_t k = lo; k < hi; ++k) {
                const std::uint32_t i = own[k];
                std::uint32_t* const out = scratch + static_cast<std::size_t>(k) * stride;
                std::uint32_t c = 0;
                // Every candidate is written and only the neighbours advance the count: half of
                // the candidates of the 5 x 5 cells lie outside the radius, and a test per
                // candidate that branched would be mispredicted that often.
                const Vec xi = xp[i];
                grid_.for_each_candidate(xi, radius, [&](std::uint32_t j) {
                    out[std::min(c, slot)] = j;
                    c += static_cast<std::uint32_t>(j != i) &
                         static_cast<std::uint32_t>((xp[j] - xi).squaredNorm() < r2);
                });
                count[i] = c;
                top = std::max(top, c);
            }
        });
        most = std::max(most, top);
    }
    const bool overflow = most > slot;
    if (overflow) slot_ = most + kSlotMargin;
    off_.assign(n + 1, 0);
    for (std::size_t i = 0; i < n; ++i) off_[i + 1] = off_[i] + count_[i];
    idx_.resize(off_[n]);
    if (!overflow) {
        for_owned(split, [&](std::ptrdiff_t k) {
            const std::uint32_t i = owners[k];
            std::copy_n(scratch_.data() + static_cast<std::size_t>(k) * stride, count_[i],
                        idx_.data() + off_[i]);
        });
        return;
    }
    for_owned(split, [&](std::ptrdiff_t k) {
        const std::uint32_t i = owners[k];
        std::uint32_t w = off_[i];
        grid_.for_each_candidate(x[i], radius, [&](std::uint32_t j) {
            if (j != i && (x[j] - x[i]).squaredNorm() < r2) idx_[w++] = j;
        });
    });
}

void PairList::prepare(std::size_t n, const NeighborList& nl, double radius) {
    radius_ = radius;
    start_.assign(n, 0);
    count_.assign(n, 0);
    j_.resize(nl.pairs());
    w_.resize(nl.pairs());
    d_.resize(nl.pairs());
}

void PairList::build(const std::vector<Vec>& x, const NeighborList& nl,
                     const std::vector<std::uint32_t>& ids, double radius, int threads) {
    prepare(x.size(), nl, radius);
    const auto m = static_cast<std::ptrdiff_t>(ids.size());
    // Each particle writes into its own slots of the NeighborList's range: no second pass.
#pragma omp parallel for schedule(dynamic, 64) num_threads(threads)
    for (std::ptrdiff_t k = 0; k < m; ++k) add_row(x, nl, ids[k]);
}

}  // namespace surge::sim
