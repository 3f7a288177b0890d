#pragma once
// MPS weight function and the lattice constants that go with it (Koshizuka & Oka 1996):
//   w(r) = re / r - 1   for 0 < r < re,   0 otherwise
//   n0     = sum_j w(|r_j - r_i|)               on the initial lattice (bulk particle)
//   lambda = sum_j |r_ij|^2 w_ij / sum_j w_ij    (makes the Laplacian model exact for
//            quadratic fields on the lattice)
// Laplacian model:  <lap phi>_i = 2 d / (lambda n0) sum_j (phi_j - phi_i) w_ij
// Gradient model:   <grad phi>_i = d / n0 sum_j (phi_j - phi_i) r_ij / |r_ij|^2 w_ij
// with d the dimension. Lengths here are in metres (re = factor * l0).
#include <cmath>

#include "sim/vec.hpp"

namespace surge::sim {

inline double weight(double r, double re) { return (r < re && r > 0.0) ? re / r - 1.0 : 0.0; }

struct LatticeConstants {
    double n0 = 0;       // PND of a bulk particle
    double lambda = 0;   // Laplacian coefficient [m^2]
    int neighbours = 0;  // lattice neighbours within re
};

// Constants of a bulk particle on the square (cubic) lattice of spacing l0 for radius re.
LatticeConstants lattice_constants(double l0, double re);

}  // namespace surge::sim
