#pragma once
// Uniform cell grid over the bounding box of the particles it is given (the active ones only),
// filled by a counting sort so that the particles of one cell are contiguous, and a Verlet-style
// neighbour list (CSR) built from it. Rebuilt when particles have moved far enough that a pair
// could have crossed the list radius (see Solver).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "sim/thread_split.hpp"
#include "sim/vec.hpp"

namespace surge::sim {

class CellGrid {
public:
    // Bins the particles `ids` (indices into x) into square cells of side `cell`.
    void build(const std::vector<Vec>& x, const std::vector<std::uint32_t>& ids, double cell);

    // Calls f(j) for every binned particle j in the cells touching the (2r+1)^D block around p's
    // cell, where r = ceil(radius / cell). Candidates only: the caller checks the distance.
    template <class F>
    void for_each_candidate(const Vec& p, double radius, F&& f) const;

    // True as soon as pred(j) holds for a binned particle j in the cells within `radius` of p;
    // a point farther than `radius` outside the grid's box has no candidates at all.
    template <class F>
    bool any_candidate(const Vec& p, double radius, F&& pred) const;

private:
    double cell_ = 1.0;
    Vec origin_ = Vec::Zero();
    Eigen::Matrix<int, kDim, 1> dims_ = Eigen::Matrix<int, kDim, 1>::Zero();
    std::vector<std::uint32_t> start_;   // cell -> first index into sorted_, size cells+1
    std::vector<std::uint32_t> sorted_;  // particle ids ordered by cell
    std::vector<std::uint32_t> cell_of_;  // scratch

    int cell_coord(double v, int axis) const {
        int c = static_cast<int>((v - origin_[axis]) / cell_);
        return c < 0 ? 0 : (c >= dims_[axis] ? dims_[axis] - 1 : c);
    }
    friend class NeighborList;
};

// Compressed neighbour list: neighbours of particle i (by index into the particle arrays) are
// idx[off[i] .. off[i+1]). Only particles given to build() have entries; the rest are empty.
class NeighborList {
public:
    // All pairs closer than `radius` among `ids`, using a grid of cell size radius / 2.
    void build(const std::vector<Vec>& x, const std::vector<std::uint32_t>& ids, double radius,
               int threads) {
        build(x, ids, ids, radius, threads);
    }
    // Lists for the `owners` only (a subset of `ids`), each holding the particles of `ids`
    // closer than `radius`: particles that are only ever neighbours (dummies) get no list.
    // Owner k's list is built by the thread that owns position k of `split` (of owners.size()
    // positions), so that it is in that thread's cache for the stages that read it.
    void build(const std::vector<Vec>& x, const std::vector<std::uint32_t>& ids,
               const std::vector<std::uint32_t>& owners, double radius, int threads) {
        build(x, ids, owners, radius,
              ThreadSplit::even(static_cast<std::ptrdiff_t>(owners.size()), threads));
    }
    void build(const std::vector<Vec>& x, const std::vector<std::uint32_t>& ids,
               const std::vector<std::uint32_t>& owners, double radius, const ThreadSplit& split);

    // The length of particle i's list (0 before the first build).
    std::uint32_t size(std::size_t i) const { return off_.empty() ? 0 : off_[i + 1] - off_[i]; }
    std::uint32_t begin(std::size_t i) const { return off_[i]; }
    std::uint32_t end(std::size_t i) const { return off_[i + 1]; }
    std::uint32_t operator[](std::uint32_t k) const { return idx_[k]; }
    std::size_t pairs() const { return idx_.size(); }

private:
    CellGrid grid_;
    std::vector<std::uint32_t> off_;
    std::vector<std::uint32_t> idx_;
    std::vector<std::uint32_t> count_;    // scratch
    std::vector<std::uint32_t> scratch_;  // per-particle slots of the one-pass build
    std::uint32_t slot_ = 0;  // slot size: grows to the largest count seen, + kSlotMargin
};

// The pairs of a NeighborList that are closer than `radius` at the current positions, with the
// distance and the MPS weight w(r, radius). The Solver builds it once per step at the
// predicted positions x*, where the PND, the PPE source and matrix and the pressure gradient are
// all evaluated, so that no stage recomputes distances and weights. Pairs of particle i are
// q = begin(i) .. end(i).
class PairList {
public:
    void build(const std::vector<Vec>& x, const NeighborList& nl,
               const std::vector<std::uint32_t>& ids, double radius, int threads);
    // The same in two parts, for a caller that fuses the rows into a loop of its own: size
    // the storage once, then fill the rows of particles i (any order, any thread).
    void prepare(std::size_t n, const NeighborList& nl, double radius);
    // In three passes over the row's slots, so that no branch depends on a distance (a
    // neighbour list holds ~25 % candidates beyond the radius, in no order a predictor could
    // learn) and the square roots run two or four at a time: squared distances (into w_), the
    // square roots of all of them (into d_), then the pairs within the radius packed to the
    // front. The values are the same bit for bit as one pass with a test per candidate.
    void add_row(const std::vector<Vec>& x, const NeighborList& nl, std::uint32_t i) {
        const double r2 = radius_ * radius_;
        const std::uint32_t b = nl.begin(i), e = nl.end(i);
        start_[i] = b;
        const Vec xi = x[i];
        double* const d2 = w_.data();
        double* const d = d_.data();
        for (std::uint32_t q = b; q < e; ++q) d2[q] = (x[nl[q]] - xi).squaredNorm();
        for (std::uint32_t q = b; q < e; ++q) d[q] = std::sqrt(d2[q]);
        std::uint32_t w = b;  // w <= q: each slot is read before it is overwritten
        for (std::uint32_t q = b; q < e; ++q) {
            const double dd2 = d2[q], dd = d[q];
            j_[w] = nl[q];
            d[w] = dd;
            d2[w] = radius_ / dd - 1.0;  // the weight (d2 and w_ are one array)
            w += static_cast<std::uint32_t>(dd2 < r2) & static_cast<std::uint32_t>(dd2 != 0.0);
        }
        count_[i] = w - b;
    }
    std::uint32_t begin(std::size_t i) const { return start_[i]; }
    std::uint32_t end(std::size_t i) const { return start_[i] + count_[i]; }
    std::uint32_t j(std::uint32_t q) const { return j_[q]; }
    double w(std::uint32_t q) const { return w_[q]; }  // w(r_ij, radius)
    double d(std::uint32_t q) const { return d_[q]; }  // |r_ij|
    double radius() const { return radius_; }

private:
    double radius_ = 0.0;
    std::vector<std::uint32_t> start_, count_;  // per particle; slots follow the NeighborList's
    std::vector<std::uint32_t> j_;
    std::vector<double> w_, d_;
};

template <class F>
void CellGrid::for_each_candidate(const Vec& p, double radius, F&& f) const {
    if (sorted_.empty()) return;
    const int r = static_cast<int>(std::ceil(radius / cell_ - 1e-12));
    static_assert(kDim == 2, "for_each_candidate: add the z loop for 3D");
    const int cx = cell_coord(p[0], 0), cy = cell_coord(p[1], 1);
    const int x0 = std::max(cx - r, 0), x1 = std::min(cx + r, dims_[0] - 1);
    const int y0 = std::max(cy - r, 0), y1 = std::min(cy + r, dims_[1] - 1);
    for (int y = y0; y <= y1; ++y) {
        const std::uint32_t row = static_cast<std::uint32_t>(y) * dims_[0];
        // cells x0..x1 of one row are contiguous in sorted_
        for (std::uint32_t k = start_[row + x0]; k < start_[row + x1 + 1]; ++k) f(sorted_[k]);
    }
}

template <class F>
bool CellGrid::any_candidate(const Vec& p, double radius, F&& pred) const {
    if (sorted_.empty()) return false;
    static_assert(kDim == 2, "any_candidate: add the z loop for 3D");
    // Cell range of [p - radius, p + radius], not clamped first: a far point gets an empty one.
    const auto cell_at = [&](double v, int a) {
        return static_cast<int>(std::floor((v - origin_[a]) / cell_));
    };
    const auto lo = [&](int a) { return cell_at(p[a] - radius, a); };
    const auto hi = [&](int a) { return cell_at(p[a] + radius, a); };
    const int x0 = std::max(lo(0), 0), x1 = std::min(hi(0), dims_[0] - 1);
    const int y0 = std::max(lo(1), 0), y1 = std::min(hi(1), dims_[1] - 1);
    if (x0 > x1 || y0 > y1) return false;
    for (int y = y0; y <= y1; ++y) {
        const std::uint32_t row = static_cast<std::uint32_t>(y) * dims_[0];
        for (std::uint32_t k = start_[row + x0]; k < start_[row + x1 + 1]; ++k)
            if (pred(sorted_[k])) return true;
    }
    return false;
}

}  // namespace surge::sim
