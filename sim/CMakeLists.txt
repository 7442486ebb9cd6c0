# orilla_sim: physics only (no GL, no ImGui). Every .cpp under sim/ belongs to it, and which of
# them nvcc compiles (when the CUDA backend is on) follows from the source itself, not from a
# list kept by hand: a source that launches device work — an SPH_LAMBDA, or a parallelFor /
# reduce / reduceAsync on a backend that is not literally Backend::Cpu — is a kernel source, and
# so is one that includes the CUDA runtime (core/backend.cpp: the device helpers of parallel.h). One
# source, two backends; a new kernel file cannot be left to the host compiler (where its launch
# would only throw at run time on a GPU). The rule's result is written to
# ${CMAKE_BINARY_DIR}/sim_kernel_sources.txt, which tests/unit/build_rules_test.cpp checks against
# its own scan of the sources.
file(GLOB_RECURSE ORILLA_SIM_SOURCES CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
     ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(SORT ORILLA_SIM_SOURCES)
set(ORILLA_KERNEL_SOURCES)
foreach(src ${ORILLA_SIM_SOURCES})
  file(READ ${CMAKE_CURRENT_SOURCE_DIR}/${src} text)
  set(kernel OFF)
  if(text MATCHES "SPH_LAMBDA" OR text MATCHES "#include <cuda_runtime.h>")
    set(kernel ON)
  else()
    string(REGEX MATCHALL "(parallelFor|reduce|reduceAsync)[ \t\r\n]*\\([ \t\r\n]*[^,]*," launches "${text}")
    foreach(call ${launches})
      if(NOT call MATCHES "\\([ \t\r\n]*Backend::Cpu[ \t\r\n]*,$")
        set(kernel ON)
      endif()
    endforeach()
  endif()
  if(kernel)
    list(APPEND ORILLA_KERNEL_SOURCES ${src})
  endif()
endforeach()
string(REPLACE ";" "\n" ORILLA_KERNEL_LIST "${ORILLA_KERNEL_SOURCES}")
file(CONFIGURE OUTPUT ${CMAKE_BINARY_DIR}/sim_kernel_sources.txt CONTENT "${ORILLA_KERNEL_LIST}\n")

add_library(orilla_sim STATIC ${ORILLA_SIM_SOURCES})
if(ORILLA_CUDA_ENABLED)
  set_source_files_properties(${ORILLA_KERNEL_SOURCES} PROPERTIES LANGUAGE CUDA)
  target_link_libraries(orilla_sim PUBLIC CUDA::cudart)
endif()
target_link_libraries(orilla_sim PUBLIC orilla_options nlohmann_json::nlohmann_json Eigen3::Eigen
                      Threads::Threads)
target_link_libraries(orilla_sim PRIVATE assimp::assimp)
