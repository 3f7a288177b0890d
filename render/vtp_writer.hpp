#pragma once
// ParaView output: one VTK XML PolyData file per frame (particles/particles_%05d.vtp) and a
// particles.pvd collection giving each file its time. The files carry everything a renderer
// needs (frame fields and the scene description as field data), so `surge render RUN_DIR` can
// re-render a run from them with the same look, without simulating again.
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "sim/frame.hpp"

namespace surge::render {

class VtpSink : public sim::FrameSink {
public:
    // Files go to <out_dir>/particles/ and <out_dir>/particles.pvd.
    explicit VtpSink(std::string out_dir);
    ~VtpSink() override;

    std::string name() const override { return "vtp"; }
    void begin(const sim::SceneInfo& info) override;
    // Writes the frame's file on the calling thread.
    void consume(std::shared_ptr<const sim::Frame> frame) override;
    // Writes particles.pvd; false if it or any frame file could not be written.
    bool finish(const sim::RunRecord& record) override;
    std::string error() const override;
    std::vector<std::string> outputs() const override;  // particles/, particles.pvd
    std::vector<std::pair<std::string, double>> timings() const override;  // "vtp" ms/frame

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Writes one frame (points in the flume frame, z = 0; point data kind uint8, body int32,
// velocity 3-vector, pressure; field data: frame fields and scene). Throws std::runtime_error.
void write_vtp_frame(const std::string& path, const sim::Frame& frame, const sim::SceneInfo& scene);

// Reads a file written by write_vtp_frame back into a Frame. Throws std::runtime_error.
sim::Frame read_vtp_frame(const std::string& path);

// The DataSet entries of a ParaView collection (.pvd, as VtpSink writes it), in file order:
// each one's timestep attribute (as written, "" when absent) and file attribute. Parsed with
// VTK's XML parser; a file that is not well-formed (cut short) or not a collection throws
// std::runtime_error naming it.
struct PvdDataSet {
    std::string timestep;
    std::string file;
};
std::vector<PvdDataSet> read_pvd_collection(const std::string& path);
// The scene description stored in the same file. Throws std::runtime_error.
sim::SceneInfo read_vtp_scene(const std::string& path);

}  // namespace surge::render
