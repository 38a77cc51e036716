#include "encircle/dds/msg.hpp"
#include "encircle/dds/type_names.hpp"

#include <array>

namespace encircle::dds {
namespace {
const std::array<const dds_topic_descriptor_t*, 48> kAll = {
    &builtin_interfaces_msg_dds__Time__desc, &builtin_interfaces_msg_dds__Duration__desc,
    &std_msgs_msg_dds__Header__desc, &geometry_msgs_msg_dds__Point__desc,
    &geometry_msgs_msg_dds__Vector3__desc, &geometry_msgs_msg_dds__Quaternion__desc,
    &geometry_msgs_msg_dds__Pose__desc, &geometry_msgs_msg_dds__PoseStamped__desc,
    &geometry_msgs_msg_dds__PoseWithCovariance__desc, &geometry_msgs_msg_dds__PoseWithCovarianceStamped__desc,
    &geometry_msgs_msg_dds__Twist__desc, &geometry_msgs_msg_dds__TwistStamped__desc,
    &geometry_msgs_msg_dds__TwistWithCovariance__desc, &nav_msgs_msg_dds__Odometry__desc,
    &sensor_msgs_msg_dds__CompressedImage__desc, &sensor_msgs_msg_dds__CameraInfo__desc,
    &sensor_msgs_msg_dds__RegionOfInterest__desc, &rosgraph_msgs_msg_dds__Clock__desc,
    &encircle_msg_Header_desc, &encircle_msg_CameraFrame_desc, &encircle_msg_FrameSet_desc,
    &encircle_msg_Feature_desc, &encircle_msg_FeatureTracks_desc,
    &encircle_msg_MarkerCorners_desc, &encircle_msg_TrackSet_desc, &encircle_msg_TrackFrameSet_desc, &encircle_msg_MapPoint_desc,
    &encircle_msg_MapPoints_desc, &encircle_msg_DynamicPoints_desc, &encircle_msg_TargetEstimate_desc,
    &encircle_msg_CameraSlamState_desc, &encircle_msg_SlamStatus_desc, &encircle_msg_StereoTarget_desc,
    &encircle_msg_StereoObservation_desc, &encircle_msg_StereoObservations_desc, &encircle_msg_StereoTargets_desc,
    &encircle_msg_PanCommand_desc, &encircle_msg_PanState_desc, &encircle_msg_BaseState_desc, &encircle_msg_OrbitState_desc, &encircle_msg_Counter_desc,
    &encircle_msg_ComponentStatus_desc, &encircle_msg_RobotTruth_desc, &encircle_msg_GroundTruth_desc,
    &encircle_msg_FrameTruth_desc, &encircle_msg_ClockAck_desc, &encircle_msg_TopicCount_desc,
    &encircle_msg_LockstepTick_desc};
}  // namespace

const dds_topic_descriptor_t* descriptor_by_type_name(std::string_view type_name) {
  for (const auto* d : kAll) {
    if (type_name == d->m_typename) return d;
  }
  return nullptr;
}

std::vector<std::string> all_type_names() {
  std::vector<std::string> out;
  for (const auto* d : kAll) out.emplace_back(d->m_typename);
  return out;
}

std::optional<std::string> resolve_type_name(std::string_view name) {
  if (descriptor_by_type_name(name)) return std::string(name);
  std::string s(name);
  if (s.rfind("::", 0) == 0) s = s.substr(2);
  if (descriptor_by_type_name(s)) return s;
  // ROS spelling: pkg/msg/Name -> pkg::msg::dds_::Name_ (ROS mirrors) or encircle::msg::Name
  const auto a = s.find('/');
  const auto b = a == std::string::npos ? std::string::npos : s.find('/', a + 1);
  if (a != std::string::npos && b != std::string::npos && s.find('/', b + 1) == std::string::npos) {
    const std::string pkg = s.substr(0, a), kind = s.substr(a + 1, b - a - 1), leaf = s.substr(b + 1);
    for (const auto& cand : {pkg + "::" + kind + "::dds_::" + leaf + "_", pkg + "::" + kind + "::" + leaf}) {
      if (descriptor_by_type_name(cand)) return cand;
    }
    return std::nullopt;
  }
  // A bare name: unique match of the last scope component, with or without the trailing '_'.
  std::optional<std::string> found;
  for (const auto* d : kAll) {
    std::string_view full = d->m_typename;
    const auto at = full.rfind("::");
    std::string_view leaf = at == std::string_view::npos ? full : full.substr(at + 2);
    if (leaf == s || (leaf.size() == s.size() + 1 && leaf.back() == '_' && leaf.substr(0, s.size()) == s)) {
      if (found) return std::nullopt;  // ambiguous (encircle::msg::Header vs std_msgs Header_)
      found = std::string(full);
    }
  }
  return found;
}

}  // namespace encircle::dds
