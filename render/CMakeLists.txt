# surge_render: headless rendering of frames (OSMesa + VTK), PNG, MP4 (libav*), load plot,
# contact sheet and ParaView files. See docs/rendering.md for the conditions of headless VTK on Debian 12.
find_package(VTK 9 REQUIRED COMPONENTS
  CommonCore CommonDataModel
  RenderingCore RenderingOpenGL2 RenderingFreeType RenderingAnnotation
  RenderingContext2D RenderingContextOpenGL2 ChartsCore
  IOImage IOXML)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavcodec libavformat libswscale libavutil)
find_package(PNG REQUIRED)

set(SURGE_RENDER_SOURCES
  chart_canvas.cpp
  contact_sheet.cpp
  image_compare.cpp
  load_plot.cpp
  offscreen_context.cpp
  particle_renderer.cpp
  png_writer.cpp
  render_sink.cpp
  text_image.cpp
  video_encoder.cpp
  vtp_writer.cpp)
list(TRANSFORM SURGE_RENDER_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)

add_library(surge_render STATIC ${SURGE_RENDER_SOURCES})
# libOSMesa is listed before VTK so that it comes first on every executable's link line: the GL
# 1.x symbols VTK calls directly must bind to OSMesa, not to glvnd's libGL dispatch, which has no
# context (check with LD_DEBUG=bindings).
target_link_libraries(surge_render
  PUBLIC surge_sim surge_warnings PkgConfig::OSMESA ${VTK_LIBRARIES}
  PRIVATE PkgConfig::LIBAV PNG::PNG)
# Without the object factories vtkRenderer::New() returns a non-OpenGL renderer that draws
# nothing.
vtk_module_autoinit(TARGETS surge_render MODULES ${VTK_LIBRARIES})

# The GLX shim must live in the executable (its symbols are looked up by libGLEW at run time),
# so it is an object library whose object is put on the link line of everything that links
# surge_render, and the executable exports those few names. Linking surge_render is all an
# executable needs to do.
add_library(surge_glx_shim OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/osmesa_glx_shim.cpp)
target_link_libraries(surge_glx_shim PRIVATE surge_warnings PkgConfig::OSMESA VTK::RenderingOpenGL2)
target_link_libraries(surge_render INTERFACE $<TARGET_OBJECTS:surge_glx_shim>)
target_link_options(surge_render INTERFACE
  "LINKER:--export-dynamic-symbol=glXGetProcAddressARB"
  "LINKER:--export-dynamic-symbol=glXGetProcAddress"
  "LINKER:--export-dynamic-symbol=glXGetCurrentDisplay"
  "LINKER:--export-dynamic-symbol=glXQueryVersion"
  "LINKER:--export-dynamic-symbol=glXGetClientString")
