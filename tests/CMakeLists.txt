# orilla_tests: unit tests (kernel, grid, loader, boundaries), physics tests (hydrostatic tank,
# Martin & Moyce, determinism, state round trip), command-line tests and renderer tests (EGL: llvmpipe
# without a GPU), all run by ctest.
find_package(GTest REQUIRED)
add_executable(orilla_tests
  support/test_support.cpp
  support/video_probe.cpp
  unit/kernel_test.cpp
  unit/derived_params_test.cpp
  unit/build_rules_test.cpp
  unit/grid_test.cpp
  unit/scene_loader_test.cpp
  unit/camera_path_test.cpp
  unit/boundary_test.cpp
  unit/perea_cordero_test.cpp
  unit/mesh_test.cpp
  physics/mesh_dam_break_test.cpp
  physics/hydrostatic_test.cpp
  physics/martin_moyce_test.cpp
  physics/determinism_test.cpp
  app/cli_test.cpp
  app/compare_test.cpp
  app/validate_test.cpp
  app/batch_test.cpp
  app/export_test.cpp
  app/surface_export_test.cpp
  app/snapshot_precision_test.cpp
  app/interactive_test.cpp
  app/serve_test.cpp
  physics/wall_force_test.cpp
  physics/parity_test.cpp
  physics/perea_cordero_physics_test.cpp
  physics/becker2009_test.cpp
  physics/near_wall_test.cpp
  physics/hand_test.cpp
  physics/bodies_test.cpp
  render/render_test.cpp
  render/boundary_render_test.cpp
  render/plot_test.cpp
)
# assimp: the export tests read the PLY files back with the importer the meshes use.
target_link_libraries(orilla_tests PRIVATE orilla_app assimp::assimp GTest::gtest GTest::gtest_main)
target_compile_definitions(orilla_tests PRIVATE
  ORILLA_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ORILLA_BINARY="$<TARGET_FILE:orilla>"
  ORILLA_SIM_KERNEL_LIST="${CMAKE_BINARY_DIR}/sim_kernel_sources.txt"
  ORILLA_RENDER_KERNEL_LIST="${CMAKE_BINARY_DIR}/render_kernel_sources.txt"
  ORILLA_ASSIMP_MODELS="/usr/share/assimp/models")  # Debian's assimp-testmodels
add_dependencies(orilla_tests orilla)
# FFmpeg's demuxer and decoder read the rendered videos back (tests/support/video_probe.*); a
# build with video off writes none, and its tests then need no FFmpeg either (a GPU node's bundle
# stays small: docs/rendering.md, "On a GPU node").
find_package(PkgConfig)
if(PkgConfig_FOUND AND NOT ORILLA_WITH_VIDEO STREQUAL "OFF")
  pkg_check_modules(ORILLA_TEST_FFMPEG IMPORTED_TARGET libavcodec libavformat libavutil)
endif()
if(ORILLA_TEST_FFMPEG_FOUND AND TARGET PkgConfig::ORILLA_TEST_FFMPEG)
  target_link_libraries(orilla_tests PRIVATE PkgConfig::ORILLA_TEST_FFMPEG)
  target_compile_definitions(orilla_tests PRIVATE ORILLA_TEST_WITH_VIDEO=1)
endif()
# GCC 12 reports a false -Wrestrict inside std::string (GCC bug 105329).
target_compile_options(orilla_tests PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
include(GoogleTest)
gtest_discover_tests(orilla_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# `orilla serve` in headless Chromium (Debian chromium, installed by scripts/test): a real click
# on the page's panel pauses the simulation (tests/app/serve_chromium.py).
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME serve_chromium_click
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/app/serve_chromium.py $<TARGET_FILE:orilla>
                 ${PROJECT_SOURCE_DIR}/assets/scenes/hydrostatic.json ${CMAKE_CURRENT_BINARY_DIR}/serve_chromium)
# Alone: beside another test on a loaded 2-core machine the page's frames came too slowly for the
# click to pause the simulation within the script's wait (timed out once at -j2; 6.5 s alone).
set_tests_properties(serve_chromium_click PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)

# Micro-benchmarks (not tests): build/tests/orilla_microbench
find_package(benchmark REQUIRED)
add_executable(orilla_microbench bench/micro_benchmarks.cpp)
target_link_libraries(orilla_microbench PRIVATE orilla_sim benchmark::benchmark)

# The lanes of a GPU warp walking the grid, modelled on a saved state (not a test; docs/BENCHMARKS.md,
# "The lanes' walks, modelled"): build/tests/orilla_walk_model SNAPSHOT RUN_JSON
add_executable(orilla_walk_model bench/walk_model.cpp)
target_link_libraries(orilla_walk_model PRIVATE orilla_sim)

# The card's copy bandwidth, the reference of the DRAM-bandwidth analysis (docs/BENCHMARKS.md).
if(ORILLA_CUDA_ENABLED)
  add_executable(orilla_copy_bandwidth bench/copy_bandwidth.cu)
  target_link_libraries(orilla_copy_bandwidth PRIVATE CUDA::cudart)
endif()
