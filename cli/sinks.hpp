#pragma once
// The output sinks a case asks for (renderer, particle files), built and checked before the
// simulation starts so a bad option costs no run.
#include <memory>
#include <string>
#include <vector>

#include "sim/case_file.hpp"
#include "sim/frame.hpp"

namespace surge::cli {

struct Sinks {
    std::vector<std::unique_ptr<sim::FrameSink>> owned;
    std::vector<sim::FrameSink*> list() const {
        std::vector<sim::FrameSink*> v;
        for (const auto& s : owned) v.push_back(s.get());
        return v;
    }
};

// Throws sim::CaseError for a bad option (naming the key); `render` false drops image outputs.
Sinks make_sinks(const sim::Case& c, const sim::SceneInfo& scene, const std::string& out_dir,
                 bool render, const std::string& camera_override = "");

}  // namespace surge::cli
