# target_estimator: the target's position, velocity, covariance and height from CoSLAM's dynamic
# points (seed 000 §III-A.3: travel gate, geometric median, low-pass). The core knows no DDS.
encircle_add_library(NAME target_estimator_core
  SOURCES src/geometric_median.cpp src/target_estimator.cpp
  PUBLIC_DEPS encircle::core Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt)

# Component binding (DDS) is added below by the runtime integration.
encircle_add_component(NAME target_estimator SOURCES src/target_estimator_component.cpp DEPS encircle::target_estimator_core)
