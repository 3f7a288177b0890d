// Particle rendering with vtkPointGaussianMapper: one camera-facing triangle per particle and a
// fragment shader that cuts a disc of exactly the particle radius out of it. That is the
// cheapest way to draw many discs on llvmpipe (docs/rendering.md: no multisampling; smooth edges
// come from the shader's coverage ramp, not from the framebuffer).
#include "render/particle_renderer.hpp"

#include <vtkActor.h>
#include <vtkActor2D.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkColorTransferFunction.h>
#include <vtkCoordinate.h>
#include <vtkDoubleArray.h>
#include <vtkFloatArray.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkPointData.h>
#include <vtkPointGaussianMapper.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper2D.h>
#include <vtkProperty.h>
#include <vtkProperty2D.h>
#include <vtkRenderStepsPass.h>
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkSmartPointer.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "render/offscreen_context.hpp"

namespace surge::render {

namespace {

constexpr double kGravity = 9.81;         // [m/s^2], only for the automatic colour range
constexpr double kWaterDensity = 1000.0;  // [kg/m^3], idem

// Coverage ramp one pixel wide centred on the disc edge; fwidth(r) is the size of a pixel in
// units of the radius. Everything outside the disc is discarded so it neither blends nor writes
// depth.
constexpr const char* kDiscShader =
    "//VTK::Color::Impl\n"
    "float r = length(offsetVCVSOutput.xy);\n"
    "float px = max(fwidth(r), 1e-4);\n"
    "float cover = clamp((1.0 - r) / px + 0.5, 0.0, 1.0);\n"
    "if (cover <= 0.0) { discard; }\n"
    "opacity = opacity * cover;\n";

std::uint8_t to_byte(double c) {
    return static_cast<std::uint8_t>(std::lround(std::clamp(c, 0.0, 1.0) * 255.0));
}

// Deterministic shade per body: a hash of the index, not a random generator, so the same body
// keeps its shade in every frame, run and re-render.
double body_shade(std::int32_t body) {
    std::uint32_t h = static_cast<std::uint32_t>(body) * 2654435761u;
    h ^= h >> 15;
    h *= 2246822519u;
    h ^= h >> 13;
    return (h & 0xffff) / 65535.0;  // [0, 1]
}

struct Rgba {
    std::uint8_t r, g, b, a;
};

Rgba kind_color(sim::Kind kind, std::int32_t body) {
    switch (kind) {
        case sim::Kind::Fluid: {
            const auto& c = KindColors::water;
            return {to_byte(c[0]), to_byte(c[1]), to_byte(c[2]), to_byte(c[3])};
        }
        case sim::Kind::Rigid: {
            const auto& c = KindColors::pumice;
            const double s = body_shade(body);
            // Lighter and darker stones, the darkest still well clear of the walls' grey
            // (0.30), where the bodies meet the meter.
            const double bright = 0.95 + 0.22 * s;
            const double warm = 0.06 * (s - 0.5);   // and a little redder or yellower
            return {to_byte(c[0] * bright + warm), to_byte(c[1] * bright),
                    to_byte(c[2] * bright - warm), 255};
        }
        case sim::Kind::Wall: {
            const auto& c = KindColors::wall;
            return {to_byte(c[0]), to_byte(c[1]), to_byte(c[2]), 255};
        }
        case sim::Kind::Dummy:
        default: {
            const auto& c = KindColors::dummy;
            return {to_byte(c[0]), to_byte(c[1]), to_byte(c[2]), 255};
        }
    }
}

// The domain's bounding box corners in the lab frame.
void lab_bounds(const sim::SceneInfo& scene, Eigen::Vector2d& lo, Eigen::Vector2d& hi) {
    lo.setConstant(std::numeric_limits<double>::infinity());
    hi.setConstant(-std::numeric_limits<double>::infinity());
    for (int i = 0; i < 4; ++i) {
        sim::Vec c;
        c << (i & 1 ? scene.domain_max.x() : scene.domain_min.x()),
            (i & 2 ? scene.domain_max.y() : scene.domain_min.y());
        const Eigen::Vector2d l = to_lab(c, scene.slope_rad);
        lo = lo.cwiseMin(l);
        hi = hi.cwiseMax(l);
    }
}

// A window of the given width with the bed point (bed_x, 0) of the flume at screen fractions
// (fx, fy) from the left and from the bottom.
ViewWindow window_at(const sim::SceneInfo& scene, const RenderOptions& o, double bed_x, double fx,
                     double fy) {
    ViewWindow w;
    w.half_width = 0.5 * o.window_length;
    w.half_height = w.half_width * o.height / o.width;
    sim::Vec anchor;
    anchor << bed_x, 0.0;
    const Eigen::Vector2d a = to_lab(anchor, scene.slope_rad);
    w.center_x = a.x() + (0.5 - fx) * 2.0 * w.half_width;
    w.center_y = a.y() + (0.5 - fy) * 2.0 * w.half_height;
    return w;
}

ViewWindow overview_window(const sim::SceneInfo& scene, const RenderOptions& o) {
    Eigen::Vector2d lo, hi;
    lab_bounds(scene, lo, hi);
    const double margin = 0.05 * std::max(hi.x() - lo.x(), hi.y() - lo.y());
    ViewWindow w;
    w.center_x = 0.5 * (lo.x() + hi.x());
    w.center_y = 0.5 * (lo.y() + hi.y());
    const double aspect = static_cast<double>(o.width) / o.height;
    w.half_width = 0.5 * (hi.x() - lo.x()) + margin;
    w.half_height = 0.5 * (hi.y() - lo.y()) + margin;
    w.half_width = std::max(w.half_width, w.half_height * aspect);
    w.half_height = w.half_width / aspect;
    return w;
}

// The force meter sits near the right edge, as in the high-speed photographs of Fig. 9.
constexpr double kMeterFx = 0.85;
constexpr double kMeterFy = 0.15;
// The front of a followed flow sits three quarters across.
constexpr double kFrontFx = 0.75;
constexpr double kFrontFy = 0.25;

bool overlaps(const ViewWindow& w, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
    return w.center_x + w.half_width > lo.x() && w.center_x - w.half_width < hi.x() &&
           w.center_y + w.half_height > lo.y() && w.center_y - w.half_height < hi.y();
}

// 1, 2 or 5 times a power of ten, at most max_len.
double nice_length(double max_len) {
    const double p = std::pow(10.0, std::floor(std::log10(max_len)));
    for (double m : {5.0, 2.0, 1.0}) {
        if (m * p <= max_len) return m * p;
    }
    return p;
}

std::string length_label(double metres) {
    char buf[32];
    if (metres >= 1.0) {
        std::snprintf(buf, sizeof buf, "%g m", metres);
    } else if (metres >= 0.01) {
        std::snprintf(buf, sizeof buf, "%g cm", std::round(metres * 1e4) / 1e2);
    } else {
        std::snprintf(buf, sizeof buf, "%g mm", std::round(metres * 1e5) / 1e2);
    }
    return buf;
}

}  // namespace

Eigen::Vector2d to_lab(const sim::Vec& flume, double slope_rad) {
    const double c = std::cos(slope_rad);
    const double s = std::sin(slope_rad);
    // R(-th) * x
    return {c * flume.x() + s * flume.y(), -s * flume.x() + c * flume.y()};
}

ColorTicks color_ticks(double lo, double hi, bool extend_hi) {
    ColorTicks t;
    t.lo = lo;
    t.hi = hi;
    const double range = hi - lo;
    if (!(range > 0.0) || !std::isfinite(range)) return t;
    // The smallest round step with at most six intervals over the range.
    const double raw = range / 6.0;
    const double decade = std::pow(10.0, std::floor(std::log10(raw)));
    double step = 10.0 * decade;
    for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
        if (m * decade >= raw * (1.0 - 1e-9)) {
            step = m * decade;
            break;
        }
    const double first = std::ceil(lo / step - 1e-9) * step;
    if (extend_hi) t.hi = std::max(hi, std::ceil(hi / step - 1e-9) * step);
    for (int k = 0;; ++k) {
        const double v = first + k * step;
        if (v > t.hi + 1e-9 * step) break;
        t.values.push_back(std::abs(v) < 1e-9 * step ? 0.0 : v);
    }
    // Decimals that print the step exactly (2.5e-k needs one more than 1e-k).
    const double mant = step / decade;
    const int d = -static_cast<int>(std::floor(std::log10(step) + 1e-9));
    t.decimals = std::max(0, d + (std::abs(mant - 2.5) < 1e-9 ? 1 : 0));
    return t;
}

ColorTicks color_scale(const RenderOptions& o, const sim::SceneInfo& scene) {
    if (o.color_max > o.color_min) return color_ticks(o.color_min, o.color_max, false);
    Eigen::Vector2d lo, hi;
    lab_bounds(scene, lo, hi);
    const double h = hi.y() - lo.y();
    const double top =
        o.color_by == "velocity" ? std::sqrt(2.0 * kGravity * h) : kWaterDensity * kGravity * h;
    return color_ticks(0.0, top, true);  // an automatic range ends at a round label
}

std::string default_camera(const sim::SceneInfo& scene, double window_length) {
    const double length = scene.domain_max.x() - scene.domain_min.x();
    return scene.meter_x != 0.0 && length > 2.0 * window_length ? "highspeed" : "overview";
}

std::string validate(const RenderOptions& o, const sim::SceneInfo& scene, std::string* key,
                     bool video) {
    std::string unused;
    std::string& k = key ? *key : unused;
    k.clear();
    auto size_error = [video](const char* name, int v) -> std::string {
        if (v < 16 || v > 8192) {
            return std::string("render ") + name + " " + std::to_string(v) +
                   " is outside [16, 8192] pixels";
        }
        if (video && v % 2 != 0) {
            return std::string("render ") + name + " " + std::to_string(v) +
                   " must be even for the video (H.264 with yuv420p needs even sizes; "
                   "render.video = false writes PNG frames of any size)";
        }
        return {};
    };
    k = "render.width";
    if (auto e = size_error("width", o.width); !e.empty()) return e;
    k = "render.height";
    if (auto e = size_error("height", o.height); !e.empty()) return e;
    // H.264's largest frame (level 6.2: 139,264 macroblocks of 16 x 16, e.g. 8192 x 4320);
    // a larger one is encoded but many players refuse it, and it takes gigabytes. Without a
    // video the same bound holds (a frame of 8192 x 8192 is 256 MB in hand, and the contact
    // sheets hold several).
    constexpr long kMaxPixels = 139264L * 256;
    if (static_cast<long>(o.width) * o.height > kMaxPixels) {
        return "render width x height " + std::to_string(o.width) + " x " +
               std::to_string(o.height) + " is more than " +
               (video ? "H.264 video allows (" : "the renderer takes (H.264's largest frame, ") +
               std::to_string(kMaxPixels) + " pixels, e.g. 8192 x 4320)";
    }
    k = "render.camera";
    if (o.camera != "highspeed" && o.camera != "overview" && o.camera != "follow") {
        return "unknown render camera '" + o.camera + "' (use highspeed, overview or follow)";
    }
    k = "render.color_by";
    if (o.color_by != "kind" && o.color_by != "velocity" && o.color_by != "pressure") {
        return "unknown render color_by '" + o.color_by + "' (use kind, velocity or pressure)";
    }
    k = "render.color_max";
    if (!(o.color_min == 0.0 && o.color_max == 0.0) && !(o.color_max > o.color_min)) {
        return "render colour range needs color_max > color_min (or both 0 for automatic)";
    }
    k.clear();
    if (!(scene.l0 > 0.0)) return "scene has no particle diameter l0";
    if (!(scene.domain_max.x() > scene.domain_min.x()) ||
        !(scene.domain_max.y() > scene.domain_min.y())) {
        return "scene domain is empty (domain_max must exceed domain_min)";
    }
    if (o.camera == "overview") return {};
    k = "render.window_length";
    if (!(o.window_length > 0.0) || !std::isfinite(o.window_length)) {
        return "render window_length must be a positive length in metres";
    }
    if (o.window_length < 4.0 * scene.l0) {
        return "render window_length " + std::to_string(o.window_length) +
               " m is narrower than 4 particle diameters";
    }
    if (o.camera == "highspeed") {
        k = "render.camera";
        if (scene.meter_x == 0.0) {
            return "camera 'highspeed' looks at the force meter, but the scene has none "
                   "(use camera overview or follow)";
        }
        Eigen::Vector2d lo, hi;
        lab_bounds(scene, lo, hi);
        k = "render.window_length";
        if (!overlaps(window_at(scene, o, scene.meter_x, kMeterFx, kMeterFy), lo, hi)) {
            return "camera 'highspeed' window (window_length " + std::to_string(o.window_length) +
                   " m before meter_x " + std::to_string(scene.meter_x) +
                   " m) lies outside the scene";
        }
    }
    k.clear();
    return {};
}

struct ParticleRenderer::Impl {
    OffscreenContext* context = nullptr;
    RenderOptions options;
    sim::SceneInfo scene;
    ViewWindow view;
    double front_x = -std::numeric_limits<double>::infinity();

    vtkSmartPointer<vtkRenderer> renderer;
    vtkSmartPointer<vtkPolyData> poly;
    vtkSmartPointer<vtkPoints> points;
    vtkSmartPointer<vtkUnsignedCharArray> colors;
    vtkSmartPointer<vtkPointGaussianMapper> mapper;
    vtkSmartPointer<vtkActor> actor;
    vtkSmartPointer<vtkTextActor> time_label;
    vtkSmartPointer<vtkActor2D> scale_bar;
    vtkSmartPointer<vtkTextActor> scale_label;
    vtkSmartPointer<vtkColorTransferFunction> ctf;
    vtkSmartPointer<vtkScalarBarActor> color_bar;
    std::vector<std::uint8_t> color_table;  // 256 RGB entries over [cmin, cmax]
    double cmin = 0.0;
    double cmax = 1.0;
    std::vector<std::uint32_t> order;  // draw order: walls, bodies, then water on top

    void set_camera() {
        vtkCamera* cam = renderer->GetActiveCamera();
        cam->ParallelProjectionOn();
        cam->SetFocalPoint(view.center_x, view.center_y, 0.0);
        cam->SetPosition(view.center_x, view.center_y, 1.0);
        cam->SetViewUp(0.0, 1.0, 0.0);
        cam->SetParallelScale(view.half_height);
        // All geometry is at z = 0: a fixed range avoids VTK recomputing bounds every frame.
        cam->SetClippingRange(0.5, 1.5);
    }

    double pixels_per_metre() const { return options.height / (2.0 * view.half_height); }

    // Text and marks scale with the picture height (1 at 720 px), but stay legible in
    // thumbnails.
    double text_scale() const { return std::max(options.height / 720.0, 0.45); }

    void setup_disc_size() {
        const double ppm = pixels_per_metre();
        const double r_px = 0.5 * scene.l0 * ppm;  // true radius in pixels
        if (r_px < 1.0) {
            // Sub-pixel particles (overview of a long flume): a disc cannot be drawn true to
            // size anyway, and 2-pixel GL points cost one vertex instead of a triangle each,
            // half the frame time at 100,000 particles.
            mapper->SetScaleFactor(0.0);
            actor->GetProperty()->SetPointSize(2.0f);
            return;
        }
        mapper->SetScaleFactor(0.5 * scene.l0);
        // The splat triangle just circumscribes the disc. Fragments dominate the frame time on
        // llvmpipe (a 12 % larger triangle costs ~15 %), and the half-pixel of edge ramp outside
        // the disc is cut only near the three points where the triangle touches the circle,
        // which is not visible.
        mapper->SetTriangleScale(1.0f);
    }

    void setup_scale_bar() {
        const double ppm = pixels_per_metre();
        const double view_w = 2.0 * view.half_width;
        const double len = nice_length(0.2 * view_w);
        const double s = text_scale();
        const double x0 = 24.0 * s;
        const double y0 = 24.0 * s;
        const double x1 = x0 + len * ppm;
        const double y1 = y0 + std::max(4.0 * s, 2.0);
        auto pts = vtkSmartPointer<vtkPoints>::New();
        pts->InsertNextPoint(x0, y0, 0.0);
        pts->InsertNextPoint(x1, y0, 0.0);
        pts->InsertNextPoint(x1, y1, 0.0);
        pts->InsertNextPoint(x0, y1, 0.0);
        auto quad = vtkSmartPointer<vtkCellArray>::New();
        const vtkIdType ids[4] = {0, 1, 2, 3};
        quad->InsertNextCell(4, ids);
        auto pd = vtkSmartPointer<vtkPolyData>::New();
        pd->SetPoints(pts);
        pd->SetPolys(quad);
        auto m = vtkSmartPointer<vtkPolyDataMapper2D>::New();
        m->SetInputData(pd);
        scale_bar = vtkSmartPointer<vtkActor2D>::New();
        scale_bar->SetMapper(m);
        scale_bar->GetProperty()->SetColor(0.1, 0.1, 0.1);
        renderer->AddActor2D(scale_bar);

        scale_label = vtkSmartPointer<vtkTextActor>::New();
        scale_label->SetInput(length_label(len).c_str());
        vtkTextProperty* tp = scale_label->GetTextProperty();
        // 26 px at 720 p: 12 px in a contact sheet's 0.45-scale picture (20 px gave 9).
        tp->SetFontSize(static_cast<int>(std::lround(26 * s)));
        tp->SetColor(0.1, 0.1, 0.1);
        tp->SetJustificationToCentered();
        scale_label->SetDisplayPosition(static_cast<int>(0.5 * (x0 + x1)),
                                        static_cast<int>(y1 + 4 * s));
        renderer->AddActor2D(scale_label);
    }

    void setup_color_scale() {
        const bool velocity = options.color_by == "velocity";
        const ColorTicks ticks = color_scale(options, scene);
        cmin = ticks.lo;
        cmax = ticks.hi;
        // A viridis-like sequential map: ordered in lightness, readable on a light background.
        ctf = vtkSmartPointer<vtkColorTransferFunction>::New();
        const double stops[5][3] = {{0.267, 0.005, 0.329},
                                    {0.229, 0.322, 0.546},
                                    {0.128, 0.567, 0.551},
                                    {0.369, 0.789, 0.383},
                                    {0.993, 0.906, 0.144}};
        for (int i = 0; i < 5; ++i) {
            ctf->AddRGBPoint(cmin + (cmax - cmin) * i / 4.0, stops[i][0], stops[i][1], stops[i][2]);
        }
        std::vector<double> table(256 * 3);
        ctf->GetTable(cmin, cmax, 256, table.data());
        color_table.resize(256 * 3);
        for (std::size_t i = 0; i < table.size(); ++i) color_table[i] = to_byte(table[i]);

        const double s = text_scale();
        color_bar = vtkSmartPointer<vtkScalarBarActor>::New();
        color_bar->SetLookupTable(ctf);
        color_bar->SetTitle(velocity ? "|v| [m/s]" : "p [Pa]");
        auto labels = vtkSmartPointer<vtkDoubleArray>::New();
        for (double v : ticks.values) labels->InsertNextValue(v);
        color_bar->SetCustomLabels(labels);
        color_bar->UseCustomLabelsOn();
        const std::string format = "%." + std::to_string(ticks.decimals) + "f";
        color_bar->SetLabelFormat(format.c_str());
        color_bar->UnconstrainedFontSizeOn();
        for (vtkTextProperty* tp :
             {color_bar->GetTitleTextProperty(), color_bar->GetLabelTextProperty()}) {
            tp->SetColor(0.1, 0.1, 0.1);
            tp->SetFontSize(static_cast<int>(std::lround(18 * s)));
            tp->ShadowOff();
            tp->BoldOff();
            tp->ItalicOff();
        }
        // VTK's embedded sans font draws '[' as '('; its serif font has brackets for the unit.
        color_bar->GetTitleTextProperty()->SetFontFamilyToTimes();
        // Horizontal, at the top between the time stamp (with the impact time it reaches
        // ~38 % across at 1280x720) and the meter wall (85 % across in the highspeed view;
        // the overview's end wall is further right), above the flow in every camera preset.
        color_bar->SetOrientationToHorizontal();
        color_bar->SetTextPositionToPrecedeScalarBar();
        color_bar->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
        color_bar->GetPositionCoordinate()->SetValue(0.47, 0.80);
        color_bar->SetWidth(0.33);
        color_bar->SetHeight(0.17);
        color_bar->SetBarRatio(0.3);
        renderer->AddActor2D(color_bar);
    }

    Rgba scalar_color(double value) const {
        double t = (value - cmin) / (cmax - cmin);
        if (!std::isfinite(t)) t = 0.0;  // never an index outside the table
        const int i = static_cast<int>(std::clamp(t, 0.0, 1.0) * 255.0 + 0.5);
        return {color_table[3 * i], color_table[3 * i + 1], color_table[3 * i + 2], 255};
    }

    void update_view(const sim::Frame& f) {
        if (options.camera != "follow") return;
        // The front never moves back: spray landing behind it or the run-up falling back
        // would otherwise shake the camera.
        double x = front_x;
        for (std::size_t i = 0; i < f.x.size(); ++i) {
            if (f.kind[i] == sim::Kind::Fluid) x = std::max(x, f.x[i].x());
        }
        if (!std::isfinite(x)) x = 0.5 * (scene.domain_min.x() + scene.domain_max.x());
        front_x = x;
        view = window_at(scene, options, front_x, kFrontFx, kFrontFy);
        set_camera();
    }

    void update_particles(const sim::Frame& f) {
        const std::size_t n = f.x.size();
        order.clear();
        order.reserve(n);
        for (sim::Kind k :
             {sim::Kind::Dummy, sim::Kind::Wall, sim::Kind::Rigid, sim::Kind::Fluid}) {
            for (std::size_t i = 0; i < n; ++i) {
                if (f.kind[i] == k) order.push_back(static_cast<std::uint32_t>(i));
            }
        }
        const bool by_kind = options.color_by == "kind";
        const bool by_velocity = options.color_by == "velocity";
        points->SetNumberOfPoints(static_cast<vtkIdType>(n));
        colors->SetNumberOfTuples(static_cast<vtkIdType>(n));
        float* xyz = static_cast<float*>(points->GetVoidPointer(0));
        std::uint8_t* rgba = colors->GetPointer(0);
        for (std::size_t j = 0; j < n; ++j) {
            const std::size_t i = order[j];
            xyz[3 * j + 0] = static_cast<float>(f.x[i].x());
            xyz[3 * j + 1] = static_cast<float>(f.x[i].y());
            xyz[3 * j + 2] = 0.0f;
            const sim::Kind k = f.kind[i];
            const std::int32_t body = i < f.body.size() ? f.body[i] : -1;
            Rgba c;
            if (by_kind || !sim::is_mobile(k)) {
                c = kind_color(k, body);
            } else if (by_velocity) {
                c = scalar_color(i < f.v.size() ? f.v[i].norm() : 0.0);
            } else {
                c = scalar_color(i < f.p.size() ? f.p[i] : 0.0);
            }
            rgba[4 * j + 0] = c.r;
            rgba[4 * j + 1] = c.g;
            rgba[4 * j + 2] = c.b;
            rgba[4 * j + 3] = c.a;
        }
        points->Modified();
        colors->Modified();
        poly->Modified();
    }

    void update_time(const sim::Frame& f) {
        if (!time_label) return;
        // The run's time on every frame; the time since the impact is added from the impact's
        // own frame on (the run holds each frame until the impact at or before it is known:
        // sim/run.cpp).
        char buf[96];
        if (f.impact_time >= 0.0) {
            // Both in seconds, to the millisecond, as the contact sheets' captions are.
            std::snprintf(buf, sizeof buf, "t = %.3f s  (impact %+.3f s)", f.time,
                          f.time - f.impact_time + 0.0);
        } else {
            std::snprintf(buf, sizeof buf, "t = %.3f s", f.time);
        }
        time_label->SetInput(buf);
    }
};

ParticleRenderer::ParticleRenderer(OffscreenContext& context, const RenderOptions& options,
                                   const sim::SceneInfo& scene)
    : impl_(std::make_unique<Impl>()) {
    if (std::string e = validate(options, scene, nullptr, false); !e.empty())
        throw std::invalid_argument(e);
    if (context.width() != options.width || context.height() != options.height) {
        throw std::invalid_argument("render context size differs from the render options");
    }
    Impl& m = *impl_;
    m.context = &context;
    m.options = options;
    m.scene = scene;

    m.renderer = vtkSmartPointer<vtkRenderer>::New();
    const auto& bg = KindColors::background;
    m.renderer->SetBackground(bg[0], bg[1], bg[2]);
    m.renderer->SetBackgroundAlpha(1.0);
    m.renderer->AutomaticLightCreationOff();  // discs are unlit
    // VTK 9.1's renderer draws translucent geometry through order-independent transparency when
    // depth peeling is off: several full-screen float passes, ~15 ms per 1280x720 frame on
    // llvmpipe. The plain render steps blend in draw order, which is all a flat 2D scene with
    // a fixed draw order (walls, bodies, water) needs.
    m.renderer->SetPass(vtkSmartPointer<vtkRenderStepsPass>::New());
    context.window()->AddRenderer(m.renderer);

    m.points = vtkSmartPointer<vtkPoints>::New();
    m.points->SetDataTypeToFloat();
    m.colors = vtkSmartPointer<vtkUnsignedCharArray>::New();
    m.colors->SetNumberOfComponents(4);
    m.colors->SetName("color");
    m.poly = vtkSmartPointer<vtkPolyData>::New();
    m.poly->SetPoints(m.points);
    m.poly->GetPointData()->SetScalars(m.colors);

    m.mapper = vtkSmartPointer<vtkPointGaussianMapper>::New();
    m.mapper->SetInputData(m.poly);
    m.mapper->SetSplatShaderCode(kDiscShader);
    m.mapper->EmissiveOff();  // normal "over" blending, not additive light
    m.mapper->SetColorModeToDirectScalars();
    m.mapper->ScalarVisibilityOn();

    m.actor = vtkSmartPointer<vtkActor>::New();
    m.actor->SetMapper(m.mapper);
    // Flume frame -> lab frame on the GPU: rotate by -slope about z.
    m.actor->SetOrientation(0.0, 0.0, -scene.slope_rad * 180.0 / std::numbers::pi);
    // Always drawn in the blended pass: water is translucent and every disc has a soft edge.
    m.actor->ForceTranslucentOn();
    m.renderer->AddActor(m.actor);

    if (options.camera == "overview") {
        m.view = overview_window(scene, options);
    } else if (options.camera == "highspeed") {
        m.view = window_at(scene, options, scene.meter_x, kMeterFx, kMeterFy);
    } else {
        m.view = window_at(scene, options, scene.domain_max.x(), kFrontFx, kFrontFy);
    }
    m.set_camera();
    m.setup_disc_size();

    const double s = m.text_scale();
    // The time stamp and the scale bar, on every picture.
    m.time_label = vtkSmartPointer<vtkTextActor>::New();
    vtkTextProperty* tp = m.time_label->GetTextProperty();
    // 30 px at 720 p: 13 px still in a contact sheet's 0.45-scale picture.
    tp->SetFontSize(static_cast<int>(std::lround(30 * s)));
    tp->SetColor(0.1, 0.1, 0.1);
    tp->SetFontFamilyToCourier();  // fixed width: the stamp does not jitter as digits change
    tp->SetVerticalJustificationToTop();
    m.time_label->SetDisplayPosition(static_cast<int>(24 * s),
                                     options.height - static_cast<int>(20 * s));
    m.renderer->AddActor2D(m.time_label);
    m.setup_scale_bar();
    if (options.color_by != "kind") m.setup_color_scale();
}

ParticleRenderer::~ParticleRenderer() {
    // Removing the renderer frees its GL resources, which needs the context current.
    try {
        impl_->context->make_current();
    } catch (...) {
        // Nothing to do in a destructor; the context's own destructor reports nothing either.
    }
    impl_->context->window()->RemoveRenderer(impl_->renderer);
}

void ParticleRenderer::draw(const sim::Frame& frame) {
    Impl& m = *impl_;
    m.update_view(frame);
    m.update_particles(frame);
    m.update_time(frame);
    m.context->render();
}

Eigen::Vector2d ParticleRenderer::pixel_of(const sim::Vec& flume) const {
    const ViewWindow& w = impl_->view;
    const Eigen::Vector2d l = to_lab(flume, impl_->scene.slope_rad);
    const double ppm = impl_->pixels_per_metre();
    return {(l.x() - (w.center_x - w.half_width)) * ppm,
            (l.y() - (w.center_y - w.half_height)) * ppm};
}

Image render_image(const sim::Frame& frame, const RenderOptions& options,
                   const sim::SceneInfo& scene) {
    if (std::string e = validate(options, scene, nullptr, false); !e.empty())
        throw std::invalid_argument(e);
    OffscreenContext context(options.width, options.height);
    Image image;
    {
        ParticleRenderer renderer(context, options, scene);
        renderer.draw(frame);
        context.read_rgb(image);
    }
    return image;
}

}  // namespace surge::render
