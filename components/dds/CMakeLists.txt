# encircle::dds — the typed C++ RAII layer over Cyclone DDS's C API, QoS profiles and their
# compatibility check. Domain code uses this, never raw dds_* calls.
encircle_add_library(NAME dds EXPORTED
  SOURCES src/error.cpp src/qos.cpp src/qos_profiles.cpp src/participant.cpp src/endpoint.cpp
          src/status.cpp src/waitset.cpp src/serialized.cpp src/loan.cpp src/owned_sample.cpp src/msg.cpp
          src/discovery.cpp
  PUBLIC_DEPS encircle::core encircle::msgs CycloneDDS::ddsc Eigen3::Eigen
  PRIVATE_DEPS yaml-cpp)
target_compile_definitions(encircle_dds PRIVATE
  ENCIRCLE_SOURCE_QOS_DIR="${PROJECT_SOURCE_DIR}/qos"
  ENCIRCLE_INSTALLED_QOS_DIR="${CMAKE_INSTALL_FULL_DATADIR}/encircle/qos")

# The DDS edge of the geometry vocabulary: sensor_msgs/CameraInfo <-> geometry::CameraModel.
encircle_add_library(NAME dds_geometry SOURCES src/camera_info.cpp
  PUBLIC_DEPS encircle::dds encircle::geometry)
