#include "sim/ppe_twolevel.hpp"

#include <algorithm>
#include <cmath>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace surge::sim {

namespace {
// The number of cell (ix, iy) of an nx x ny box: along the longer side of the box, cell by cell
// across the shorter (setup says why).
std::int64_t cell_number(std::int64_t ix, std::int64_t iy, std::int64_t nx, std::int64_t ny,
                         bool along_x) {
    return along_x ? ix * ny + iy : iy * nx + ix;
}
}  // namespace

// Reuse: the last factorised Ac stays; each row goes to the aggregate of the cell it lies in
// now (in that Ac's frame), or to none (index nc_, whose correction is 0) when that cell held
// no row then. False when more than 1 row in 20 has none: Ac is then formed anew.
bool TwoLevelPreconditioner::map_to_last(const std::vector<Vec>& pos, double cell) {
    if (!reusable_ || cell != fcell_) return false;
    const auto n = static_cast<std::int32_t>(pos.size());
    agg_.resize(n);
    std::int32_t none = 0;
    for (std::int32_t k = 0; k < n; ++k) {
        const auto ix = static_cast<std::int64_t>(std::floor(pos[k].x() / cell)) - fcx0_;
        const auto iy = static_cast<std::int64_t>(std::floor(pos[k].y() / cell)) - fcy0_;
        std::int32_t a = nc_;
        if (ix >= 0 && ix < fnx_ && iy >= 0 && iy < fny_) {
            const std::int32_t c = cell_id_[cell_number(ix, iy, fnx_, fny_, falong_x_)];
            if (c >= 0) a = c;
        }
        agg_[k] = a;
        none += a == nc_;
    }
    if (20 * static_cast<std::int64_t>(none) > n) return false;
    group_rows(n);
    ++reuses_;
    return true;
}

// agg_start_ / agg_rows_: the rows of each aggregate, those of none (nc_) last.
void TwoLevelPreconditioner::group_rows(std::int32_t n) {
    agg_start_.assign(nc_ + 2, 0);
    for (std::int32_t k = 0; k < n; ++k) ++agg_start_[agg_[k] + 1];
    for (int I = 0; I <= nc_; ++I) agg_start_[I + 1] += agg_start_[I];
    agg_rows_.resize(n);
    fill_.assign(agg_start_.begin(), agg_start_.end() - 1);
    for (std::int32_t k = 0; k < n; ++k) agg_rows_[fill_[agg_[k]]++] = k;
}

bool TwoLevelPreconditioner::setup(const Mat& A, const std::vector<Vec>& pos, double cell,
                                   int threads, bool reuse) {
    if (reuse && map_to_last(pos, cell)) return true;
    reusable_ = false;
    const auto n = static_cast<std::int32_t>(A.rows());
    key_.resize(n);

    // Aggregates: the occupied cells of a square grid of side `cell` fixed in space (so that
    // the coarse pattern, and with it the LDL^T's symbolic analysis, stays the same from step
    // to step while particles stay in their cells).
    Vec lo = pos.empty() ? Vec::Zero() : pos[0], hi = lo;
    for (const Vec& x : pos) {
        lo = lo.cwiseMin(x);
        hi = hi.cwiseMax(x);
    }
    const auto cx0 = static_cast<std::int64_t>(std::floor(lo.x() / cell));
    const auto cy0 = static_cast<std::int64_t>(std::floor(lo.y() / cell));
    const std::int64_t nx = static_cast<std::int64_t>(std::floor(hi.x() / cell)) - cx0 + 1;
    const std::int64_t ny = static_cast<std::int64_t>(std::floor(hi.y() / cell)) - cy0 + 1;
    // Numbered along the longer side of the box, cell by cell across the shorter: cells that
    // touch get numbers at most ~2 columns of cells apart, so Ac is a band that its LDL^T
    // factorises in the natural order with little fill (no ordering to compute; a flume's
    // water is a long thin band, a few cells deep).
    const bool along_x = nx >= ny;
    agg_.resize(n);
    bool dense = false;
    for (std::int32_t k = 0; k < n; ++k) {
        const auto ix = static_cast<std::int64_t>(std::floor(pos[k].x() / cell)) - cx0;
        const auto iy = static_cast<std::int64_t>(std::floor(pos[k].y() / cell)) - cy0;
        key_[k] = cell_number(ix, iy, nx, ny, along_x);
    }
    if (nx * ny <= 4 * static_cast<std::int64_t>(n) + 4096) {  // dense cell table
        cell_id_.assign(static_cast<std::size_t>(nx * ny), -1);
        for (std::int32_t k = 0; k < n; ++k) cell_id_[key_[k]] = 0;
        nc_ = 0;
        for (auto& c : cell_id_)
            if (c == 0) c = nc_++;
        for (std::int32_t k = 0; k < n; ++k) agg_[k] = cell_id_[key_[k]];
        dense = true;
    } else {  // sparse: a flume seen by a few particles far apart
        std::vector<std::int64_t> cells(key_.begin(), key_.begin() + n);
        std::sort(cells.begin(), cells.end());
        cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
        nc_ = static_cast<int>(cells.size());
        for (std::int32_t k = 0; k < n; ++k)
            agg_[k] = static_cast<std::int32_t>(
                std::lower_bound(cells.begin(), cells.end(), key_[k]) - cells.begin());
    }
    group_rows(n);

    // Ac = P^T A P, lower triangle (column I holds the aggregates J >= I it couples to, sorted).
    // Each column is summed on its own (its thread's scratch) into a fixed slot of a buffer,
    // then the slots are packed into Ac_; a column with more entries than its slot (a very
    // small aggregate cell) makes the product run again column by column into a growing list.
    const auto* outer = A.outerIndexPtr();
    const auto* inner = A.innerIndexPtr();
    const auto* val = A.valuePtr();
    const int team = std::max(threads, 1);
    scratch_.resize(team);
    col_count_.assign(nc_ + 1, 0);
    col_j_.resize(static_cast<std::size_t>(nc_) * kSlot);
    col_v_.resize(static_cast<std::size_t>(nc_) * kSlot);
    bool overflow = false;
    // Sums column I into (J, value) pairs via the thread's scratch; returns the count.
    auto column = [&](Scratch& sc, int I, auto&& emit) {
        sc.touched.clear();
        for (auto a = agg_start_[I]; a < agg_start_[I + 1]; ++a) {
            const std::int32_t i = agg_rows_[a];
            for (auto q = outer[i]; q < outer[i + 1]; ++q) {
                const std::int32_t J = agg_[inner[q]];
                if (J < I) continue;
                if (!sc.seen[J]) {
                    sc.seen[J] = 1;
                    sc.touched.push_back(J);
                }
                sc.acc[J] += val[q];
            }
        }
        std::sort(sc.touched.begin(), sc.touched.end());
        for (auto J : sc.touched) {
            emit(J, sc.acc[J]);
            sc.acc[J] = 0.0;
            sc.seen[J] = 0;
        }
        return static_cast<int>(sc.touched.size());
    };
#pragma omp parallel num_threads(team) if (team > 1) reduction(|| : overflow)
    {
        int t = 0;
#ifdef _OPENMP
        t = omp_get_thread_num();
#endif
        Scratch& sc = scratch_[t];
        sc.acc.assign(nc_, 0.0);
        sc.seen.assign(nc_, 0);
#pragma omp for schedule(static)
        for (int I = 0; I < nc_; ++I) {
            const std::size_t base = static_cast<std::size_t>(I) * kSlot;
            int c = 0;
            const int m = column(sc, I, [&](std::int32_t J, double v) {
                if (c < kSlot) {
                    col_j_[base + c] = J;
                    col_v_[base + c] = v;
                }
                ++c;
            });
            col_count_[I + 1] = m;
            if (m > kSlot) overflow = true;
        }
    }
    Ac_.resize(nc_, nc_);
    if (!overflow) {
        for (int I = 0; I < nc_; ++I) col_count_[I + 1] += col_count_[I];
        Ac_.resizeNonZeros(col_count_[nc_]);
        auto* ao = Ac_.outerIndexPtr();
        auto* ai = Ac_.innerIndexPtr();
        auto* av = Ac_.valuePtr();
        std::copy(col_count_.begin(), col_count_.end(), ao);
#pragma omp parallel for schedule(static) num_threads(team) if (team > 1)
        for (int I = 0; I < nc_; ++I) {
            const std::size_t base = static_cast<std::size_t>(I) * kSlot;
            const int m = ao[I + 1] - ao[I];
            std::copy_n(col_j_.begin() + static_cast<std::ptrdiff_t>(base), m, ai + ao[I]);
            std::copy_n(col_v_.begin() + static_cast<std::ptrdiff_t>(base), m, av + ao[I]);
        }
    } else {
        Scratch& sc = scratch_[0];
        Ac_.reserve(static_cast<Eigen::Index>(nc_) * 16);
        for (int I = 0; I < nc_; ++I) {
            Ac_.startVec(I);
            column(sc, I, [&](std::int32_t J, double v) { Ac_.insertBack(J, I) = v; });
        }
        Ac_.finalize();
    }
    // The symbolic analysis is redone only when the coarse pattern changed.
    const auto* co = Ac_.outerIndexPtr();
    const auto* ci = Ac_.innerIndexPtr();
    const bool same = analysed_ && pattern_outer_.size() == static_cast<std::size_t>(nc_ + 1) &&
                      std::equal(co, co + nc_ + 1, pattern_outer_.begin()) &&
                      pattern_inner_.size() == static_cast<std::size_t>(co[nc_]) &&
                      std::equal(ci, ci + co[nc_], pattern_inner_.begin());
    if (!same) {
        ldlt_.analyzePattern(Ac_);
        pattern_outer_.assign(co, co + nc_ + 1);
        pattern_inner_.assign(ci, ci + co[nc_]);
        analysed_ = true;
        ++analyses_;
    }
    ldlt_.factorize(Ac_);
    if (ldlt_.info() != Eigen::Success) {
        analysed_ = false;
        return false;
    }
    const Eigen::VectorXd d = ldlt_.vectorD();
    if (!(d.minCoeff() > 1e-12 * d.cwiseAbs().maxCoeff())) return false;  // singular: no surface
    rc_.resize(nc_);
    ec_.setZero(nc_ + 1);
    reusable_ = dense;  // the sparse cell list keeps no table to map rows with
    fcx0_ = cx0;
    fcy0_ = cy0;
    fnx_ = nx;
    fny_ = ny;
    falong_x_ = along_x;
    fcell_ = cell;
    return true;
}

void TwoLevelPreconditioner::coarse_correction(const Eigen::VectorXd& r) const {
#pragma omp for schedule(static)
    for (int I = 0; I < nc_; ++I) {  // restrict: sum over each aggregate
        double s = 0;
        for (auto a = agg_start_[I]; a < agg_start_[I + 1]; ++a) s += r[agg_rows_[a]];
        rc_[I] = s;
    }
#pragma omp single
    ec_.head(nc_) = ldlt_.solve(rc_);
}

}  // namespace surge::sim
