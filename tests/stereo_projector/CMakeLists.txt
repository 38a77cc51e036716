# Seed 001 §11's projected observations: the core (rounding, visibility, noise) and the component
# on topics, alone and feeding stereo_target's triangulation.
encircle_add_test(NAME test_stereo_projector SOURCES test_projector.cpp
  DEPS encircle::stereo_projector_core encircle::test_common)

encircle_add_test(NAME test_stereo_projector_component SOURCES test_stereo_projector_component.cpp
  DEPS encircle::stereo_projector_component encircle::stereo_target_component encircle::test_harness)
