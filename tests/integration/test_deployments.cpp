// Every manifest in deployment/ validates against the components linked into encircle, and the
// shipped QoS profiles and Cyclone config are the ones it uses.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>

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

// Two shipped systems on one domain would join each other's topics when both run on one machine
// or one LAN (a demo beside a real rig, two sweeps): each manifest has its own domain id.
TEST(ShippedManifests, EveryManifestHasItsOwnDomain) {
  std::map<int, std::string> owner;
  for (const auto& e : std::filesystem::directory_iterator(std::string(ENCIRCLE_SOURCE_DIR) + "/deployment")) {
    if (e.path().extension() != ".yaml") continue;
    const int domain = load_manifest(e.path().string()).domain;
    const auto [it, fresh] = owner.emplace(domain, e.path().filename().string());
    EXPECT_TRUE(fresh) << e.path().filename().string() << " uses domain " << domain << ", as "
                       << it->second << " does";
  }
  EXPECT_GE(owner.size(), 3u);
}

TEST(ShippedManifests, EveryComponentTypeDocumentsItsParameters) {
  const auto& reg = component_registry();
  EXPECT_GE(reg.types().size(), 5u);
  for (const auto& [name, t] : reg.types()) {
    EXPECT_FALSE(t.doc.empty()) << name;
    for (const auto& p : t.describe()) EXPECT_FALSE(p.doc.empty()) << name << "." << p.name;
  }
}
