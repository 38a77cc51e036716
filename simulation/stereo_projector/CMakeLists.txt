# stereo_projector: seed 001 §11's simulated observations ("projected targets, quantization
# only"): the true target positions projected into the rectified pair and rounded to pixel
# centres (optionally with Gaussian detection noise), published on the observation topic the
# detector publishes, so that triangulation and covariance run through stereo_target's one code
# path. Reads ground truth: simulation only.
encircle_add_library(NAME stereo_projector_core
  SOURCES src/projector.cpp
  PUBLIC_DEPS encircle::core encircle::stereo_core Eigen3::Eigen)

encircle_add_component(NAME stereo_projector SOURCES src/stereo_projector_component.cpp
  DEPS encircle::stereo_projector_core encircle::geometry)
