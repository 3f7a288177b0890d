#include "sim/summary.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "sim/rigid_body.hpp"
#include "sim/run.hpp"

namespace surge::sim {

std::string fmt(double v) {
    std::ostringstream os;
    os << std::setprecision(9) << v;
    return os.str();
}

std::vector<std::string> write_records(const std::string& out, const RunRecord& rec,
                                       const std::vector<PointProbe>& probes,
                                       const std::vector<std::vector<double>>& probe_values) {
    std::vector<std::string> written;
    std::ostringstream csv;
    csv << "t_s,load_N,load_avg_N\n";
    for (std::size_t i = 0; i < rec.t.size(); ++i)
        csv << fmt(rec.t[i]) << "," << fmt(rec.load[i]) << "," << fmt(rec.load_avg[i]) << "\n";
    write_file_atomic(out + "/load.csv", csv.str());
    written.push_back("load.csv");
    if (probes.empty()) return written;
    std::ostringstream pc;
    pc << "t_s";
    for (const auto& p : probes)
        pc << "," << p.spec.name
           << (p.spec.kind == "front"     ? "_m"
               : p.spec.kind == "body_vx" ? "_m_s"
                                          : "_Pa");
    pc << "\n";
    for (std::size_t i = 0; i < rec.t.size(); ++i) {
        pc << fmt(rec.t[i]);
        for (const auto& v : probe_values) pc << "," << fmt(v[i]);
        pc << "\n";
    }
    write_file_atomic(out + "/probes.csv", pc.str());
    written.push_back("probes.csv");
    return written;
}

void add_stages(Json& j, const Solver& solver, const StageTimer& out_timer,
                const std::vector<FrameSink*>& sinks, int frames_sent) {
    // Built apart and put in last: j is an ordered_json, whose members live in a vector, so a
    // reference to one of them dies with the next member added (sink_ms_per_frame below).
    Json stages = Json::object();
    Json sink_ms = Json::object();
    std::vector<std::string> ran, skipped;
    for (int k = 0; k < static_cast<int>(Stage::kCount); ++k) {
        const auto s = static_cast<Stage>(k);
        const double sec = solver.timer().seconds(s) + out_timer.seconds(s);
        const long calls = solver.timer().calls(s) + out_timer.calls(s);
        stages[std::string(kStageNames[k])] = sec;
        (calls > 0 ? ran : skipped).push_back(std::string(kStageNames[k]));
    }
    if (!solver.uses_viscosity()) skipped.push_back("viscosity");
    // The sinks' stages (render, encode, ...: on the render thread, beside the step loop) as
    // totals over the frames they had, and per frame.
    bool rendered = false, vtp = false;
    for (auto* s : sinks) {
        rendered = rendered || s->name() == "render";
        vtp = vtp || s->name() == "vtp";
        for (const auto& [name, ms] : s->timings()) {
            sink_ms[s->name()][name] = ms;
            const std::string stage = name == "queue_wait" ? "render_queue_wait" : name;
            stages[stage] = ms * frames_sent / 1000.0;
            ran.push_back(stage);
        }
    }
    if (!rendered) skipped.push_back("render");  // no GL context, no image or video
    if (!vtp) skipped.push_back("vtp");
    j["stages_s"] = stages;
    if (!sink_ms.empty()) j["sink_ms_per_frame"] = sink_ms;
    j["stages_run"] = ran;
    j["stages_skipped"] = skipped;
}

Json solver_summary(const SolverStats& st, const Params& P, double simulated_time) {
    return {{"ppe_iterations_mean", st.steps ? double(st.ppe_iterations) / st.steps : 0.0},
            {"ppe_iterations_max", st.ppe_iterations_max},
            {"ppe_not_converged", st.ppe_not_converged},
            {"pnd_term_lowered_steps", st.pnd_term_lowered},
            {"pnd_weight_min", st.pnd_term_lowered ? st.pnd_weight_min : 0.0},
            {"ppe_unknowns_last", st.unknowns_last},
            {"ppe_nonzeros_last", st.nonzeros_last},
            {"ppe_coarse_unknowns_last", st.coarse_last},
            {"ppe_coarse_analyses", st.coarse_analyses},
            {"ppe_coarse_factorisations", st.coarse_factorisations},
            {"ppe_residual_last", st.residual_last},
            {"preconditioner", P.str("ppe.preconditioner")},
            {"neighbour_rebuilds", st.neighbour_rebuilds},
            {"active_particles_last", st.active_last},
            {"surface_particles_last", st.surface_last},
            {"collisions", st.collisions},
            {"wall_penetrations", st.wall_penetrations},
            {"body_wall_penetrations", st.body_wall_penetrations},
            {"dt_min_s", st.steps ? st.dt_min : 0.0},
            {"dt_max_s", st.dt_max},
            {"dt_mean_s", st.steps ? simulated_time / st.steps : 0.0},
            {"max_speed_m_s", st.max_speed_run},  // the run's, checked after each step
            {"max_speed_time_s", st.max_speed_time},
            {"speed_last_m_s", st.max_speed}};  // the last step's fastest particle
}

Json dem_summary(const Solver& solver, const Scene& scene, const Params& P) {
    Json b;
    b["bodies"] = scene.bodies.count();
    b["shape"] = P.str("bodies.shape");
    b["body_body"] = P.flag("dem.body_body");
    b["body_floor"] = P.flag("dem.body_floor");
    if (const DemSubstepper* d = solver.dem()) {
        const auto steps = solver.stats().steps;
        b["substep_mode"] = d->options().mode;
        b["substeps_total"] = d->stats().substeps_total;
        b["substeps_per_step_mean"] = steps ? double(d->stats().substeps_total) / steps : 0.0;
        b["substeps_last"] = d->stats().substeps_last;
        b["contacts_last"] = d->stats().contacts_last;
        b["max_overlap_over_l0"] = d->stats().max_overlap_ratio;
        b["body_overlap_max_over_diameter"] = d->stats().body_overlap_max;
    }
    return b;
}

Json load_summary(const Params& P, const LoadFigures& lf, std::size_t samples,
                  bool includes_body_contact, const StillWaterLoad& still) {
    auto opt = [](double v) { return std::isfinite(v) ? Json(v) : Json(); };
    return {{"wall", P.str("load.wall")},
            {"includes_body_contact", includes_body_contact},
            {"samples", samples},
            {"sampling", P.str("load.sampling")},
            {"sample_interval_s", P.real("probes.interval")},
            {"average_window", P.integer("load.average_window")},
            {"impact_threshold_N", P.real("load.impact_threshold")},
            {"impact_time_s", lf.impact_time},
            {"peak_load_N", lf.peak_load},
            {"peak_time_after_impact_s", lf.peak_time_after_impact},
            {"final_load_N", lf.final_load},
            {"still_water_N", opt(still.fluid)},
            {"still_water_with_bodies_N", opt(still.with_bodies)},
            {"rise_time_s", lf.rise_time}};
}

double body_shape_error_over_l0(const Scene& scene, double l0) {
    const RigidBodies& B = scene.bodies;
    double err = 0;
    for (std::size_t b = 0; b < B.count(); ++b)
        for (auto k = B.member_off[b]; k < B.member_off[b + 1]; ++k)
            err =
                std::max(err, (scene.particles.x[B.members[k]] - member_position(B, b, k)).norm());
    return err / l0;
}

Json parallel_summary(const ThreadTuner::Stats& ts) {
    Json by_team = Json::object();
    for (const auto& [team, n] : ts.steps) by_team[std::to_string(team)] = n;
    return {{"adapt_threads", ts.enabled},
            {"steps_by_team", by_team},
            {"trials", ts.trials},
            {"switches", ts.switches},
            {"final_team", ts.final_team}};
}

Json surge_summary(double impact_time, const SurgeMeasures& s, double rise_time) {
    return {{"at_time_s", impact_time},       {"front_x_m", s.front_x},
            {"front_window_m", 0.3},          {"front_body_share", s.front_body_share},
            {"front_depth_m", s.front_depth}, {"bodies_on_bed_share", s.bodies_on_bed_share},
            {"rise_time_s", rise_time}};
}

Json paper_summary(const Params& P) {
    const std::string notes = P.str("case.paper_notes");
    if (!(P.real("render.reference_peak_N") > 0 || P.real("render.reference_final_N") > 0 ||
          !notes.empty()))
        return Json();
    auto opt = [](double v) { return v > 0 ? Json(v) : Json(); };
    Json j = {{"peak_load_N", opt(P.real("render.reference_peak_N"))},
              {"peak_time_after_impact_s", opt(P.real("render.reference_peak_time_s"))},
              {"final_load_N", opt(P.real("render.reference_final_N"))}};
    if (!notes.empty()) j["notes"] = notes;
    return j;
}

Json deposit_summary(const DepositInfo& d) {
    return {{"reused_checkpoint", d.reused},
            {"settled", d.settled},
            {"settle_time_s", d.settle_time},
            {"settle_wall_time_s", d.wall_time},
            {"settle_wall_time_saved_s", d.reused ? d.saved_wall_time : 0.0},
            {"ke_per_body_J", d.ke_per_body},
            {"key", d.key},
            {"file", d.file}};
}

Json stability_summary(const Params& P, const StabilityRecord& r) {
    Json stab;
    stab["on_instability"] = P.str("stability.on_instability");
    stab["max_retries"] = static_cast<std::size_t>(P.integer("stability.max_retries"));
    stab["outcome"] = std::string(r.completed ? "completed" : "stopped") +
                      (r.retries.empty() ? "" : "_after_retries");
    stab["dt_scale"] = r.dt_scale;
    Json list = Json::array();
    for (const RetryRecord& t : r.retries)
        list.push_back({{"time_s", t.time},
                        {"step", t.step},
                        {"quantity", t.quantity},
                        {"restart_time_s", t.restart_time},
                        {"steps_discarded", t.steps_discarded},
                        {"dt_scale", t.dt_scale},
                        {"message", t.message}});
    stab["retries"] = list;
    if (!r.completed && !r.has_checkpoint) {  // the settling failed: no state
        stab["quantity"] = r.failed_quantity;
        stab["checkpoint"] = Json();
    } else if (!r.completed) {
        stab["quantity"] = r.failed_quantity;
        stab["checkpoint"] = {
            {"file", r.checkpoint_written ? Json("checkpoint/last.csv") : Json()},
            {"bodies_file", r.has_bodies ? Json("checkpoint/last_bodies.csv") : Json()},
            {"time_s", r.checkpoint_time},
            {"step", r.checkpoint_step}};
    }
    stab["events"] = r.events;
    // Rigidity at the end: 0 up to round-off.
    stab["body_shape_error_max_over_l0"] = r.body_shape_error_over_l0;
    return stab;
}

}  // namespace surge::sim
