#pragma once
/// @file
/// Every topic type of encircle with C++ names: ROS 2 mirrors in encircle::ros_msg, project types
/// in encircle::msg. These are the idlc C structs; convert at the component edge (convert.hpp,
/// eigen.hpp) so domain code never handles char* or _buffer/_length/_release.
#include <string>
#include <string_view>
#include <vector>

#include "encircle/dds/type_support.hpp"
#include "encircle/idl/builtin_interfaces.h"
#include "encircle/idl/encircle.h"
#include "encircle/idl/geometry_msgs.h"
#include "encircle/idl/nav_msgs.h"
#include "encircle/idl/rosgraph_msgs.h"
#include "encircle/idl/sensor_msgs.h"
#include "encircle/idl/std_msgs.h"

namespace encircle::ros_msg {
using Time = builtin_interfaces_msg_dds__Time_;
using DurationMsg = builtin_interfaces_msg_dds__Duration_;
using Header = std_msgs_msg_dds__Header_;
using Point = geometry_msgs_msg_dds__Point_;
using Vector3 = geometry_msgs_msg_dds__Vector3_;
using Quaternion = geometry_msgs_msg_dds__Quaternion_;
using Pose = geometry_msgs_msg_dds__Pose_;
using PoseStamped = geometry_msgs_msg_dds__PoseStamped_;
using PoseWithCovariance = geometry_msgs_msg_dds__PoseWithCovariance_;
using PoseWithCovarianceStamped = geometry_msgs_msg_dds__PoseWithCovarianceStamped_;
using Twist = geometry_msgs_msg_dds__Twist_;
using TwistStamped = geometry_msgs_msg_dds__TwistStamped_;
using TwistWithCovariance = geometry_msgs_msg_dds__TwistWithCovariance_;
using Odometry = nav_msgs_msg_dds__Odometry_;
using CompressedImage = sensor_msgs_msg_dds__CompressedImage_;
using CameraInfo = sensor_msgs_msg_dds__CameraInfo_;
using RegionOfInterest = sensor_msgs_msg_dds__RegionOfInterest_;
using Clock = rosgraph_msgs_msg_dds__Clock_;
}  // namespace encircle::ros_msg

namespace encircle::msg {
using Header = encircle_msg_Header;
using CameraFrame = encircle_msg_CameraFrame;
using FrameSet = encircle_msg_FrameSet;
using Feature = encircle_msg_Feature;
using FeatureTracks = encircle_msg_FeatureTracks;
using MarkerCorners = encircle_msg_MarkerCorners;
using TrackSet = encircle_msg_TrackSet;
using TrackFrameSet = encircle_msg_TrackFrameSet;
using MapPoint = encircle_msg_MapPoint;
using MapPoints = encircle_msg_MapPoints;
using DynamicPoints = encircle_msg_DynamicPoints;
using TargetEstimate = encircle_msg_TargetEstimate;
using CameraSlamState = encircle_msg_CameraSlamState;
using SlamStatus = encircle_msg_SlamStatus;
using StereoTarget = encircle_msg_StereoTarget;
using StereoObservation = encircle_msg_StereoObservation;
using StereoObservations = encircle_msg_StereoObservations;
using StereoTargets = encircle_msg_StereoTargets;
using PanCommand = encircle_msg_PanCommand;
using PanState = encircle_msg_PanState;
using BaseState = encircle_msg_BaseState;
using OrbitState = encircle_msg_OrbitState;
using Counter = encircle_msg_Counter;
using ComponentStatus = encircle_msg_ComponentStatus;
using RobotTruth = encircle_msg_RobotTruth;
using GroundTruth = encircle_msg_GroundTruth;
using FrameTruth = encircle_msg_FrameTruth;
using ClockAck = encircle_msg_ClockAck;
using TopicCount = encircle_msg_TopicCount;
using LockstepTick = encircle_msg_LockstepTick;
}  // namespace encircle::msg

ENCIRCLE_DDS_TYPE(builtin_interfaces_msg_dds__Time_)
ENCIRCLE_DDS_TYPE(builtin_interfaces_msg_dds__Duration_)
ENCIRCLE_DDS_TYPE(std_msgs_msg_dds__Header_)
ENCIRCLE_DDS_TYPE(geometry_msgs_msg_dds__Point_)
ENCIRCLE_DDS_TYPE(geometry_msgs_msg_dds__Vector3_)
ENCIRCLE_DDS_TYPE(geometry_msgs_msg_dds__Quaternion_)
ENCIRCLE_DDS_TYPE(geometry_msgs_msg_dds__Pose_)
ENCIRCLE_DDS_TYPE(geometry_msgs_msg_dds__PoseStamped_)
ENCIRCLE_DDS_TYPE(geometry_msgs_msg_dds__PoseWithCovariance_)
ENCIRCLE_DDS_TYPE(geometry_msgs_msg_dds__PoseWithCovarianceStamped_)
ENCIRCLE_DDS_TYPE(geometry_msgs_msg_dds__Twist_)
ENCIRCLE_DDS_TYPE(geometry_msgs_msg_dds__TwistStamped_)
ENCIRCLE_DDS_TYPE(geometry_msgs_msg_dds__TwistWithCovariance_)
ENCIRCLE_DDS_TYPE(nav_msgs_msg_dds__Odometry_)
ENCIRCLE_DDS_TYPE(sensor_msgs_msg_dds__CompressedImage_)
ENCIRCLE_DDS_TYPE(sensor_msgs_msg_dds__CameraInfo_)
ENCIRCLE_DDS_TYPE(sensor_msgs_msg_dds__RegionOfInterest_)
ENCIRCLE_DDS_TYPE(rosgraph_msgs_msg_dds__Clock_)
ENCIRCLE_DDS_TYPE(encircle_msg_Header)
ENCIRCLE_DDS_TYPE(encircle_msg_CameraFrame)
ENCIRCLE_DDS_TYPE(encircle_msg_FrameSet)
ENCIRCLE_DDS_TYPE(encircle_msg_Feature)
ENCIRCLE_DDS_TYPE(encircle_msg_FeatureTracks)
ENCIRCLE_DDS_TYPE(encircle_msg_MarkerCorners)
ENCIRCLE_DDS_TYPE(encircle_msg_TrackSet)
ENCIRCLE_DDS_TYPE(encircle_msg_TrackFrameSet)
ENCIRCLE_DDS_TYPE(encircle_msg_MapPoint)
ENCIRCLE_DDS_TYPE(encircle_msg_MapPoints)
ENCIRCLE_DDS_TYPE(encircle_msg_DynamicPoints)
ENCIRCLE_DDS_TYPE(encircle_msg_TargetEstimate)
ENCIRCLE_DDS_TYPE(encircle_msg_CameraSlamState)
ENCIRCLE_DDS_TYPE(encircle_msg_SlamStatus)
ENCIRCLE_DDS_TYPE(encircle_msg_StereoTarget)
ENCIRCLE_DDS_TYPE(encircle_msg_StereoObservation)
ENCIRCLE_DDS_TYPE(encircle_msg_StereoObservations)
ENCIRCLE_DDS_TYPE(encircle_msg_StereoTargets)
ENCIRCLE_DDS_TYPE(encircle_msg_PanCommand)
ENCIRCLE_DDS_TYPE(encircle_msg_PanState)
ENCIRCLE_DDS_TYPE(encircle_msg_BaseState)
ENCIRCLE_DDS_TYPE(encircle_msg_OrbitState)
ENCIRCLE_DDS_TYPE(encircle_msg_Counter)
ENCIRCLE_DDS_TYPE(encircle_msg_ComponentStatus)
ENCIRCLE_DDS_TYPE(encircle_msg_RobotTruth)
ENCIRCLE_DDS_TYPE(encircle_msg_GroundTruth)
ENCIRCLE_DDS_TYPE(encircle_msg_FrameTruth)
ENCIRCLE_DDS_TYPE(encircle_msg_ClockAck)
ENCIRCLE_DDS_TYPE(encircle_msg_TopicCount)
ENCIRCLE_DDS_TYPE(encircle_msg_LockstepTick)

namespace encircle::dds {
/// Descriptor of a project type by its DDS type name ("sensor_msgs::msg::dds_::CompressedImage_"),
/// nullptr when unknown. Used by generic tools (record, play, echo).
const dds_topic_descriptor_t* descriptor_by_type_name(std::string_view type_name);
/// All project types' DDS names.
std::vector<std::string> all_type_names();
}  // namespace encircle::dds
