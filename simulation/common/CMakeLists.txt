# encircle::sim_common — the world's shared geometry (robot and camera poses, camera model,
# target model), used by world_sim, sim_camera and metrics so they agree on what a camera sees.
add_library(encircle_sim_common INTERFACE)
add_library(encircle::sim_common ALIAS encircle_sim_common)
target_include_directories(encircle_sim_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(encircle_sim_common INTERFACE encircle::core Eigen3::Eigen)
