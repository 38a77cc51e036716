# encircle::core — header-only vocabulary shared by algorithm cores and the framework: time,
# angles, option validation. No DDS, no OpenCV.
add_library(encircle_core INTERFACE)
add_library(encircle::core ALIAS encircle_core)
set_target_properties(encircle_core PROPERTIES EXPORT_NAME core)
encircle_set_layer(encircle_core robot)
target_compile_features(encircle_core INTERFACE cxx_std_20)
target_include_directories(encircle_core INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
install(TARGETS encircle_core EXPORT encircleTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
