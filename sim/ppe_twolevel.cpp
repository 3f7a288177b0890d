#include "sim/ppe_twolevel.hpp"

#include <algorithm>
#include <cmath>

namespace surge::sim {

bool TwoLevelPreconditioner::setup(const Mat& A, const Eigen::VectorXd& diag,
                                   const std::vector<Vec>& pos, double cell) {
    const auto n = static_cast<std::int32_t>(A.rows());
    inv_diag_ = diag.cwiseInverse();

    // Aggregates: the occupied cells of a square grid of side `cell`, numbered in cell order.
    Vec lo = pos.empty() ? Vec::Zero() : pos[0];
    for (const Vec& x : pos) lo = lo.cwiseMin(x);
    std::vector<std::int64_t> key(n);
    std::int64_t nx = 1;
    for (const Vec& x : pos) nx = std::max<std::int64_t>(nx, std::int64_t((x.x() - lo.x()) / cell) + 1);
    for (std::int32_t k = 0; k < n; ++k) {
        const auto ix = std::int64_t((pos[k].x() - lo.x()) / cell);
        const auto iy = std::int64_t((pos[k].y() - lo.y()) / cell);
        key[k] = iy * nx + ix;
    }
    std::vector<std::int64_t> cells(key);
    std::sort(cells.begin(), cells.end());
    cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
    nc_ = static_cast<int>(cells.size());
    agg_.resize(n);
    for (std::int32_t k = 0; k < n; ++k)
        agg_[k] = static_cast<std::int32_t>(std::lower_bound(cells.begin(), cells.end(), key[k]) -
                                            cells.begin());
    agg_start_.assign(nc_ + 1, 0);
    for (std::int32_t k = 0; k < n; ++k) ++agg_start_[agg_[k] + 1];
    for (int I = 0; I < nc_; ++I) agg_start_[I + 1] += agg_start_[I];
    agg_rows_.resize(n);
    {
        std::vector<std::int32_t> fill(agg_start_.begin(), agg_start_.end() - 1);
        for (std::int32_t k = 0; k < n; ++k) agg_rows_[fill[agg_[k]]++] = k;
    }

    // Ac = P^T A P, lower triangle (column I holds the aggregates J >= I it couples to).
    const auto* outer = A.outerIndexPtr();
    const auto* inner = A.innerIndexPtr();
    const auto* val = A.valuePtr();
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(static_cast<std::size_t>(nc_) * 6);
    std::vector<double> acc(nc_, 0.0);
    std::vector<std::int32_t> touched;
    std::vector<char> seen(nc_, 0);
    for (int I = 0; I < nc_; ++I) {
        touched.clear();
        for (auto a = agg_start_[I]; a < agg_start_[I + 1]; ++a) {
            const std::int32_t i = agg_rows_[a];
            for (auto q = outer[i]; q < outer[i + 1]; ++q) {
                const std::int32_t J = agg_[inner[q]];
                if (J < I) continue;
                if (!seen[J]) {
                    seen[J] = 1;
                    touched.push_back(J);
                }
                acc[J] += val[q];
            }
        }
        for (auto J : touched) {
            trip.emplace_back(J, I, acc[J]);
            acc[J] = 0.0;
            seen[J] = 0;
        }
    }
    Ac_.resize(nc_, nc_);
    Ac_.setFromTriplets(trip.begin(), trip.end());
    ldlt_.compute(Ac_);
    if (ldlt_.info() != Eigen::Success) return false;
    const Eigen::VectorXd d = ldlt_.vectorD();
    if (!(d.minCoeff() > 1e-12 * d.cwiseAbs().maxCoeff())) return false;  // singular: no surface
    rc_.resize(nc_);
    return true;
}

void TwoLevelPreconditioner::apply(const Eigen::VectorXd& r, Eigen::VectorXd& z) const {
    const auto n = static_cast<std::ptrdiff_t>(r.size());
    for (int I = 0; I < nc_; ++I) {  // restrict: sum over each aggregate
        double s = 0;
        for (auto a = agg_start_[I]; a < agg_start_[I + 1]; ++a) s += r[agg_rows_[a]];
        rc_[I] = s;
    }
    ec_ = ldlt_.solve(rc_);
    z.resize(n);
    for (std::ptrdiff_t i = 0; i < n; ++i) z[i] = inv_diag_[i] * r[i] + ec_[agg_[i]];  // prolong
}

}  // namespace surge::sim
