#include "encircle/geometry/ar_tag.hpp"

#include <cmath>
#include <map>
#include <sstream>
#include <string>

#include "encircle/core/check.hpp"

namespace encircle::geometry {
namespace {

std::string number(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace

std::vector<ArTag> default_ar_tags() {
  const auto make = [](int id, double x, double y, double h) {
    ArTag t;
    t.id = id;
    t.x_m = x;
    t.y_m = y;
    t.centre_height_m = h;
    return t;
  };
  return {make(0, 0.55, 0.50, 0.30), make(1, 0.95, 0.70, 0.65), make(2, 1.35, 0.50, 0.35),
          make(3, 0.95, 0.35, 0.14)};
}

std::vector<ArTag> ar_tags_from_rows(const std::vector<std::vector<double>>& rows) {
  if (rows.empty()) return default_ar_tags();
  static const char* const kColumns[] = {"id",      "x_m",   "y_m", "centre_height_m",
                                         "yaw_deg", "side_m"};
  std::vector<ArTag> out;
  std::map<int, std::size_t> row_of_id;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    const std::string row = "tag row " + std::to_string(i) + ": ";
    if (r.size() != 6) {
      throw InvalidArgument(row +
                            "expected 6 numbers [id, x_m, y_m, centre_height_m, yaw_deg, side_m], "
                            "found " +
                            std::to_string(r.size()));
    }
    for (std::size_t j = 0; j < 6; ++j) {
      if (!std::isfinite(r[j]))
        throw InvalidArgument(row + kColumns[j] + " = " + number(r[j]) + ": must be finite");
    }
    if (!(r[5] > 0.0)) throw InvalidArgument(row + "side_m = " + number(r[5]) + ": must be > 0");
    if (r[0] < 0.0 || r[0] != std::floor(r[0]) || r[0] > 1e6)
      throw InvalidArgument(row + "id = " + number(r[0]) + ": must be a whole number >= 0");
    const int id = static_cast<int>(r[0]);
    if (const auto [it, fresh] = row_of_id.emplace(id, i); !fresh) {
      throw InvalidArgument("tag rows " + std::to_string(it->second) + " and " + std::to_string(i) +
                            ": both have id " + std::to_string(id));
    }
    out.push_back({id, r[1], r[2], r[3], deg_to_rad(r[4]), r[5]});
  }
  return out;
}

}  // namespace encircle::geometry
