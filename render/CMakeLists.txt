# orilla_render: the headless renderer (EGL device platform, GL 4.3 core, CUDA-GL interop, PNG/MP4,
# ImGui overlay). Depends on orilla_sim only for particle views; sim never sees a GL header.
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)

# Shaders are embedded in the binary (a bundle copied to a GPU node finds them without a path).
set(ORILLA_EMBEDDED_SHADERS ${CMAKE_CURRENT_BINARY_DIR}/embedded_shaders.cpp)
file(GLOB ORILLA_SHADER_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/shaders/*.glsl
     ${PROJECT_SOURCE_DIR}/shaders/*.vert ${PROJECT_SOURCE_DIR}/shaders/*.frag
     ${PROJECT_SOURCE_DIR}/shaders/*.comp)
add_custom_command(
  OUTPUT ${ORILLA_EMBEDDED_SHADERS}
  COMMAND ${CMAKE_COMMAND} -DSHADER_DIR=${PROJECT_SOURCE_DIR}/shaders -DOUT=${ORILLA_EMBEDDED_SHADERS}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  DEPENDS ${ORILLA_SHADER_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  COMMENT "Embedding shaders/")

# Every .cpp here but the CUDA-GL interop (CUDA builds only); which of them nvcc compiles follows
# from the sources (cmake/kernel_sources.cmake: today particle_pack.cpp's parallelFor).
file(GLOB ORILLA_RENDER_SOURCES CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
     ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM ORILLA_RENDER_SOURCES cuda_gl_buffer.cpp)
list(SORT ORILLA_RENDER_SOURCES)
orilla_kernel_sources(ORILLA_RENDER_KERNEL_SOURCES ${CMAKE_BINARY_DIR}/render_kernel_sources.txt
                      ${ORILLA_RENDER_SOURCES})
add_library(orilla_render STATIC ${ORILLA_RENDER_SOURCES} ${ORILLA_EMBEDDED_SHADERS})
target_link_libraries(orilla_render PUBLIC orilla_sim PRIVATE OpenGL::OpenGL OpenGL::EGL)
if(ORILLA_CUDA_ENABLED)
  set_source_files_properties(${ORILLA_RENDER_KERNEL_SOURCES} PROPERTIES LANGUAGE CUDA)
  target_sources(orilla_render PRIVATE cuda_gl_buffer.cpp)
endif()
# stb (libstb-dev): stb_image, stb_image_write and (for ImGui's fonts) stb_truetype compiled in
# libstb.a, linked statically so that a bundle needs no libstb.so; stb_easy_font is header-only.
find_path(ORILLA_STB_INCLUDE stb/stb_image_write.h REQUIRED)
find_library(ORILLA_STB_LIB NAMES libstb.a stb REQUIRED)
target_include_directories(orilla_render PRIVATE ${ORILLA_STB_INCLUDE})
target_link_libraries(orilla_render PRIVATE ${ORILLA_STB_LIB})

# --- video: FFmpeg's libraries, optional ---------------------------------------------------
set(ORILLA_WITH_VIDEO "AUTO" CACHE STRING "MP4 output through FFmpeg's libraries: AUTO, ON, OFF")
set_property(CACHE ORILLA_WITH_VIDEO PROPERTY STRINGS AUTO ON OFF)
set(ORILLA_VIDEO_ENABLED OFF)
if(NOT ORILLA_WITH_VIDEO STREQUAL "OFF")
  find_package(PkgConfig)
  if(PkgConfig_FOUND)
    pkg_check_modules(ORILLA_FFMPEG IMPORTED_TARGET libavcodec libavformat libswscale libavutil)
  endif()
  if(ORILLA_FFMPEG_FOUND)
    set(ORILLA_VIDEO_ENABLED ON)
    target_link_libraries(orilla_render PRIVATE PkgConfig::ORILLA_FFMPEG)
    target_compile_definitions(orilla_render PRIVATE ORILLA_WITH_VIDEO=1)
  elseif(ORILLA_WITH_VIDEO STREQUAL "ON")
    message(FATAL_ERROR "ORILLA_WITH_VIDEO=ON but FFmpeg's libavcodec/libavformat/libswscale were not found")
  endif()
endif()
message(STATUS "orilla: MP4 video ${ORILLA_VIDEO_ENABLED}")

# --- Dear ImGui overlay, optional: Debian's libimgui-dev (1.86) ----------------------------
# The package's libimgui.a carries an OpenGL3 backend that loads GL through GLX (libGL); we compile
# the package's backend source with our own GL prototypes instead (glvnd libOpenGL, works on EGL).
set(ORILLA_IMGUI_BACKEND /usr/share/doc/libimgui-dev/examples/backends/imgui_impl_opengl3.cpp)
find_path(ORILLA_IMGUI_INCLUDE imgui.h PATH_SUFFIXES imgui)
find_library(ORILLA_IMGUI_LIB imgui)
if(ORILLA_IMGUI_INCLUDE AND ORILLA_IMGUI_LIB AND EXISTS ${ORILLA_IMGUI_BACKEND})
  add_library(orilla_imgui_gl3 STATIC ${ORILLA_IMGUI_BACKEND})
  target_include_directories(orilla_imgui_gl3 PUBLIC ${ORILLA_IMGUI_INCLUDE} ${ORILLA_IMGUI_INCLUDE}/backends)
  target_compile_definitions(orilla_imgui_gl3 PRIVATE IMGUI_IMPL_OPENGL_LOADER_CUSTOM)
  target_compile_options(orilla_imgui_gl3 PRIVATE -include ${CMAKE_CURRENT_SOURCE_DIR}/gl.h -w)
  target_link_libraries(orilla_imgui_gl3 PUBLIC ${ORILLA_IMGUI_LIB} ${ORILLA_STB_LIB} OpenGL::OpenGL)
  target_link_libraries(orilla_render PRIVATE orilla_imgui_gl3)
  target_compile_definitions(orilla_render PRIVATE ORILLA_WITH_IMGUI=1)
  set(ORILLA_IMGUI_ENABLED ON)
else()
  set(ORILLA_IMGUI_ENABLED OFF)
endif()
message(STATUS "orilla: ImGui overlay ${ORILLA_IMGUI_ENABLED} (without it --overlay draws plain text)")
