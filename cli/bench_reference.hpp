#pragma once
// Error measures of a finished run against an analytic or published reference, for
// `surge bench`. Only cases with an oracle independent of the code have measures:
//   hydrostatic  p_bottom_rel: mean probe pressure over the second half vs rho g cos(th) (H - y)
//                wall_load_rel: mean wall load over the second half vs 0.5 rho g cos(th) H^2 w
//                (H: top of the first fluid block, y: the probe 'bottom', w: load.width)
//   dam_break    front_Z_rms: RMS of Z(T) - Z_ref(T) over the Martin & Moyce (1952) points
//                the run reached, T = t sqrt(2 g / a), Z = front / a, a = the block's x1
//   water_slope  final_load_rel: summary final_load_N vs 0.5 rho g cos(th) h^2 w, h = the
//                triangle's depth_downstream (still water against the end wall)
//   restitution  restitution_rel: the rebound speed ratio of the two bodies' probes vs the
//                input dem.restitution (eq. 25's damping gives that e for a head-on contact)
// Relative errors are signed, (ours - reference) / reference; the Pareto plot uses |error|.
#include <filesystem>
#include <string>
#include <vector>

#include "sim/case_file.hpp"

namespace surge::cli {

struct ErrorMeasure {
    std::string name;
    double value;      // NaN when it could not be computed (see note)
    std::string note;  // why it is NaN, or what it was computed from
};

// The reference case whose measures apply to c ("hydrostatic", "dam_break", "water_slope",
// "restitution"; "" for none): by the case's name or folder, else by the nearest case of its
// extends chain that has one; *folder (when given) receives that case's folder, which holds its
// reference/ data.
std::string reference_case(const sim::Case& c, std::filesystem::path* folder = nullptr);

// Empty for a case without a reference. Reads load.csv, probes.csv and summary.json from
// run_dir; a missing file or column gives a NaN measure with a note, never an exception.
std::vector<ErrorMeasure> reference_errors(const sim::Case& c, const std::string& run_dir);

}  // namespace surge::cli
