#pragma once
// The one XML text/attribute escaper of the security library: the governance and permissions
// documents (policy.cpp) and the Cyclone <Security> configuration (store.cpp) both escape with it.
// The five predefined XML entities only (&apos;, not &#39;), which every XML parser knows.
#include <string>

namespace encircle::security::detail {

inline std::string xml_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace encircle::security::detail
