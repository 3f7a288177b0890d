// The few GLX look-ups that let Debian's X-only VTK 9.1 run on a pure OSMesa context.
//
// VTK 9.1 on Debian is built with VTK_USE_X and no OSMesa support. Its render windows initialise
// GLEW, and GLEW on X asks GLX for every function pointer and for the current display
// (glxewInit). With no X server those calls fail ("Missing GL version" / "Unknown error"). The
// executable answers them itself: the names below are exported from the executable
// (render/CMakeLists.txt adds --export-dynamic-symbol to everything that links surge_render), so
// the dynamic linker binds GLEW's references to these definitions instead of libGLX's.
//
// Only valid because surge never creates a real GLX window: every VTK window is a
// vtkGenericOpenGLRenderWindow on an OSMesa context (render/offscreen_context.cpp).
//
// Where VTK itself is built with OSMesa, GLEW does not ask GLX and this file compiles to nothing.
#include <vtkRenderingOpenGLConfigure.h>

#if !defined(VTK_OPENGL_HAS_OSMESA)

#include <GL/osmesa.h>
// glx.h only for the exact prototypes, so the definitions cannot drift from what GLEW expects.
#include <GL/glx.h>

#include <cstring>

namespace {
// GLEW only checks that a display exists; nothing ever dereferences it.
char dummy_display;
}  // namespace

extern "C" {

Display* glXGetCurrentDisplay(void) { return reinterpret_cast<Display*>(&dummy_display); }

Bool glXQueryVersion(Display* /*dpy*/, int* major, int* minor) {
    // 1.4 is what GLEW needs to go on to initialise the core GL entry points.
    if (major) *major = 1;
    if (minor) *minor = 4;
    return True;
}

const char* glXGetClientString(Display* /*dpy*/, int /*name*/) {
    // No GLX extensions: GLEW then leaves all GLX extension flags off.
    return "";
}

__GLXextFuncPtr glXGetProcAddressARB(const GLubyte* name) {
    const char* n = reinterpret_cast<const char*>(name);
    // GLEW looks up the GLX 1.x entry points through this function too; answer the ones above
    // with our own definitions, everything else (gl*) comes from OSMesa.
    if (std::strcmp(n, "glXGetCurrentDisplay") == 0) {
        return reinterpret_cast<__GLXextFuncPtr>(&glXGetCurrentDisplay);
    }
    if (std::strcmp(n, "glXQueryVersion") == 0) {
        return reinterpret_cast<__GLXextFuncPtr>(&glXQueryVersion);
    }
    if (std::strcmp(n, "glXGetClientString") == 0) {
        return reinterpret_cast<__GLXextFuncPtr>(&glXGetClientString);
    }
    return reinterpret_cast<__GLXextFuncPtr>(OSMesaGetProcAddress(n));
}

void (*glXGetProcAddress(const GLubyte* name))(void) { return glXGetProcAddressARB(name); }

}  // extern "C"

#endif  // !VTK_OPENGL_HAS_OSMESA
