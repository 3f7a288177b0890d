// OSMesa context + vtkGenericOpenGLRenderWindow, following the conditions in docs/rendering.md
// (condition 4: after OSMesaMakeCurrent, InitializeFromCurrentContext, SetIsCurrent,
// SetReadyForRendering, SetOwnContext(false)); no multisampling (the resolve dominates the frame
// time on llvmpipe; disc edges are smoothed in the splat shader instead).
#include "render/offscreen_context.hpp"

#include <GL/osmesa.h>
#include <vtkCallbackCommand.h>
#include <vtkCommand.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkOpenGLFramebufferObject.h>
#include <vtkOpenGLState.h>
#include <vtkSmartPointer.h>

#include <cstdlib>
#include <stdexcept>
#include <vector>

namespace surge::render {

struct OffscreenContext::Impl {
    int width = 0;
    int height = 0;
    OSMesaContext context = nullptr;
    // OSMesa's default framebuffer lives in this memory. VTK draws into its own framebuffer
    // objects and, with NoBlit, never copies there; the context still needs one to be current.
    std::vector<unsigned char> buffer;
    vtkSmartPointer<vtkGenericOpenGLRenderWindow> window;
    vtkSmartPointer<vtkCallbackCommand> make_current_cb;
    vtkSmartPointer<vtkCallbackCommand> is_current_cb;
    vtkSmartPointer<vtkCallbackCommand> error_cb;
    std::string errors;

    void make_current() {
        if (!OSMesaMakeCurrent(context, buffer.data(), GL_UNSIGNED_BYTE, width, height)) {
            throw std::runtime_error("OSMesaMakeCurrent failed");
        }
    }

    // The generic window asks its owner to make the context current and to say whether it is.
    static void on_make_current(vtkObject*, unsigned long, void* client, void*) {
        static_cast<Impl*>(client)->make_current();
    }
    static void on_is_current(vtkObject*, unsigned long, void* client, void* call) {
        *static_cast<bool*>(call) =
            OSMesaGetCurrentContext() == static_cast<Impl*>(client)->context;
    }
    static void on_error(vtkObject*, unsigned long, void* client, void* call) {
        auto* impl = static_cast<Impl*>(client);
        if (!impl->errors.empty()) impl->errors += "; ";
        impl->errors += call ? static_cast<const char*>(call) : "unknown VTK error";
    }
};

OffscreenContext::OffscreenContext(int width, int height) : impl_(std::make_unique<Impl>()) {
    if (width < 1 || height < 1) {
        throw std::runtime_error("offscreen context: invalid size " + std::to_string(width) + "x" +
                                 std::to_string(height));
    }
    Impl& m = *impl_;
    m.width = width;
    m.height = height;
    m.buffer.assign(static_cast<std::size_t>(width) * height * 4, 0);

    // VTK 9.1 needs OpenGL >= 3.2; Mesa's compatibility profile gives 4.5 on llvmpipe.
    const int attribs[] = {OSMESA_FORMAT,
                           OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,
                           24,
                           OSMESA_STENCIL_BITS,
                           8,
                           OSMESA_ACCUM_BITS,
                           0,
                           OSMESA_PROFILE,
                           OSMESA_COMPAT_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION,
                           3,
                           OSMESA_CONTEXT_MINOR_VERSION,
                           2,
                           0};
    m.context = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!m.context) {
        throw std::runtime_error(
            "cannot create an OSMesa OpenGL >= 3.2 context (is libOSMesa / Mesa llvmpipe "
            "installed?)");
    }
    try {
        m.make_current();
    } catch (...) {
        OSMesaDestroyContext(m.context);
        throw;
    }

    m.window = vtkSmartPointer<vtkGenericOpenGLRenderWindow>::New();
    m.error_cb = vtkSmartPointer<vtkCallbackCommand>::New();
    m.error_cb->SetCallback(Impl::on_error);
    m.error_cb->SetClientData(&m);
    m.window->AddObserver(vtkCommand::ErrorEvent, m.error_cb);
    m.make_current_cb = vtkSmartPointer<vtkCallbackCommand>::New();
    m.make_current_cb->SetCallback(Impl::on_make_current);
    m.make_current_cb->SetClientData(&m);
    m.window->AddObserver(vtkCommand::WindowMakeCurrentEvent, m.make_current_cb);
    m.is_current_cb = vtkSmartPointer<vtkCallbackCommand>::New();
    m.is_current_cb->SetCallback(Impl::on_is_current);
    m.is_current_cb->SetClientData(&m);
    m.window->AddObserver(vtkCommand::WindowIsCurrentEvent, m.is_current_cb);

    m.window->SetMultiSamples(0);
    // VTK renders into its own framebuffers; blitting the result to OSMesa's default
    // framebuffer at the end of every frame costs ~5 ms at 1280x720 on llvmpipe, more than
    // drawing 10,000 discs. read_rgb reads VTK's display framebuffer directly instead.
    m.window->SetFrameBlitModeToNoBlit();
    m.window->SetSize(width, height);
    const bool ok = m.window->InitializeFromCurrentContext();
    m.window->SetIsCurrent(true);
    m.window->SetReadyForRendering(true);
    m.window->SetOwnContext(false);
    m.window->SetMapped(1);
    if (!ok || !m.errors.empty()) {
        std::string why = m.errors.empty() ? "InitializeFromCurrentContext failed" : m.errors;
        m.window = nullptr;
        OSMesaDestroyContext(m.context);
        throw std::runtime_error("VTK could not use the OSMesa context: " + why);
    }
}

OffscreenContext::~OffscreenContext() {
    Impl& m = *impl_;
    // VTK frees its GL resources in Finalize, which needs this context current. (No throwing
    // make_current() here: a destructor must not throw.)
    OSMesaMakeCurrent(m.context, m.buffer.data(), GL_UNSIGNED_BYTE, m.width, m.height);
    m.window->Finalize();
    m.window = nullptr;
    OSMesaDestroyContext(m.context);
}

int OffscreenContext::width() const { return impl_->width; }
int OffscreenContext::height() const { return impl_->height; }
vtkGenericOpenGLRenderWindow* OffscreenContext::window() const { return impl_->window; }

void OffscreenContext::make_current() { impl_->make_current(); }

void OffscreenContext::render() {
    impl_->make_current();
    impl_->window->Render();
    // llvmpipe renders asynchronously; finish here so the render time is not billed to read_rgb.
    glFinish();
    std::string e = take_errors();
    if (!e.empty()) throw std::runtime_error("rendering failed: " + e);
}

void OffscreenContext::read_rgb(Image& image) {
    Impl& m = *impl_;
    if (image.width != m.width || image.height != m.height) image = Image(m.width, m.height);
    m.make_current();
    // Through VTK's state cache, so VTK's idea of the bound framebuffer and pack alignment
    // stays true for the next frame.
    vtkOpenGLFramebufferObject* fbo = m.window->GetDisplayFramebuffer();
    fbo->Bind(GL_READ_FRAMEBUFFER);
    fbo->ActivateReadBuffer(0);
    m.window->GetState()->vtkglPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, m.width, m.height, GL_RGB, GL_UNSIGNED_BYTE, image.rgb.data());
    fbo->UnBind(GL_READ_FRAMEBUFFER);
}

std::string OffscreenContext::take_errors() {
    std::string e;
    e.swap(impl_->errors);
    return e;
}

void prefer_raster_threads(int threads) {
    ::setenv("LP_NUM_THREADS", std::to_string(threads < 0 ? 0 : threads).c_str(), /*overwrite=*/0);
}

}  // namespace surge::render
