#pragma once
/// @file
/// Cyclone DDS's own log (its errors and warnings — what the security plugins say when they refuse
/// this participant's own certificate, key or signed documents) routed into the caller's log
/// instead of only stderr. Why a *remote* participant was refused Cyclone only traces (its
/// discovery category): participant_config()'s `refusal_trace` file.
#include <functional>
#include <string>

namespace encircle::security {

/// From now on every Cyclone log line (errors and warnings) goes to `sink` (one call per line,
/// trailing newline removed), on whichever thread Cyclone logs from; process-wide. An empty
/// function restores Cyclone's default (stderr).
void forward_cyclone_log(std::function<void(const std::string& line)> sink);

}  // namespace encircle::security
