#pragma once
// An OpenGL context with no display: OSMesa (Mesa llvmpipe) rendering into memory, wrapped in a
// vtkGenericOpenGLRenderWindow so VTK renderers and charts can draw into it. This is the only
// way Debian's X-only VTK 9.1 renders headlessly (docs/rendering.md): VTK's own
// default window would open an X connection, and the GLX shim in the executable assumes no real
// GLX window ever exists.
//
// A context is current on one thread at a time. Create it, render with it and destroy it on the
// same thread (RenderSink does all of that on its render thread).
#include <memory>
#include <string>

#include "render/image.hpp"

class vtkGenericOpenGLRenderWindow;

namespace surge::render {

class OffscreenContext {
public:
    // Throws std::runtime_error with the reason when OSMesa or VTK's OpenGL initialisation fails.
    OffscreenContext(int width, int height);
    ~OffscreenContext();
    OffscreenContext(const OffscreenContext&) = delete;
    OffscreenContext& operator=(const OffscreenContext&) = delete;

    int width() const;
    int height() const;
    // The window to add renderers to (or to hand to a vtkContextView). Owned by the context.
    vtkGenericOpenGLRenderWindow* window() const;

    // Makes this context current on the calling thread (needed when several exist).
    void make_current();
    // Renders every renderer of the window; throws std::runtime_error if VTK reported an error.
    void render();
    // Copies the last rendered picture into image (resized to fit; RGB, bottom-up rows).
    void read_rgb(Image& image);
    // Messages VTK reported on this window since the last call (empty when none).
    std::string take_errors();

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Rasterizer threads of Mesa's llvmpipe for the contexts of this process (LP_NUM_THREADS),
// unless the environment sets it already. Mesa reads it when it makes its first context, so
// this must come before that. 0: llvmpipe draws on the thread that renders, so a frame does not
// wake extra threads on cores the simulation is using.
void prefer_raster_threads(int threads);

}  // namespace surge::render
