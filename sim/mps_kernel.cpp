#include "sim/mps_kernel.hpp"

namespace surge::sim {

LatticeConstants lattice_constants(double l0, double re) {
    static_assert(kDim == 2, "lattice_constants: add the z loop for 3D");
    LatticeConstants c;
    const int m = static_cast<int>(std::ceil(re / l0)) + 1;
    double sum_w = 0, sum_r2w = 0;
    for (int i = -m; i <= m; ++i)
        for (int j = -m; j <= m; ++j) {
            if (i == 0 && j == 0) continue;
            const double r = l0 * std::sqrt(double(i * i + j * j));
            const double w = weight(r, re);
            if (w <= 0) continue;
            sum_w += w;
            sum_r2w += r * r * w;
            ++c.neighbours;
        }
    c.n0 = sum_w;
    c.lambda = sum_r2w / sum_w;
    return c;
}

}  // namespace surge::sim
