#pragma once
// The rules of a valid camera model, written once (private to encircle::geometry): used by
// CameraModel::validate (field names: "camera.k: fx = k[0] = 0: ...") and by the camera_info
// YAML reader (key names and lines: "cal.yaml:4: camera_matrix: fx = data[0] = 0: ...").
#include <string>
#include <vector>

#include "encircle/geometry/camera_model.hpp"

namespace encircle::geometry::detail {

/// A field of CameraModel, in the order of the YAML keys.
enum class CameraField { kWidth, kHeight, kDistortion, kK, kR, kP };

/// One broken rule. Printed as
///   <field> = <value>: <rule>                    (index < 0, value given)
///   <field>: <rule>                              (index < 0, no value)
///   <field><element path>[i] = <value>: <rule>   (index ≥ 0, no label)
///   <field>: <label> = <element>[i] = <value>: <rule>   (index ≥ 0, a label such as "fx")
struct CameraProblem {
  CameraField field = CameraField::kK;
  int index = -1;
  std::string label;
  std::string value;
  std::string rule;
};

/// Every rule `c` breaks, in field order.
std::vector<CameraProblem> camera_problems(const CameraModel& c);

/// How one caller names a field: `prefix` is printed for the field ("camera.k" or
/// "camera_matrix"), `element` for a labelled element ("fx = k[0]" or "fx = data[0]"),
/// `element_path` between the prefix and an unlabelled element ("" → "camera.k[4]",
/// ".data" → "camera_matrix.data[4]").
struct FieldNames {
  std::string prefix;
  std::string element;
  std::string element_path;
};

/// One problem as text (without the scope or origin in front of the field).
std::string format_problem(const CameraProblem& p, const FieldNames& names);

/// A number as the messages print it (10 significant digits).
std::string format_number(double v);

}  // namespace encircle::geometry::detail
