#pragma once
// Rigid body shapes: the particle offsets of one body, relative to its centre of mass.
//
// Paper Sec. 2.2 / 4 (Fig. 10): a body is a cluster of particles of the fluid's diameter l0; the
// pumice body of Case B is a 5-particle plus-shaped cluster, 3 l0 = 21 mm across for l0 = 7 mm.
// All member particles have the same mass, so the centre of mass is the mean of the offsets and
// every shape returned here has mean offset 0 (to round-off).
//
// Shapes (angle 0, lattice-aligned, so a body centred on a lattice point of the fluid lattice
// -- or on a cell corner for "square2x2" -- sits on the lattice):
//   "single"     1 particle
//   "line3"      3 in a row along x, 2 l0 long between end centres
//   "plus"       centre + 4 arms at distance l0 (paper's pumice body)
//   "square2x2"  2 x 2 block
//   "disc"       all lattice points (i l0, j l0) with |p| <= radius (needs radius > 0)
// Explicitly 2D (the lattice loops); a 3D port adds the z loop and 3D shapes.
//
// check_shape() validates any offset list (including user-given ones): not empty, no two
// particles closer than 0.5 l0 (duplicates/overlaps), and connected, i.e. the graph with an
// edge between particles closer than 1.5 l0 is one component (a body made of separate pieces
// would still move as one rigid body, which is almost certainly an input error).
#include <string>
#include <vector>

#include "sim/vec.hpp"

namespace surge::sim {

// The names make_shape() accepts, for error messages and the parameter docs.
const std::vector<std::string>& shape_names();

// Offsets [m] of the named shape, centred on the centre of mass. Throws std::invalid_argument
// for an unknown name, l0 <= 0, or a "disc" without a positive radius [m].
std::vector<Vec> make_shape(const std::string& name, double l0, double radius = 0);

// "" when the shape is usable, otherwise a message saying what is wrong.
std::string check_shape(const std::vector<Vec>& offsets, double l0);

}  // namespace surge::sim
