#include "encircle/runtime/diagnostic.hpp"

namespace encircle::runtime {
namespace {
std::string join(const std::vector<Diagnostic>& d) {
  std::string s;
  for (const auto& x : d) s += (s.empty() ? "" : "\n") + x.str();
  return s;
}
}  // namespace

ConfigurationError::ConfigurationError(std::vector<Diagnostic> d)
    : std::runtime_error(join(d)), diagnostics_(std::move(d)) {}

}  // namespace encircle::runtime
