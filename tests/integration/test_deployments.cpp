// Every manifest in deployment/ validates against the components linked into encircle, and the
// shipped QoS profiles and Cyclone config are the ones it uses.
#include <gtest/gtest.h>

#include <filesystem>

#include "encircle/runtime/manifest.hpp"
#include "encircle/runtime/registry.hpp"

using namespace encircle::runtime;

TEST(ShippedManifests, EveryManifestValidates) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(std::string(ENCIRCLE_SOURCE_DIR) + "/deployment")) {
    if (e.path().extension() != ".yaml") continue;
    SCOPED_TRACE(e.path().string());
    try {
      const auto d = validate(load_manifest(e.path().string()), component_registry());
      EXPECT_FALSE(d.manifest.hosts.empty());
      // Tests and CI must never leave loopback: shipped simulation manifests use the default
      // (loopback) Cyclone config.
      if (e.path().filename().string().rfind("sim-", 0) == 0) {
        EXPECT_NE(d.manifest.dds_config.find("cyclonedds-loopback.xml"), std::string::npos) << d.manifest.dds_config;
      }
    } catch (const ConfigurationError& err) {
      ADD_FAILURE() << err.what();
    }
    ++n;
  }
  EXPECT_GE(n, 3);
}

TEST(ShippedManifests, EveryComponentTypeDocumentsItsParameters) {
  const auto& reg = component_registry();
  EXPECT_GE(reg.types().size(), 5u);
  for (const auto& [name, t] : reg.types()) {
    EXPECT_FALSE(t.doc.empty()) << name;
    for (const auto& p : t.describe()) EXPECT_FALSE(p.doc.empty()) << name << "." << p.name;
  }
}
