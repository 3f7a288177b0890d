// VTK XML PolyData files (binary, appended, zlib level 1: fast enough to write every output
// frame from the step loop, a fraction of the raw size) and the ParaView .pvd collection.
#include "render/vtp_writer.hpp"

#include <vtkCallbackCommand.h>
#include <vtkCellArray.h>
#include <vtkCommand.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkFloatArray.h>
#include <vtkIntArray.h>
#include <vtkLogger.h>
#include <vtkOutputWindow.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkStringArray.h>
#include <vtkTypeInt64Array.h>
#include <vtkUnsignedCharArray.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLDataElement.h>
#include <vtkXMLDataParser.h>
#include <vtkXMLPolyDataWriter.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "sim/run.hpp"

namespace surge::render {

namespace {

void add_field(vtkFieldData* fd, const char* name, double value) {
    auto a = vtkSmartPointer<vtkDoubleArray>::New();
    a->SetName(name);
    a->InsertNextValue(value);
    fd->AddArray(a);
}

void add_field(vtkFieldData* fd, const char* name, const sim::Vec& value) {
    auto a = vtkSmartPointer<vtkDoubleArray>::New();
    a->SetName(name);
    a->SetNumberOfComponents(sim::kDim);
    a->InsertNextTuple(value.data());
    fd->AddArray(a);
}

vtkDataArray* need_array(vtkFieldData* fd, const char* name, const std::string& path) {
    vtkDataArray* a = fd ? fd->GetArray(name) : nullptr;
    if (!a || a->GetNumberOfTuples() < 1) {
        throw std::runtime_error(path + ": no '" + name + "' array (not written by surge?)");
    }
    return a;
}

double field(vtkFieldData* fd, const char* name, const std::string& path) {
    return need_array(fd, name, path)->GetComponent(0, 0);
}

vtkSmartPointer<vtkPolyData> read_poly(const std::string& path) {
    if (!std::filesystem::exists(path)) throw std::runtime_error("no such file: " + path);
    auto reader = vtkSmartPointer<vtkXMLPolyDataReader>::New();
    if (!reader->CanReadFile(path.c_str())) {
        throw std::runtime_error("not a VTK XML PolyData file: " + path);
    }
    reader->SetFileName(path.c_str());
    // The reader's own errors (a truncated file: "Cannot read points array ...") are taken
    // instead of printed, and become the message; its error code stays 0 for some of them.
    std::string vtk_error;
    auto on_error = vtkSmartPointer<vtkCallbackCommand>::New();
    on_error->SetClientData(&vtk_error);
    on_error->SetCallback([](vtkObject*, unsigned long, void* client, void* call) {
        auto& text = *static_cast<std::string*>(client);
        if (text.empty() && call) text = static_cast<const char*>(call);
    });
    reader->AddObserver(vtkCommand::ErrorEvent, on_error);
    {
        // The reader's helpers (its XML parser, the pipeline) have no observer and print
        // their errors through VTK's log: a damaged file is reported once, by the message
        // below, not by a screen of VTK's log lines.
        const auto verbosity = vtkLogger::GetCurrentVerbosityCutoff();
        vtkOutputWindow* window = vtkOutputWindow::GetInstance();
        const int mode = window->GetDisplayMode();
        vtkLogger::SetStderrVerbosity(vtkLogger::VERBOSITY_OFF);
        window->SetDisplayModeToNever();
        std::string thrown;  // a count in a damaged header VTK allocates by (bad_alloc, ...)
        try {
            reader->Update();
        } catch (const std::exception& e) {
            thrown = e.what();
        }
        window->SetDisplayMode(mode);
        vtkLogger::SetStderrVerbosity(verbosity);
        if (!thrown.empty())
            throw std::runtime_error(path + ": unreadable (truncated or damaged?): " + thrown);
    }
    if (!vtk_error.empty()) {
        // VTK's text: "ERROR: In .../vtkXML...cxx, line N\nvtkXMLPolyDataReader (0x...): what"
        const auto at = vtk_error.find("): ");
        std::string what = at == std::string::npos ? vtk_error : vtk_error.substr(at + 3);
        while (!what.empty() && (what.back() == '\n' || what.back() == ' ')) what.pop_back();
        throw std::runtime_error(path + ": unreadable (truncated or damaged?): " + what);
    }
    if (reader->GetErrorCode() != 0 || !reader->GetOutput()) {
        throw std::runtime_error("cannot read " + path);
    }
    vtkSmartPointer<vtkPolyData> poly = reader->GetOutput();
    return poly;
}

}  // namespace

void write_vtp_frame(const std::string& path, const sim::Frame& f, const sim::SceneInfo& scene) {
    const vtkIdType n = static_cast<vtkIdType>(f.x.size());
    if (f.v.size() != f.x.size() || f.p.size() != f.x.size() || f.kind.size() != f.x.size() ||
        f.body.size() != f.x.size()) {
        throw std::runtime_error("frame arrays differ in length; cannot write " + path);
    }
    auto points = vtkSmartPointer<vtkPoints>::New();
    points->SetDataTypeToDouble();  // exact round trip of the solver's positions
    points->SetNumberOfPoints(n);
    auto kind = vtkSmartPointer<vtkUnsignedCharArray>::New();
    kind->SetName("kind");
    kind->SetNumberOfTuples(n);
    auto body = vtkSmartPointer<vtkIntArray>::New();
    body->SetName("body");
    body->SetNumberOfTuples(n);
    auto velocity = vtkSmartPointer<vtkDoubleArray>::New();
    velocity->SetName("velocity");
    velocity->SetNumberOfComponents(3);
    velocity->SetNumberOfTuples(n);
    auto pressure = vtkSmartPointer<vtkFloatArray>::New();
    pressure->SetName("pressure");
    pressure->SetNumberOfTuples(n);
    // ParaView draws a polydata's points only through vertex cells.
    auto verts = vtkSmartPointer<vtkCellArray>::New();
    verts->AllocateExact(n, n);
    for (vtkIdType i = 0; i < n; ++i) {
        double x[3] = {0.0, 0.0, 0.0};
        double v[3] = {0.0, 0.0, 0.0};
        for (int d = 0; d < sim::kDim && d < 3; ++d) {
            x[d] = f.x[i][d];
            v[d] = f.v[i][d];
        }
        points->SetPoint(i, x);
        velocity->SetTypedTuple(i, v);
        kind->SetValue(i, static_cast<unsigned char>(f.kind[i]));
        body->SetValue(i, f.body[i]);
        pressure->SetValue(i, f.p[i]);
        verts->InsertNextCell(1, &i);
    }
    auto poly = vtkSmartPointer<vtkPolyData>::New();
    poly->SetPoints(points);
    poly->SetVerts(verts);
    vtkPointData* pd = poly->GetPointData();
    pd->AddArray(kind);
    pd->AddArray(body);
    pd->AddArray(velocity);
    pd->AddArray(pressure);

    vtkFieldData* fd = poly->GetFieldData();
    add_field(fd, "TimeValue", f.time);  // the name ParaView reads as the dataset's time
    auto step = vtkSmartPointer<vtkTypeInt64Array>::New();
    step->SetName("step");
    step->InsertNextValue(f.step);
    fd->AddArray(step);
    add_field(fd, "index", f.index);
    add_field(fd, "load", f.load);
    add_field(fd, "load_avg", f.load_avg);
    add_field(fd, "impact_time", f.impact_time);
    auto name = vtkSmartPointer<vtkStringArray>::New();
    name->SetName("case_name");
    name->InsertNextValue(scene.case_name);
    fd->AddArray(name);
    add_field(fd, "l0", scene.l0);
    add_field(fd, "slope_rad", scene.slope_rad);
    add_field(fd, "meter_x", scene.meter_x);
    add_field(fd, "domain_min", scene.domain_min);
    add_field(fd, "domain_max", scene.domain_max);
    add_field(fd, "body_count", scene.body_count);

    auto writer = vtkSmartPointer<vtkXMLPolyDataWriter>::New();
    writer->SetFileName(path.c_str());
    writer->SetInputData(poly);
    writer->SetDataModeToAppended();
    writer->EncodeAppendedDataOff();  // raw binary, not base64
    writer->SetHeaderTypeToUInt64();  // no 4 GiB limit on an array
    writer->SetCompressorTypeToZLib();
    writer->SetCompressionLevel(1);
    if (writer->Write() != 1 || writer->GetErrorCode() != 0) {
        throw std::runtime_error("cannot write " + path);
    }
}

std::vector<PvdDataSet> read_pvd_collection(const std::string& path) {
    if (!std::filesystem::exists(path)) throw std::runtime_error("no such file: " + path);
    auto parser = vtkSmartPointer<vtkXMLDataParser>::New();
    parser->SetFileName(path.c_str());
    int parsed = 0;
    {
        // The parser prints its complaint about a damaged file through VTK's log: the message
        // below says it once instead.
        const auto verbosity = vtkLogger::GetCurrentVerbosityCutoff();
        vtkOutputWindow* window = vtkOutputWindow::GetInstance();
        const int mode = window->GetDisplayMode();
        vtkLogger::SetStderrVerbosity(vtkLogger::VERBOSITY_OFF);
        window->SetDisplayModeToNever();
        parsed = parser->Parse();
        window->SetDisplayMode(mode);
        vtkLogger::SetStderrVerbosity(verbosity);
    }
    vtkXMLDataElement* root = parsed ? parser->GetRootElement() : nullptr;
    vtkXMLDataElement* collection =
        root && std::string(root->GetName()) == "VTKFile"
            ? root->FindNestedElementWithName("Collection")
            : nullptr;
    if (!collection)
        throw std::runtime_error(path +
                                 ": truncated or not a ParaView collection (expected a "
                                 "well-formed <VTKFile> with a <Collection>)");
    std::vector<PvdDataSet> out;
    for (int k = 0; k < collection->GetNumberOfNestedElements(); ++k) {
        vtkXMLDataElement* e = collection->GetNestedElement(k);
        if (std::string(e->GetName()) != "DataSet") continue;
        const char* file = e->GetAttribute("file");
        if (!file) throw std::runtime_error(path + ": a DataSet without a file attribute");
        const char* timestep = e->GetAttribute("timestep");
        out.push_back({timestep ? timestep : "", file});
    }
    return out;
}

sim::Frame read_vtp_frame(const std::string& path) {
    vtkSmartPointer<vtkPolyData> poly = read_poly(path);
    vtkPointData* pd = poly->GetPointData();
    vtkFieldData* fd = poly->GetFieldData();
    sim::Frame f;
    f.time = field(fd, "TimeValue", path);
    f.step = static_cast<std::int64_t>(need_array(fd, "step", path)->GetTuple1(0));
    f.index = static_cast<int>(field(fd, "index", path));
    f.load = field(fd, "load", path);
    f.load_avg = field(fd, "load_avg", path);
    f.impact_time = field(fd, "impact_time", path);

    const vtkIdType n = poly->GetNumberOfPoints();
    vtkDataArray* kind = need_array(pd, "kind", path);
    vtkDataArray* body = need_array(pd, "body", path);
    vtkDataArray* velocity = need_array(pd, "velocity", path);
    vtkDataArray* pressure = need_array(pd, "pressure", path);
    if (kind->GetNumberOfTuples() != n || body->GetNumberOfTuples() != n ||
        velocity->GetNumberOfTuples() != n || pressure->GetNumberOfTuples() != n) {
        throw std::runtime_error(path + ": point arrays differ in length");
    }
    f.x.resize(n);
    f.v.resize(n);
    f.p.resize(n);
    f.kind.resize(n);
    f.body.resize(n);
    for (vtkIdType i = 0; i < n; ++i) {
        double x[3], v[3];
        poly->GetPoint(i, x);
        velocity->GetTuple(i, v);
        for (int d = 0; d < sim::kDim; ++d) {
            f.x[i][d] = x[d];
            f.v[i][d] = v[d];
        }
        const double p = pressure->GetTuple1(i), k = kind->GetTuple1(i);
        // A damaged file, not a frame: the simulator writes no non-finite value (it stops on
        // one) and only the four kinds.
        if (!std::isfinite(x[0]) || !std::isfinite(x[1]) || !std::isfinite(v[0]) ||
            !std::isfinite(v[1]) || !std::isfinite(p))
            throw std::runtime_error(path + ": point " + std::to_string(i) +
                                     ": a position, velocity or pressure that is not a finite "
                                     "number (expected the finite values a run writes)");
        if (!(k == 0 || k == 1 || k == 2 || k == 3))
            throw std::runtime_error(path + ": point " + std::to_string(i) + ": kind " +
                                     (std::ostringstream() << k).str() +
                                     " (expected 0 fluid, 1 wall, 2 dummy or 3 rigid)");
        f.p[i] = static_cast<float>(p);
        f.kind[i] = static_cast<sim::Kind>(static_cast<int>(k));
        f.body[i] = static_cast<std::int32_t>(body->GetTuple1(i));
    }
    return f;
}

sim::SceneInfo read_vtp_scene(const std::string& path) {
    vtkSmartPointer<vtkPolyData> poly = read_poly(path);
    vtkFieldData* fd = poly->GetFieldData();
    sim::SceneInfo s;
    auto* name = vtkStringArray::SafeDownCast(fd->GetAbstractArray("case_name"));
    if (name && name->GetNumberOfValues() > 0) s.case_name = name->GetValue(0);
    s.l0 = field(fd, "l0", path);
    s.slope_rad = field(fd, "slope_rad", path);
    s.meter_x = field(fd, "meter_x", path);
    vtkDataArray* lo = need_array(fd, "domain_min", path);
    vtkDataArray* hi = need_array(fd, "domain_max", path);
    for (int d = 0; d < sim::kDim; ++d) {
        s.domain_min[d] = lo->GetComponent(0, d);
        s.domain_max[d] = hi->GetComponent(0, d);
    }
    s.body_count = static_cast<int>(field(fd, "body_count", path));
    return s;
}

struct VtpSink::Impl {
    std::filesystem::path out_dir;
    sim::SceneInfo scene;
    std::vector<std::pair<double, std::string>> files;  // (time, path relative to out_dir)
    std::string error;
    double total_ms = 0.0;
    bool pvd_written = false;
};

VtpSink::VtpSink(std::string out_dir) : impl_(std::make_unique<Impl>()) {
    impl_->out_dir = std::move(out_dir);
}

VtpSink::~VtpSink() = default;

void VtpSink::begin(const sim::SceneInfo& info) {
    impl_->scene = info;
    std::error_code ec;
    std::filesystem::create_directories(impl_->out_dir / "particles", ec);
    if (ec) impl_->error = "cannot create " + (impl_->out_dir / "particles").string();
}

void VtpSink::consume(std::shared_ptr<const sim::Frame> frame) {
    Impl& m = *impl_;
    if (!m.error.empty() || !frame) return;  // the first error is what finish() reports
    const auto t0 = std::chrono::steady_clock::now();
    char name[40];
    std::snprintf(name, sizeof name, "particles_%05d.vtp", frame->index);
    const std::string rel = std::string("particles/") + name;
    try {
        write_vtp_frame((m.out_dir / rel).string(), *frame, m.scene);
        m.files.emplace_back(frame->time, rel);
    } catch (const std::exception& e) {
        m.error = e.what();
    }
    m.total_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

bool VtpSink::finish(const sim::RunRecord& /*record*/) {
    Impl& m = *impl_;
    // ParaView's collection format, written whole (a temporary file renamed) so that a reader
    // never sees it cut short.
    std::ostringstream out;
    out << "<?xml version=\"1.0\"?>\n"
        << "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
        << "  <Collection>\n";
    for (const auto& [time, rel] : m.files) {
        char t[32];
        std::snprintf(t, sizeof t, "%.9g", time);
        out << "    <DataSet timestep=\"" << t << "\" group=\"\" part=\"0\" file=\"" << rel
            << "\"/>\n";
    }
    out << "  </Collection>\n</VTKFile>\n";
    try {
        sim::write_file_atomic((m.out_dir / "particles.pvd").string(), out.str());
        m.pvd_written = true;
    } catch (const std::exception& e) {
        if (m.error.empty()) m.error = e.what();
    }
    return m.error.empty();
}

std::string VtpSink::error() const { return impl_->error; }

std::vector<std::string> VtpSink::outputs() const {
    if (!impl_->pvd_written) return {};
    if (impl_->files.empty()) return {"particles.pvd"};
    return {"particles/", "particles.pvd"};
}

std::vector<std::pair<std::string, double>> VtpSink::timings() const {
    const Impl& m = *impl_;
    return {{"vtp", m.files.empty() ? 0.0 : m.total_ms / m.files.size()}};
}

}  // namespace surge::render
