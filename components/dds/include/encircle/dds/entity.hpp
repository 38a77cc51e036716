#pragma once
/// @file
/// RAII owner of one Cyclone entity handle (participant, topic, reader, writer, waitset,
/// condition). Move-only; deleting it deletes the entity and its children.
#include <dds/dds.h>

#include <utility>

namespace encircle::dds {

/// Exactly one owner per dds_entity_t; the destructor calls dds_delete.
class Entity {
 public:
  Entity() = default;
  explicit Entity(dds_entity_t h) : h_(h) {}
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& o) noexcept : h_(std::exchange(o.h_, 0)) {}
  Entity& operator=(Entity&& o) noexcept {
    if (this != &o) {
      reset();
      h_ = std::exchange(o.h_, 0);
    }
    return *this;
  }
  ~Entity() { reset(); }

  dds_entity_t get() const { return h_; }
  explicit operator bool() const { return h_ > 0; }
  /// Deletes the entity now (children first, by Cyclone's rules).
  void reset() {
    if (h_ > 0) dds_delete(h_);
    h_ = 0;
  }
  /// Gives up ownership without deleting.
  dds_entity_t release() { return std::exchange(h_, 0); }

 private:
  dds_entity_t h_ = 0;
};

}  // namespace encircle::dds
