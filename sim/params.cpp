#include "sim/params.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <sstream>

namespace surge::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

ParamSpec real(std::string key, std::string def, std::string unit, std::string desc,
               double lo = -kInf, double hi = kInf, bool lo_exclusive = false) {
    return {std::move(key), ParamType::Real, std::move(def), std::move(unit), std::move(desc),
            lo, hi, {}, lo_exclusive};
}
ParamSpec positive(std::string key, std::string def, std::string unit, std::string desc,
                   double hi = kInf) {
    return real(std::move(key), std::move(def), std::move(unit), std::move(desc), 0.0, hi, true);
}
ParamSpec integer(std::string key, std::string def, std::string unit, std::string desc,
                  double lo, double hi) {
    return {std::move(key), ParamType::Int, std::move(def), std::move(unit), std::move(desc),
            lo, hi, {}, false};
}
ParamSpec flag(std::string key, std::string def, std::string desc) {
    return {std::move(key), ParamType::Bool, std::move(def), "", std::move(desc), -kInf, kInf,
            {}, false};
}
ParamSpec text(std::string key, std::string def, std::string desc,
               std::vector<std::string> choices = {}) {
    return {std::move(key), ParamType::String, std::move(def), "", std::move(desc), -kInf, kInf,
            std::move(choices), false};
}

std::vector<ParamSpec> make_table() {
    return {
        // ---- case
        text("case.name", "", "Case name (defaults to the case folder's name); names outputs."),
        text("case.description", "", "One line saying what the case models."),
        text("case.paper_notes", "",
             "What the paper reports for the case, in words (summary.json paper.notes; shown "
             "by surge report next to the figures)."),
        // ---- physics
        positive("physics.gravity", "9.81", "m/s^2", "Gravitational acceleration.", 1000.0),
        real("physics.slope_deg", "0.0", "deg",
             "Bed slope. The solver works in the flume frame (x along the bed), where gravity "
             "is g (sin th, -cos th).",
             -60.0, 60.0),
        positive("physics.thickness", "0.1", "m",
                 "Out-of-plane thickness of the 2D slice: particle mass = density l0^2 thickness. "
                 "Used for masses and DEM forces; pressures do not depend on it.",
                 100.0),
        real("fluid.density", "1000.0", "kg/m^3", "Fluid density (from air to mercury's twice).",
             1.0, 30000.0),
        real("fluid.viscosity", "1.0e-6", "m^2/s",
             "Kinematic viscosity. 0 switches the viscosity pass off.", 0.0, 1.0),
        positive("particles.l0", "0.007", "m", "Particle diameter and lattice spacing.", 1.0),
        // ---- flume / tank
        positive("flume.length", "1.0", "m",
                 "Length of the bed from the upstream end (x = 0) to the end wall, whose face "
                 "is put on the particle lattice: round(length / l0) l0."),
        positive("flume.height", "0.3", "m", "Height of the end walls above the bed."),
        flag("flume.upstream_wall", "true", "Wall at x = 0 (closed upstream end)."),
        flag("flume.end_wall", "true",
             "Wall at x = round(flume.length / l0) l0 (the force meter in the paper's flume). "
             "Frictionless for the bodies (floor.end_walls); for the water as mps.wall_slip "
             "says (no slip by default)."),
        integer("flume.wall_layers", "3", "layers",
                "Layers of wall particles (in the PPE). 3 covers the gradient radius (3.1 l0), so "
                "a particle on the bed sees every wall pressure within reach (with 2 a sinking "
                "body rested on two layers of water).", 1, 6),
        integer("flume.dummy_layers", "3", "layers",
                "Layers of dummy particles behind the wall layers (PND only), so wall particles "
                "have a full PND. Walls and dummies together need at least ceil(max(re_pnd, "
                "re_lap) - 0.5) layers (3 at 3.1 l0), checked; fewer than 6 in all biases the "
                "wall pressures low (3 + 0: the tank's wall load -20 %).", 0, 8),
        real("flume.gate_x", "-1.0", "m",
             "Position of a gate wall holding the fluid upstream; 0 or less means no gate."),
        real("flume.gate_open_time", "0.0", "s",
             "Time the gate is removed. 0: no gate (the fluid is released at t = 0), unless "
             "a deposit settles behind it (deposit.settle), which opens it at t = 0.", 0.0),
        // ---- MPS
        // At least 1.5 l0: nearer 1 only the four nearest neighbours (at l0) are in reach, with
        // weights re/l0 - 1 near 0 (1.01 gave NaN at the first step).
        real("mps.re_pnd", "3.1", "l0", "Influence radius of the particle number density.", 1.5,
             10.0),
        real("mps.re_lap", "3.1", "l0", "Influence radius of the Laplacian model.", 1.5, 10.0),
        real("mps.re_grad", "3.1", "l0",
                 "Influence radius of the pressure gradient. 3.1, not the customary 2.1, by a "
                 "measured study (docs/validation.md): still-water pressure scatter 1.3 % vs 3.6 % "
                 "at l0 = 5 mm and 1.2 % vs 49 % at 2.5 mm; water_slope final load 9.8 vs 9.1 N.",
             1.5, 10.0),
        real("mps.beta", "0.95", "",
             "Free-surface threshold: particles with PND < beta n0 get p = 0 (0.97 is customary "
             "with the PND source; with the mixed source 0.95 gave the steadiest tank, 1.3 % "
             "pressure scatter against 1.9 % at 0.97: docs/validation.md, cases/bench/beta.toml).",
             0.5, 1.0),
        text("mps.surface_check", "pnd",
             "Free-surface detection: 'pnd' (PND threshold only) or 'distribution' (also marks "
             "particles whose neighbours are one-sided).",
             {"pnd", "distribution"}),
        real("mps.surface_asymmetry", "0.2", "",
             "With surface_check = 'distribution': |sum w r_ij/|r_ij|| / n0 above this marks a "
             "surface particle. Below 0.1 the interior's own lattice noise marks it (at 0.05 "
             "the still tank marks 853 of its 1,780 fluid particles and goes unstable); above 1 "
             "nothing can be marked.",
             0.1, 1.0),
        text("mps.source", "mixed",
             "PPE source term: 'pnd' (Koshizuka-Oka: PND deviation) or 'mixed' (velocity "
             "divergence plus a PND term, Tanaka-Masunaga / Kondo-Koshizuka). 'pnd' measured "
             "unstable for dt below ~5e-4 s at l0 = 5 mm (docs/stability.md).",
             {"pnd", "mixed"}),
        real("mps.relaxation", "1.0", "",
             "Relaxation coefficient on the PND-deviation source term ('pnd' source).", 0.0, 2.0,
             true),
        real("mps.mixed_gamma", "0.1", "",
             "Weight of the PND term in the mixed source term.", 0.0, 1.0),
        real("mps.mixed_max_speed", "20.0", "m/s",
             "Holds the mixed source's PND term to the stiffness of this sound speed c: its "
             "weight is min(mixed_gamma, (c dt / l0)^2), so a small time step does not turn the "
             "pressure into noise (docs/stability.md); the paper cases stay below it (15.9 m/s at "
             "most). 0: mixed_gamma at every step.",
             0.0, 1.0e6),
        real("mps.compressibility", "0.0", "1/Pa",
             "Artificial compressibility added to the PPE diagonal (rho alpha / dt^2); 0 = "
             "incompressible. It softens the water: the hydrostatic tank's wall load is -2.6 % "
             "with 1e-6 and -25 % with 1e-5 (2026-12-18), hence the upper bound.",
             0.0, 1e-6),
        real("mps.collision_distance", "0.5", "l0",
             "Koshizuka's collision model acts on pairs closer than this.", 0.0, 1.0),
        real("mps.collision_restitution", "0.2", "",
             "Restitution of the particle collision model.", 0.0, 1.0),
        flag("mps.wall_no_penetration", "true",
             "Keep fluid particle centres inside the walls' faces (bed y >= 0, upstream x >= 0, "
             "end x <= the end wall's face), removing the velocity into the wall. Without it a thin film "
             "sinks into the notches of the bed's particle lattice, where the collision model "
             "locks it: 15 % of water_slope's water stayed on the bed. Bodies are held in the "
             "same way, as wholes (without the bed in the DEM they were pushed through it)."),
        text("mps.wall_slip", "no_slip",
             "Wall condition of the viscosity term: 'no_slip' (wall and dummy particles enter "
             "the Laplacian with u = 0, so the bed drags the flow), 'free_slip' (they are left "
             "out of it: no shear stress from the walls) or 'free_slip_bed' (the bed's particles "
             "left out, the end walls and the gate no slip). The paper does not say which it "
             "used for the bed; its meter wall is 'a boundary, friction not considered'.",
             {"no_slip", "free_slip", "free_slip_bed"}),
        text("mps.ppe_density", "water",
             "Density in the PPE's Laplacian: 'water' (every row as water, fluid.density; the "
             "correction then moves a body particle by rho_water / rho_body, 88 % for pumice, "
             "of what the solve assumed) or 'particle' (div(rho_w / rho grad p): each pair "
             "weighted by the mean of rho_w / rho_i and rho_w / rho_j, so the solve and the "
             "correction agree on the bodies' particles; the same as 'water' without bodies). "
             "cases/debris_surge/studies.md compares them.",
             {"water", "particle"}),
        real("mps.neighbor_skin", "0.5", "l0",
             "Extra radius of the neighbour list; it is rebuilt when a particle has moved half "
             "of it.",
             0.0, 5.0),
        // ---- pressure solve
        text("ppe.preconditioner", "twolevel",
             "Conjugate-gradient preconditioner: 'jacobi', 'ic' (incomplete Cholesky) or "
             "'twolevel' (the Jacobi diagonal plus a coarse-grid correction over square "
             "aggregates of side ppe.coarse_cell, added; sim/ppe_twolevel.hpp).",
             {"jacobi", "ic", "twolevel"}),
        real("ppe.coarse_cell", "3.0", "l0",
             "Aggregate side of the 'twolevel' preconditioner.", 1.0, 100.0),
        integer("ppe.coarse_refresh", "4", "steps",
                "Steps per coarse matrix of the 'twolevel' preconditioner: it is formed and "
                "factorised every this many steps, and between, each row takes the coarse "
                "correction of the cell it lies in (CG converges to the same tolerance; 1 "
                "forms it every step). Dam break: 4 gives 13 % less PPE time, 5 % more "
                "iterations.",
                1, 1000),
        real("ppe.tolerance", "1.0e-6", "",
             "Relative residual |r|/|b| at which CG stops. At least 1e-14: double precision "
             "cannot reach less (1e-200 made the first solve return NaN).",
             1e-14, 1e-1),
        integer("ppe.max_iterations", "2000", "", "CG iteration limit per step.", 1, 1e6),
        flag("ppe.warm_start", "true", "Start CG from the previous step's pressure."),
        // ---- time
        positive("time.end", "1.0", "s", "Simulated time at which the run ends."),
        text("time.dt_mode", "adaptive",
             "'adaptive' (Courant and viscous diffusion numbers, bounded by dt_max) or 'fixed'.",
             {"adaptive", "fixed"}),
        positive("time.dt", "1.0e-4", "s", "Time step in 'fixed' mode."),
        positive("time.dt_max", "1.0e-3", "s", "Largest time step in 'adaptive' mode."),
        positive("time.courant", "0.2", "", "Courant number u_max dt / l0 in 'adaptive' mode.",
                 5.0),
        positive("time.diffusion_number", "0.2", "",
                 "Viscous diffusion number nu dt / l0^2 in 'adaptive' mode.", 5.0),
        // ---- threads (sim/thread_tuner.hpp); the outputs are the same with any team
        flag("parallel.adapt_threads", "true",
             "With --threads N > 1 (started at the core count when N is larger), now and "
             "then run a few steps with one thread fewer (or more, up to N) and keep the team "
             "that steps faster: on a shared machine a team whose thread another program "
             "displaced waits for it at every barrier. The outputs do not depend on the team."),
        real("parallel.trial_interval", "5.0", "s",
             "Seconds of stepping before a trial of another team size; after a trial that "
             "loses the wait doubles, up to 4 times this (0: a trial after every window).",
             0.0, 3600.0),
        integer("parallel.trial_steps", "16", "",
                "Steps in a trial; their median step time is compared with the median of the "
                "team's steps just before it.",
                1, 100000),
        // ---- outputs
        positive("output.interval", "0.01", "s",
                 "Interval of output frames (renderer, particle files) and checkpoints; each "
                 "frame time ends a step; a run may have at most 50,000 of them."),
        flag("output.vtp", "false", "Write particles/*.vtp and particles.pvd for ParaView."),
        positive("probes.interval", "0.002", "s",
                 "Sampling interval of load.csv and probes.csv; each sample time ends a step; "
                 "a run may have at most 1,000,000 samples."),
        // ---- rendering (render/): frames are captured every output.interval
        flag("render.enabled", "true",
             "Images: PNG frames, MP4, contact sheet and load plot (`--no-render` switches "
             "them off for one run)."),
        text("render.camera", "auto",
             "'highspeed' (a window window_length wide on the force meter, the meter's foot 85 % "
             "across and 15 % up, like the paper's Fig. 9), 'overview' (whole flume), 'follow' "
             "(tracks the front), 'auto' "
             "(highspeed when there is an end wall and the flume is over twice window_length, "
             "else overview).",
             {"auto", "highspeed", "overview", "follow"}),
        integer("render.width", "1280", "px",
                "Frame width (even while render.video is on: H.264 needs even sides).", 16, 8192),
        integer("render.height", "720", "px", "Frame height (even while render.video is on).", 16,
                8192),
        text("render.color_by", "kind", "Particle colours: 'kind', 'velocity' or 'pressure'.",
             {"kind", "velocity", "pressure"}),
        real("render.color_min", "0.0", "m/s or Pa",
             "Bottom of the colour scale with color_by = 'velocity' or 'pressure' (both 0: "
             "automatic, 0 to the free-fall speed or hydrostatic pressure over the scene's "
             "height, rounded up to a round label).",
             -1e9, 1e9),
        real("render.color_max", "0.0", "m/s or Pa",
             "Top of the colour scale (above color_min, or both 0 for the automatic scale); one "
             "scale for every frame of the run.",
             -1e9, 1e9),
        positive("render.window_length", "0.4", "m",
                 "Width of the highspeed and follow camera windows along the flume.", 1000.0),
        real("render.fps", "30.0", "1/s", "Playback frame rate of the MP4.", 0.1, 240.0),
        flag("render.frames_png", "true", "Write frames/frame_NNNNN.png."),
        integer("render.raster_threads", "0", "",
                "Threads of Mesa's llvmpipe rasterizer (LP_NUM_THREADS, which wins when set): "
                "0 draws on the render thread, so a frame does not wake threads on the cores "
                "the simulation uses.",
                0, 64),
        flag("render.share_cores", "true",
             "While the renderer works on a frame, the simulation runs with one thread fewer "
             "when its threads would otherwise take every core (the output is the same with any "
             "thread count): a team that waits at barriers for a thread the renderer displaced "
             "loses more than the thread."),
        flag("render.video", "true", "Write <case>.mp4 (H.264)."),
        text("render.contact_sheet_times", "-0.2,-0.1,0,0.1,0.2,0.4",
             "Times relative to impact [s] of the contact-sheet pictures (comma-separated); "
             "evenly spaced frames when the run has no impact or ends before them."),
        text("render.peak_sheet_times", "-0.3,-0.2,-0.1,0,0.1,0.2",
             "Times relative to the peak load [s] of the pictures of peak_sheet.png "
             "(comma-separated, ascending; empty: no peak sheet). Only the frames that exist "
             "when the peak lies near the run's start or end; none without an impact."),
        real("render.reference_peak_N", "0.0", "N",
             "Marked on load.png: the paper's peak load (0: none).", 0.0),
        real("render.reference_peak_time_s", "0.0", "s",
             "Marked on load.png: the paper's peak time after impact (0: not given; the peak is "
             "then a dashed level across the plot).",
             0.0),
        real("render.reference_final_N", "0.0", "N",
             "Marked on load.png: the paper's final load (0: none).", 0.0),
        // ---- load on the end wall
        text("load.wall", "end",
             "Wall whose pressure the load probe sums ('end', 'upstream' or 'gate'); the case "
             "must build it.",
             {"end", "upstream", "gate"}),
        positive("load.width", "0.1", "m",
                 "Channel width: load = sum over the wall's face particles of max(p, 0) l0 width.",
                 100.0),
        flag("load.include_contact", "true",
             "Add the bodies' DEM contact push on the load wall (floor.end_walls) to the load, "
             "scaled by load.width / physics.thickness. The paper's wall has no contact model: "
             "its bodies push through the wall pressure, which the load sums."),
        integer("load.average_window", "11", "samples",
                "Centred moving-average window of the load (odd).", 1, 1001),
        text("load.sampling", "mean",
             "What one load sample is: 'mean' (the load averaged over the steps since the "
             "previous sample, as a meter integrating over probes.interval records it) or "
             "'instant' (the load at the sample time only; a one-step pressure spike then counts "
             "for a whole interval).",
             {"mean", "instant"}),
        positive("load.impact_threshold", "0.5", "N",
                 "Impact time = first sample whose averaged load exceeds this."),
        // ---- stability watch
        positive("stability.max_step_displacement", "1.0", "l0",
                 "A particle moving more than this in one step stops the run.", 100.0),
        real("stability.max_body_overlap", "0.95", "D",
             "Two bodies' member particles overlapping by more than this fraction of their "
             "contact diameter D (dem.contact_diameter) stop the run: at 1 they sit on one "
             "point, the contact's normal is lost and the bodies pass into each other (the "
             "paper's soft springs, 1 N/mm, do not stop two plus-bodies meeting at 4 m/s). 0: "
             "off. The debris cases over five deposits reach at most 0.85. Bodies that lock "
             "off-centre, members between each other's, are not seen (docs/stability.md).",
             0.0, 1.0),
        flag("stability.check_energy", "true",
             "Stop when the kinetic energy exceeds what gravity can supply (exploding run)."),
        integer("stability.ppe_not_converged_steps", "5", "steps",
                "This many consecutive steps whose pressure solve stopped at ppe.max_iterations "
                "without converging stop the run (0: only count them in summary.json).",
                0, 1e6),
        text("stability.on_instability", "stop",
             "What an instability does: 'stop' (diagnostic, outputs so far, checkpoint/last.csv "
             "with the state at the last output frame, exit code 3) or 'reduce_dt' (go back to "
             "the state one output frame before that, halve the time step and go on; at most "
             "stability.max_retries times, listed in summary.json).",
             {"stop", "reduce_dt"}),
        integer("stability.max_retries", "4", "",
                "With on_instability = 'reduce_dt': retries allowed in one run (each halves dt "
                "again), after which the run stops as with 'stop'.",
                0, 30),
        // ---- rigid bodies (paper Sec. 2.2, 4.1)
        integer("bodies.count", "0", "",
                "Bodies generated at random (seeded) in the bodies.region_* box, without "
                "overlap. 0: none (with no [[body]] block either, no rigid or DEM code runs).",
                0, 100000),
        text("bodies.shape", "plus",
             "Shape of generated bodies: 'plus' (paper Fig. 10: 5 particles, 3 l0 across), "
             "'single', 'line3', 'square2x2', 'disc' (radius bodies.radius), 'custom' "
             "(bodies.offsets).",
             {"plus", "single", "line3", "square2x2", "disc", "custom"}),
        real("bodies.radius", "0.0", "m", "Radius of 'disc' bodies.", 0.0),
        text("bodies.offsets", "",
             "'custom' shape: particle offsets in units of l0, 'x,y; x,y; ...'."),
        real("bodies.density", "1140.0", "kg/m^3",
             "Body density (paper: Sakurajima pumice, 1.14 g/cm^3; from air to mercury's "
             "twice, as fluid.density).",
             1.0, 30000.0),
        real("bodies.region_x0", "0.0", "m", "Generation box: upstream end."),
        real("bodies.region_x1", "0.0", "m", "Generation box: downstream end."),
        real("bodies.region_y0", "0.0", "m", "Generation box: bottom (above the bed)."),
        real("bodies.region_y1", "0.0", "m", "Generation box: top."),
        integer("bodies.seed", "1", "", "Seed of the random body placement.", 0, 4294967295.0),
        flag("bodies.displace_water", "true",
             "Bodies generated inside the water keep its volume: the fluid particles they "
             "displace are put back on top of it, the level rising as when the paper drops the "
             "bodies into the impounded water (Sec. 4.1); false leaves them out (less water "
             "with more bodies)."),
        real("mps.accel_cap", "10.0", "g",
             "Cap on any particle's acceleration per step, in units of g (paper: 10 G); 0 "
             "switches it off. Capped particles are counted in summary.json.",
             0.0, 1e6),
        text("mps.accel_cap_applies", "rigid",
             "Which particles the acceleration cap limits: 'rigid' (the bodies' particles) or "
             "'all'. With 'all', fluid particles hitting the bed or the wall in water_slope need "
             "more than 10 G to stop within a particle diameter: the run completes, but its "
             "impact load is a 146 N spike (docs/stability.md).",
             {"rigid", "all"}),
        // ---- DEM (paper Sec. 2.3)
        real("dem.accel_cap", "0.0", "g",
             "Cap on each body's acceleration from its DEM contact forces (body-body, bed, end "
             "walls) per sub-step, in units of g; 0 (default) leaves them uncapped. The paper caps "
             "the high accelerations 'from the MPS's oscillation and from the DEM' at 10 G; "
             "mps.accel_cap caps the MPS part. Capped at 10 G, two bodies meeting at 2 m/s stay "
             "stuck in each other (restitution 0 instead of 0.2).",
             0.0, 1e6),
        flag("dem.body_body", "true", "f_col: DEM collision and friction between bodies."),
        flag("dem.body_floor", "true", "f_fric: DEM friction between bodies and the bed."),
        flag("dem.torque", "false",
             "Contact forces also rotate the body (the paper: they do not)."),
        positive("dem.k_n", "1000.0", "N/m",
                 "Normal spring between bodies (paper: 1 N/mm; it found 1-1000 N/mm alike). 0 "
                 "would let bodies pass through each other: dem.body_body = false turns the "
                 "contact off.",
                 1e8),
        positive("dem.k_s", "1000.0", "N/m",
                 "Shear spring between bodies (paper: 1 N/mm; dem.mu = 0 for frictionless "
                 "contact).",
                 1e8),
        real("dem.mu", "0.5", "", "Friction coefficient between bodies (paper: 0.5).", 0.0),
        real("dem.restitution", "0.2", "",
             "Restitution between bodies: normal damping ratio h = sqrt(ln^2 e / (pi^2 + "
             "ln^2 e)) (paper eq. 25, e <= 0.2).",
             0.0, 1.0, true),
        real("dem.contact_diameter", "1.0", "l0",
             "Diameter of a body's particles in the DEM, in l0: two bodies touch when members "
             "are closer than this, a body touches the bed or an end wall when a member's centre "
             "is within half of it. The paper: the particle diameter (1). The water's pressure "
             "keeps particles about l0 apart, so bodies resting on each other through it are "
             "just beyond a contact of 1 l0 (cases/debris_surge/studies.md).",
             0.5, 2.0),
        real("dem.tangential_damping", "0.1", "",
             "Tangential damping ratio between bodies (paper: 0.1).", 0.0, 10.0),
        text("dem.damping_mass", "body",
             "The mass m in the dashpots' c = 2 h sqrt(m k), between bodies and against the bed "
             "and end walls: 'body' (the two bodies' reduced mass, or the body's mass against a "
             "wall: one contact then returns the restitution e) or 'particle' (one body "
             "particle's mass, as the paper's text says: several members in contact at once "
             "then damp less than 'body' does).",
             {"body", "particle"}),
        text("dem.substep_mode", "adaptive",
             "'fixed' (dem.fixed_substeps per MPS step, the paper's 100) or 'adaptive' (a "
             "fraction of the contact's critical time step pi sqrt(m/k)).",
             {"adaptive", "fixed"}),
        integer("dem.fixed_substeps", "100", "", "Sub-steps per MPS step in 'fixed' mode.", 1,
                100000),
        real("dem.critical_fraction", "0.01", "",
             "Adaptive sub-step = this fraction of pi sqrt(m_eff / k) (0.01 keeps the "
             "restitution within 1.4 %); at most 10,000 sub-steps a step. At most 0.05: the "
             "restitution case (e = 0.2) returns 0.2000 at 0.01, 0.2033 at 0.02, 0.2015 at 0.05, "
             "0.222 at 0.1 and 0.29 at 0.3.",
             1e-4, 0.05),
        flag("floor.end_walls", "true",
             "Bodies also meet the end walls (x = 0 and the end wall's face) through the floor's "
             "spring-dashpot, frictionless (the paper's meter wall is a frictionless boundary). "
             "Without it, 10 G-capped bodies were pushed through the end wall "
             "(debris_collision, t = 3.05 s)."),
        positive("floor.k", "1000.0", "N/m",
                 "Bed spring (paper: 1 N/mm; dem.body_floor = false turns the bed contact off).",
                 1e8),
        real("floor.mu", "10.0", "", "Bed friction coefficient (paper: 10.0).", 0.0),
        real("floor.restitution", "0.2", "",
             "Restitution against the bed. The paper gives the bed only its spring and friction "
             "(Sec. 4.4); its body-body value is taken.",
             0.0, 1.0, true),
        real("floor.tangential_damping", "0.1", "",
             "Tangential damping ratio against the bed (the paper's body-body value, as for "
             "floor.restitution).",
             0.0, 10.0),
        // ---- settled deposit (paper Sec. 4.1)
        flag("deposit.settle", "false",
             "Before t = 0, let the bodies fall and settle in the impounded water (gate "
             "closed), then open the gate. The settled state is cached."),
        positive("deposit.max_time", "3.0", "s",
                 "Settling stops here if the bodies are still moving (summary.json: "
                 "deposit.settled false, with the bodies' kinetic energy)."),
        positive("deposit.ke_per_body", "1.0e-6", "J",
                 "Settled when the mean kinetic energy per body falls below this."),
        text("deposit.cache_dir", "out/.deposit-cache",
             "Where settled deposits are cached, keyed by every parameter they depend on."),
        // ---- block keys: [[fluid_block]]
        text("fluid_block[].shape", "rect", "Shape of a fluid block: 'rect' or 'triangle'.",
             {"rect", "triangle"}),
        real("fluid_block[].x0", "", "m", "Upstream end of the block (flume frame)."),
        real("fluid_block[].x1", "", "m", "Downstream end of the block."),
        real("fluid_block[].y0", "0.0", "m", "Bottom of the block above the bed."),
        real("fluid_block[].y1", "", "m", "Top of a 'rect' block."),
        real("fluid_block[].depth_upstream", "0.0", "m", "Depth of a 'triangle' block at x0.", 0.0),
        real("fluid_block[].depth_downstream", "", "m", "Depth of a 'triangle' block at x1.", 0.0),
        // ---- block keys: [[body]] (explicitly placed bodies, in addition to bodies.count)
        real("body[].x", "", "m", "Centre of an explicitly placed body (flume frame)."),
        real("body[].y", "", "m", "Centre height above the bed."),
        real("body[].angle_deg", "0.0", "deg", "Orientation of the body.", -360.0, 360.0),
        real("body[].vx", "0.0", "m/s", "Initial velocity along the bed.", -100.0, 100.0),
        real("body[].vy", "0.0", "m/s", "Initial velocity normal to the bed.", -100.0, 100.0),
        // ---- block keys: [[probe]]
        text("probe[].kind", "",
             "'front' (surge-front position), 'pressure' (point pressure) or 'body_vx' (a "
             "body's centre velocity along the bed).",
             {"front", "pressure", "body_vx"}),
        text("probe[].name", "",
             "Column name in probes.csv, with the unit appended ('front' -> front_m); a front "
             "probe's name must contain 'front' (reports and the bench find it by that word)."),
        real("probe[].x", "", "m", "Pressure probe position along the bed (required)."),
        real("probe[].y", "", "m", "Pressure probe height above the bed (required)."),
        positive("probe[].radius", "0.01", "m",
                 "Pressure probe: mean over fluid particles within this radius."),
        real("probe[].body", "0", "",
             "Body of a 'body_vx' probe, a whole number: 0-based, [[body]] blocks in file order "
             "first, then the bodies.count generated ones.",
             0.0, 1e6),
        real("probe[].origin", "0.0", "m",
             "Front probe: distance is measured from this x (the upstream wall face)."),
    };
}

}  // namespace

const std::vector<ParamSpec>& parameter_table() {
    static const std::vector<ParamSpec> table = make_table();
    return table;
}

const ParamSpec* find_param(std::string_view key) {
    for (const auto& s : parameter_table())
        if (s.key == key) return &s;
    return nullptr;
}

const ParamSpec* find_scalar_param(std::string_view key) {
    const ParamSpec* s = find_param(key);
    return s && s->key.find("[]") == std::string::npos ? s : nullptr;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diag = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t up = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] != b[j - 1])});
            diag = up;
        }
    }
    return row[b.size()];
}

std::string unknown_parameter(const std::string& key) {
    // Block keys ("probe[].x") are suggested for block keys, scalar keys for scalar ones.
    const auto block = key.find("[].");
    const std::string prefix = block == std::string::npos ? "" : key.substr(0, block + 3);
    std::string nearest;
    std::size_t best = 3;  // at most two edits
    std::vector<std::string> same_name;
    const std::string name = key.substr(key.rfind('.') + 1);
    for (const auto& s : parameter_table()) {
        if ((s.key.find("[]") != std::string::npos) != !prefix.empty()) continue;
        if (!prefix.empty() && s.key.rfind(prefix, 0) != 0) continue;
        const std::size_t d = edit_distance(key, s.key);
        if (d < best) {
            best = d;
            nearest = s.key;
        }
        if (s.key.substr(s.key.rfind('.') + 1) == name) same_name.push_back(s.key);
    }
    std::string hint;
    if (nearest == key) {
        // A block's key ("fluid_block[].x0") where only a scalar parameter can go (a --set, a
        // study's grid): the block's own table in the case file sets it.
        return "'" + key + "' is a key of a [[" + key.substr(0, block) +
               "]] block, set in the case file's block; here only the scalar parameters of "
               "`surge params` can go";
    } else if (name == "extends" && block == std::string::npos) {
        // TOML puts a key that follows [section] into that table.
        hint = " ('extends' is a top-level key: put it on the case file's first lines, before "
               "any [table])";
    } else if (!nearest.empty()) {
        hint = " (did you mean '" + nearest + "'?)";
    } else if (!same_name.empty()) {
        hint = " (did you mean ";
        for (std::size_t i = 0; i < same_name.size(); ++i)
            hint += (i ? i + 1 == same_name.size() ? " or '" : ", '" : "'") + same_name[i] + "'";
        hint += "?)";
    }
    return "unknown parameter '" + key + "'" + hint + " (see `surge params`)";
}

std::string type_name(ParamType t) {
    switch (t) {
        case ParamType::Real: return "real";
        case ParamType::Int: return "integer";
        case ParamType::Bool: return "boolean";
        case ParamType::String: return "string";
    }
    return "?";
}

std::string format_value(const ParamValue& v) {
    std::ostringstream os;
    os.precision(12);
    std::visit(
        [&](const auto& x) {
            using T = std::decay_t<decltype(x)>;
            if constexpr (std::is_same_v<T, bool>)
                os << (x ? "true" : "false");
            else if constexpr (std::is_same_v<T, std::string>)
                os << '"' << x << '"';
            else
                os << x;
        },
        v);
    return os.str();
}

namespace {
std::string range_text(const ParamSpec& s) {
    std::ostringstream os;
    os.precision(12);
    const bool lo = std::isfinite(s.min), hi = std::isfinite(s.max);
    if (lo && hi)
        os << (s.min_exclusive ? "(" : "[") << s.min << ", " << s.max << "]";
    else if (lo)
        os << (s.min_exclusive ? "> " : ">= ") << s.min;
    else if (hi)
        os << "<= " << s.max;
    return os.str();
}
}  // namespace

std::string check_value(const ParamSpec& spec, const ParamValue& value) {
    const std::string expected = "expected " + type_name(spec.type);
    switch (spec.type) {
        case ParamType::Real: {
            double x;
            if (auto* d = std::get_if<double>(&value))
                x = *d;
            else if (auto* i = std::get_if<std::int64_t>(&value))
                x = static_cast<double>(*i);
            else
                return expected;
            if (!std::isfinite(x)) return "expected a finite number";
            if (x < spec.min || x > spec.max || (spec.min_exclusive && x == spec.min))
                return std::string(std::isfinite(spec.min) && std::isfinite(spec.max)
                                       ? "expected a value in "
                                       : "expected a value ") +
                       range_text(spec);
            return "";
        }
        case ParamType::Int: {
            auto* i = std::get_if<std::int64_t>(&value);
            if (!i) return expected;
            const double x = static_cast<double>(*i);
            if (x < spec.min || x > spec.max)
                return std::string(std::isfinite(spec.min) && std::isfinite(spec.max)
                                       ? "expected an integer in "
                                       : "expected an integer ") +
                       range_text(spec);
            return "";
        }
        case ParamType::Bool:
            return std::holds_alternative<bool>(value) ? "" : expected + " (true or false)";
        case ParamType::String: {
            auto* s = std::get_if<std::string>(&value);
            if (!s) return expected;
            if (spec.choices.empty()) return "";
            for (const auto& c : spec.choices)
                if (c == *s) return "";
            std::string list;
            for (const auto& c : spec.choices) list += (list.empty() ? "'" : ", '") + c + "'";
            return "expected one of " + list;
        }
    }
    return "";
}

ParamValue parse_value(const ParamSpec& spec, const std::string& text,
                       const std::string& source) {
    auto fail = [&](const std::string& what) -> ParamError {
        return ParamError(source + ": " + spec.key + " = '" + text + "': " + what);
    };
    switch (spec.type) {
        case ParamType::Real: {
            // A decimal number as TOML writes one (a sign, digits, a point, an exponent):
            // neither spaces nor a hex float (strtod's "0x1p-7") nor a trailing word.
            const char* b = text.data();
            const char* e = text.data() + text.size();
            if (b != e && *b == '+') ++b;
            if (b == e || !(std::isdigit(static_cast<unsigned char>(*b)) || *b == '-' || *b == '.'))
                throw fail("expected a real number");
            double x = 0;
            const auto [ptr, ec] = std::from_chars(b, e, x, std::chars_format::general);
            if (ec == std::errc::result_out_of_range)  // 1e-400, 1e400: beyond a double
                throw fail("expected a real number a double can hold (about 2.2e-308 to 1.8e308 "
                           "in magnitude, or 0)");
            if (ec != std::errc() || ptr != e) throw fail("expected a real number");
            return x;
        }
        case ParamType::Int: {
            const char* b = text.data();
            const char* e = text.data() + text.size();
            if (b != e && *b == '+' && b + 1 != e && *(b + 1) != '-') ++b;
            std::int64_t x = 0;
            auto [ptr, ec] = std::from_chars(b, e, x);
            if (ec != std::errc() || ptr != e) throw fail("expected an integer");
            return x;
        }
        case ParamType::Bool:
            if (text == "true" || text == "1" || text == "on") return true;
            if (text == "false" || text == "0" || text == "off") return false;
            throw fail("expected true or false (or 1/0, on/off)");
        case ParamType::String: {
            std::string s = text;
            if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);
            return s;
        }
    }
    throw fail("unknown type");
}

Params::Params() {
    for (const auto& s : parameter_table()) {
        if (s.key.find("[]") != std::string::npos) continue;  // block keys live in the blocks
        values_[s.key] = parse_value(s, s.default_value, "parameter table");
    }
}

void Params::set(const std::string& key, const ParamValue& value, const std::string& source) {
    const ParamSpec* spec = find_scalar_param(key);
    if (!spec) throw ParamError(source + ": " + unknown_parameter(key));
    // Said without the text itself: a message holding a NUL would end there when printed.
    if (const auto* s = std::get_if<std::string>(&value); s && s->find('\0') != std::string::npos)
        throw ParamError(source + ": " + key +
                         ": the text holds a NUL character (\\u0000); expected text without one");
    const std::string err = check_value(*spec, value);
    if (!err.empty())
        throw ParamError(source + ": " + key + " = " + format_value(value) + ": " + err +
                         (spec->unit.empty() ? "" : " [" + spec->unit + "]"));
    ParamValue v = value;
    if (spec->type == ParamType::Real)
        if (auto* i = std::get_if<std::int64_t>(&value)) v = static_cast<double>(*i);
    values_[key] = v;
    sources_[key] = source;
}

std::string Params::source_of(const std::string& key) const {
    const auto it = sources_.find(key);
    return it == sources_.end() ? std::string() : it->second;
}

const ParamValue& Params::get(const std::string& key, ParamType type) const {
    auto it = values_.find(key);
    const ParamSpec* spec = find_param(key);
    if (it == values_.end() || !spec || spec->type != type)
        throw std::logic_error("parameter '" + key + "' read as " + type_name(type) +
                               " but not declared so in the parameter table");
    return it->second;
}
double Params::real(const std::string& key) const {
    return std::get<double>(get(key, ParamType::Real));
}
std::int64_t Params::integer(const std::string& key) const {
    return std::get<std::int64_t>(get(key, ParamType::Int));
}
bool Params::flag(const std::string& key) const {
    return std::get<bool>(get(key, ParamType::Bool));
}
const std::string& Params::str(const std::string& key) const {
    return std::get<std::string>(get(key, ParamType::String));
}

std::string parameters_markdown() {
    std::ostringstream os;
    os << "# Case parameters\n\n"
       << "Generated by `surge params` from the parameter table in `sim/params.cpp`; a test "
          "checks that this file is current. Keys are written in a case file as `[section]` "
          "tables (`[mps]` then `re_pnd = 3.1`) or overridden with `surge run CASE --set "
          "section.key=value`. Keys with `[]` belong to array-of-table blocks (`[[fluid_block]]`, "
          "`[[probe]]`, ...). Lengths given in `l0` are multiples of the particle diameter.\n\n"
       << "| key | type | default | unit | valid | description |\n"
       << "|---|---|---|---|---|---|\n";
    for (const auto& s : parameter_table()) {
        std::string valid = range_text(s);
        if (!s.choices.empty()) {
            valid.clear();
            for (const auto& c : s.choices) valid += (valid.empty() ? "" : ", ") + c;
        }
        os << "| `" << s.key << "` | " << type_name(s.type) << " | "
           << (s.default_value.empty() ? "" : "`" + s.default_value + "`") << " | " << s.unit
           << " | " << valid << " | " << s.description << " |\n";
    }
    return os.str();
}

}  // namespace surge::sim
