# goto_controller: seed 001 §5 — potential-field go-to-goal with the unicycle inversion (and the
# rotate-translate-rotate variant of §12). The core knows no DDS.
encircle_add_library(NAME goto_controller_core
  SOURCES src/goto_controller.cpp
  PUBLIC_DEPS encircle::core)

encircle_add_component(NAME goto_controller SOURCES src/goto_controller_component.cpp
  DEPS encircle::goto_controller_core)
