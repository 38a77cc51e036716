#include "encircle/security/cyclone_log.hpp"

#include <dds/dds.h>

#include <mutex>

namespace encircle::security {
namespace {

std::mutex g_mu;
std::function<void(const std::string&)> g_sink;
std::string g_partial;  // Cyclone may write one line in pieces

void on_log(void*, const dds_log_data_t* d) {
  std::lock_guard lk(g_mu);
  if (!g_sink) return;
  g_partial.append(d->message, d->size);
  std::size_t nl;
  while ((nl = g_partial.find('\n')) != std::string::npos) {
    std::string line = g_partial.substr(0, nl);
    g_partial.erase(0, nl + 1);
    if (!line.empty()) g_sink(line);
  }
}

}  // namespace

void forward_cyclone_log(std::function<void(const std::string&)> sink) {
  std::lock_guard lk(g_mu);
  g_sink = std::move(sink);
  g_partial.clear();
  dds_set_log_sink(g_sink ? on_log : nullptr, nullptr);
}

}  // namespace encircle::security
