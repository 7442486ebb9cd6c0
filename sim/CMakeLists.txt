# orilla_sim: physics only (no GL, no ImGui). Kernel sources (every file that launches a
# parallelFor) are compiled by nvcc when the CUDA backend is on and by the host compiler otherwise:
# one source, two backends.
set(ORILLA_KERNEL_SOURCES
  core/backend.cpp
  grid.cpp
  simulation.cpp
  probes.cpp
  boundary/akinci2012.cpp
  boundary/perea_cordero.cpp
  boundary/oger2006.cpp
  boundary/becker2009.cpp
  boundary/boundary_set.cpp
)
set(ORILLA_HOST_SOURCES
  core/thread_pool.cpp
  core/file_io.cpp
  params.cpp
  scene_loader.cpp
  state_io.cpp
  export/particle_export.cpp
  boundary/boundary_model.cpp
  boundary/wall_fraction.cpp
  mesh/mesh.cpp
  mesh/mesh_distance.cpp
  mesh/mesh_sampler.cpp
  mesh/mesh_cache.cpp
  mesh/mesh_boundary.cpp
  mesh/primitives.cpp
)
add_library(orilla_sim STATIC ${ORILLA_KERNEL_SOURCES} ${ORILLA_HOST_SOURCES})
if(ORILLA_CUDA_ENABLED)
  set_source_files_properties(${ORILLA_KERNEL_SOURCES} PROPERTIES LANGUAGE CUDA)
  target_link_libraries(orilla_sim PUBLIC CUDA::cudart)
endif()
target_link_libraries(orilla_sim PUBLIC orilla_options nlohmann_json::nlohmann_json Eigen3::Eigen
                      Threads::Threads)
target_link_libraries(orilla_sim PRIVATE assimp::assimp)
