# encircle::runtime — components, parameters, ports, clock, manifests, containers (lifecycle,
# executors, lockstep simulation time, status).
encircle_add_library(NAME runtime EXPORTED
  SOURCES src/diagnostic.cpp src/params.cpp src/clock.cpp src/log.cpp src/context.cpp
          src/manifest.cpp src/overrides.cpp src/lockstep.cpp src/clock_master.cpp
          src/lockstep_client.cpp src/container.cpp
  PUBLIC_DEPS encircle::dds fmt::fmt Threads::Threads
  PRIVATE_DEPS yaml-cpp spdlog::spdlog nlohmann_json::nlohmann_json)
