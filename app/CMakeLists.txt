# The orilla command line: thin wiring over orilla_sim and orilla_render.
# The reference data of assets/data/ is embedded (a bundle copied to a GPU node compares without a
# path of the build machine).
set(ORILLA_EMBEDDED_DATA ${CMAKE_CURRENT_BINARY_DIR}/embedded_data.cpp)
file(GLOB ORILLA_DATA_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/assets/data/*.csv)
add_custom_command(
  OUTPUT ${ORILLA_EMBEDDED_DATA}
  COMMAND ${CMAKE_COMMAND} -DDATA_DIR=${PROJECT_SOURCE_DIR}/assets/data -DOUT=${ORILLA_EMBEDDED_DATA}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_data.cmake
  DEPENDS ${ORILLA_DATA_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_data.cmake
  COMMENT "Embedding assets/data/")
# The commit of the tree, refreshed on every build (app/build_info.cmake).
set(ORILLA_BUILD_INFO ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp)
add_custom_target(orilla_build_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${ORILLA_BUILD_INFO}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/build_info.cmake
  BYPRODUCTS ${ORILLA_BUILD_INFO}
  COMMENT "Recording the commit")
add_library(orilla_app STATIC runner.cpp bench.cpp cli.cpp mesh_info.cpp render_command.cpp
            render_support.cpp render_output.cpp render_frames.cpp compare.cpp table.cpp methods.cpp expression.cpp validate.cpp sweep.cpp batch.cpp interrupt.cpp golden.cpp progress.cpp exports.cpp interactive.cpp view.cpp serve.cpp
            build_info_today.cpp ${ORILLA_BUILD_INFO} ${ORILLA_EMBEDDED_DATA})
add_dependencies(orilla_app orilla_build_info)
# How the binary was built, for the reports (orilla bench --json): build type, compiler and flags,
# CUDA and its architectures. No ';' in it (a CMake list separator).
string(TOUPPER "${CMAKE_BUILD_TYPE}" ORILLA_CONFIG_UPPER)
string(STRIP "${CMAKE_BUILD_TYPE}, ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} ${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${ORILLA_CONFIG_UPPER}}" ORILLA_BUILD_FLAGS)
if(ORILLA_CUDA_ENABLED)
  string(APPEND ORILLA_BUILD_FLAGS ", CUDA ${CMAKE_CUDA_COMPILER_VERSION} architectures ${CMAKE_CUDA_ARCHITECTURES}")
else()
  string(APPEND ORILLA_BUILD_FLAGS ", no CUDA")
endif()
if(ORILLA_MARCH)
  string(APPEND ORILLA_BUILD_FLAGS ", -march=${ORILLA_MARCH}")
endif()
string(REPLACE ";" " " ORILLA_BUILD_FLAGS "${ORILLA_BUILD_FLAGS}")
set_source_files_properties(build_info_today.cpp PROPERTIES COMPILE_DEFINITIONS "ORILLA_BUILD_FLAGS=\"${ORILLA_BUILD_FLAGS}\"")
# `orilla validate` finds its cases here when not run from a checkout (docs/validation.md).
target_compile_definitions(orilla_app PRIVATE ORILLA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(orilla_app PUBLIC orilla_sim orilla_render)
# `orilla view`: a window through GLFW (Debian libglfw3-dev), optional; without it the command
# says so and `orilla serve` shows the same panel in a browser.
find_package(glfw3 QUIET)
if(glfw3_FOUND)
  set_source_files_properties(view.cpp PROPERTIES COMPILE_DEFINITIONS ORILLA_WITH_GLFW=1)
  target_link_libraries(orilla_app PRIVATE glfw)
endif()
message(STATUS "orilla: orilla view (GLFW window) ${glfw3_FOUND}")
# `orilla serve`: HTTP through cpp-httplib (Debian libcpp-httplib-dev, a shared library), optional.
find_package(PkgConfig)
if(PkgConfig_FOUND)
  pkg_check_modules(ORILLA_HTTPLIB IMPORTED_TARGET cpp-httplib)
endif()
if(ORILLA_HTTPLIB_FOUND)
  set_source_files_properties(serve.cpp PROPERTIES COMPILE_DEFINITIONS ORILLA_WITH_HTTPLIB=1)
  target_link_libraries(orilla_app PUBLIC PkgConfig::ORILLA_HTTPLIB)
endif()
message(STATUS "orilla: orilla serve (cpp-httplib) ${ORILLA_HTTPLIB_FOUND}")
add_executable(orilla main.cpp)
target_link_libraries(orilla PRIVATE orilla_app)
# Writes the procedural meshes of assets/meshes/ (orilla_meshgen assets/meshes).
add_executable(orilla_meshgen meshgen.cpp)
target_link_libraries(orilla_meshgen PRIVATE orilla_sim)
