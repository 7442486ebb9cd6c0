# The orilla command line: thin wiring over orilla_sim and orilla_render.
add_library(orilla_app STATIC runner.cpp bench.cpp cli.cpp mesh_info.cpp render_command.cpp)
target_link_libraries(orilla_app PUBLIC orilla_sim orilla_render)
add_executable(orilla main.cpp)
target_link_libraries(orilla PRIVATE orilla_app)
# Writes the procedural meshes of assets/meshes/ (orilla_meshgen assets/meshes).
add_executable(orilla_meshgen meshgen.cpp)
target_link_libraries(orilla_meshgen PRIVATE orilla_sim)
