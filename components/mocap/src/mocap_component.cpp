// mocap component: OptiTrack Motive rigid bodies over NatNet as world poses (seed 001 §4: motion
// capture gives the robot's pose; also a ground-truth source for the SFU set-up).
//   writes rt/<body>/pose (or the configured topic)   geometry_msgs/PoseStamped (state), per body
// A worker thread owns the NatNet client: it receives a frame, converts each configured body
// (up axis, body → camera offset), stamps it with the frame's mid-exposure time on this host's
// clock and publishes at once (no queue between packet and pose). The executor's timer copies the
// worker's counts into the status. Bad packets and bodies are counted by name and skipped.
#include <atomic>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "encircle/core/check.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/mocap/mocap_frames.hpp"
#include "encircle/mocap/natnet_client.hpp"
#include "encircle/runtime/registry.hpp"

namespace encircle::mocap {
namespace {

struct Params {
  std::string server_address = "127.0.0.1";
  int command_port = natnet::kDefaultCommandPort;
  std::string multicast_group;
  int data_port = natnet::kDefaultDataPort;
  std::string local_address = "0.0.0.0";
  std::vector<std::string> bodies;
  std::vector<std::string> topics;
  std::vector<std::vector<double>> offsets;
  std::string up_axis = "y";
  std::string frame_id = "world";
  std::string message = "pose_stamped";
  double position_stddev_m = 0.001;
  double orientation_stddev_rad = 0.01;
  bool publish_untracked = false;
  double connect_retry_s = 1.0;
  double keepalive_period_s = 1.0;
  double server_timeout_s = 3.0;
  double clock_window_s = 5.0;
  double status_period_s = 0.5;

  std::string topic(std::size_t i) const {
    return i < topics.size() ? topics[i] : "rt/" + bodies[i] + "/pose";
  }

  NatNetClientOptions client() const {
    NatNetClientOptions o;
    o.server_address = server_address;
    o.command_port = command_port;
    o.multicast_group = multicast_group;
    o.data_port = data_port;
    o.local_address = local_address;
    o.connect_retry = seconds_to_duration(connect_retry_s);
    o.keepalive_period = seconds_to_duration(keepalive_period_s);
    o.server_timeout = seconds_to_duration(server_timeout_s);
    o.modeldef_retry = o.connect_retry;
    return o;
  }

  void validate() const {
    OptionChecker c("mocap");
    c.require(!bodies.empty(), "bodies", "must name at least one Motive rigid body");
    c.require(
        topics.empty() || topics.size() == bodies.size(), "topics",
        "must be empty (rt/<body>/pose) or give one topic per body",
        std::to_string(topics.size()) + " topics for " + std::to_string(bodies.size()) + " bodies");
    c.require(offsets.empty() || offsets.size() == bodies.size(), "offsets",
              "must be empty or give one [x, y, z, roll, pitch, yaw] per body");
    std::string bad_offsets;
    for (std::size_t i = 0; i < offsets.size(); ++i) {
      if (offsets[i].size() != 6)
        bad_offsets += (bad_offsets.empty() ? "" : ", ") + std::to_string(i);
    }
    c.require(bad_offsets.empty(), "offsets",
              "each entry is [x_m, y_m, z_m, roll_rad, pitch_rad, yaw_rad]",
              "not entry " + bad_offsets);
    std::string repeated;
    for (std::size_t i = 0; i < bodies.size(); ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        if (bodies[i] == bodies[j]) {
          repeated += (repeated.empty() ? "'" : ", '") + bodies[i] + "'";
          break;
        }
      }
    }
    c.require(repeated.empty(), "bodies", "no body may be listed twice", "repeated: " + repeated);
    c.gt("clock_window_s", clock_window_s, 0.0);
    c.ge("position_stddev_m", position_stddev_m, 0.0);
    c.ge("orientation_stddev_rad", orientation_stddev_rad, 0.0);
    c.gt("status_period_s", status_period_s, 0.0);
    c.nested([&] { client().validate(); });  // the ports and the NatNet periods
    c.throw_if_any();
  }
};

struct BodyOut {
  std::string name;
  Eigen::Isometry3d T_body_camera = Eigen::Isometry3d::Identity();
  runtime::Publisher<ros_msg::PoseStamped>* pub = nullptr;
  runtime::Publisher<ros_msg::PoseWithCovarianceStamped>* pub_cov = nullptr;
};

class MocapComponent : public runtime::Component {
 public:
  using Options = Params;

  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc(
        "OptiTrack NatNet client (Motive, NatNet 3.x/4.x over UDP): configured rigid bodies as "
        "world "
        "PoseStamped, Motive's up axis converted to z-up, a body -> camera offset applied, stamped "
        "with "
        "the frame's exposure time on this host's clock");
    d.param("server_address", &Params::server_address, "", "Motive host (IPv4 address or name)");
    d.param("command_port", &Params::command_port, "", "Motive command port");
    d.param("multicast_group", &Params::multicast_group, "",
            "multicast group to join for frames (empty: unicast, frames come back to the command "
            "socket)");
    d.param("data_port", &Params::data_port, "", "multicast data port");
    d.param("local_address", &Params::local_address, "",
            "local interface address to bind / join on");
    d.param("bodies", &Params::bodies, "", "Motive rigid-body names to publish").required();
    d.param("topics", &Params::topics, "", "pose topic per body (default rt/<body>/pose)");
    d.param(
        "offsets", &Params::offsets, "m, rad",
        "per body T_body_camera as [x, y, z, roll, pitch, yaw] in the z-up body frame (hand-eye; "
        "default identity)");
    d.param("up_axis", &Params::up_axis, "", "Motive's streaming up axis").choices({"y", "z"});
    d.param("frame_id", &Params::frame_id, "", "header.frame_id of the poses");
    d.param(
         "message", &Params::message, "",
         "pose_stamped (geometry_msgs/PoseStamped), or pose_with_covariance "
         "(PoseWithCovarianceStamped: what "
         "orbit_controller and metrics read on rt/<robot>/pose, so mocap can be the pose source)")
        .choices({"pose_stamped", "pose_with_covariance"});
    d.param("position_stddev_m", &Params::position_stddev_m, "m",
            "position standard deviation in the covariance (pose_with_covariance)");
    d.param("orientation_stddev_rad", &Params::orientation_stddev_rad, "rad",
            "orientation standard deviation in the covariance (pose_with_covariance)");
    d.param("publish_untracked", &Params::publish_untracked, "",
            "also publish bodies Motive marks as not tracked in a frame (their last solved pose)");
    d.param("connect_retry_s", &Params::connect_retry_s, "s",
            "CONNECT / REQUEST_MODELDEF repeat period");
    d.param("keepalive_period_s", &Params::keepalive_period_s, "s", "unicast KEEPALIVE period");
    d.param("server_timeout_s", &Params::server_timeout_s, "s",
            "a server silent this long is reconnected");
    d.param("clock_window_s", &Params::clock_window_s, "s",
            "window of the minimum filter mapping server time to this host's clock");
    d.param("status_period_s", &Params::status_period_s, "s",
            "period of the status counters' update");
    d.ports([](const Options& o, runtime::PortSet& p) {
      for (std::size_t i = 0; i < o.bodies.size(); ++i) {
        if (o.message == "pose_with_covariance") {
          p.writes<ros_msg::PoseWithCovarianceStamped>("pose_" + o.bodies[i], o.topic(i), "state",
                                                       "world pose of rigid body " + o.bodies[i]);
        } else {
          p.writes<ros_msg::PoseStamped>("pose_" + o.bodies[i], o.topic(i), "state",
                                         "world pose of rigid body " + o.bodies[i]);
        }
      }
    });
  }

  explicit MocapComponent(runtime::Context& ctx) : ctx_(ctx), o_(ctx.options<Options>()) {
    if (ctx.clock().simulated()) {
      throw InvalidArgument(
          "mocap: reads a real NatNet server and needs the wall clock (not lockstep)");
    }
    up_ = *parse_up_axis(o_.up_axis);
    for (std::size_t i = 0; i < o_.bodies.size(); ++i) {
      BodyOut b;
      b.name = o_.bodies[i];
      if (i < o_.offsets.size()) {
        const auto& v = o_.offsets[i];
        b.T_body_camera = offset_transform({v[0], v[1], v[2]}, {v[3], v[4], v[5]});
      }
      if (o_.message == "pose_with_covariance") {
        b.pub_cov = &ctx.publisher<ros_msg::PoseWithCovarianceStamped>("pose_" + o_.bodies[i]);
      } else {
        b.pub = &ctx.publisher<ros_msg::PoseStamped>("pose_" + o_.bodies[i]);
      }
      bodies_.push_back(std::move(b));
    }
    ctx.every(
        seconds_to_duration(o_.status_period_s), [this] { report(); }, "status");
  }

  ~MocapComponent() override { stop_worker(); }

  void on_activate() override {
    client_ = std::make_unique<NatNetClient>(o_.client(), [this] { return ctx_.clock().now(); });
    ctx_.log().info("NatNet client {} -> {}:{} ({})", client_->local().str(), o_.server_address,
                    o_.command_port,
                    o_.multicast_group.empty() ? "unicast" : "multicast " + o_.multicast_group);
    running_ = true;
    worker_ = std::thread([this] { run(); });
  }
  void on_deactivate() override {
    stop_worker();
    report();
  }

 private:
  void stop_worker() {
    running_ = false;
    if (worker_.joinable()) worker_.join();
  }

  void run() {
    ServerClockMapper clock(seconds_to_duration(o_.clock_window_s));
    while (running_) {
      // Nothing may escape this thread (std::terminate would take the host's other components
      // down with it): an exception from the client or a publish is counted as worker.exceptions,
      // its text goes to the log through report() on the component's thread, and the loop goes
      // on after a pause so that a fault that repeats does not spin.
      try {
        auto frames = client_->poll(std::chrono::milliseconds(100));
        if (frames.empty()) continue;
        const auto st = client_->stats();
        const std::uint64_t hz = st.server ? st.server->clock_frequency_hz : 0;
        for (auto& rf : frames) publish(rf, st, clock.map(rf.frame, hz, rf.received));
      } catch (const std::exception& e) {
        worker_fault(e.what());
      } catch (...) {
        worker_fault("a non-standard exception");
      }
    }
  }

  void worker_fault(const std::string& what) {
    {
      std::lock_guard lock(mu_);
      ++worker_counts_["worker.exceptions"];
      worker_error_ = what;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }

  void publish(const ReceivedFrame& rf, const NatNetClientStats& st, Time stamp) {
    std::map<std::string, std::uint64_t> counts;
    for (const auto& sample : rf.frame.rigid_bodies) {
      auto name_it = st.body_names.find(sample.id);
      if (name_it == st.body_names.end()) {
        ++counts["body.unnamed"];  // no MODELDEF yet, or Motive added a body since
        continue;
      }
      BodyOut* out = nullptr;
      for (auto& b : bodies_) out = b.name == name_it->second ? &b : out;
      if (out == nullptr) {
        ++counts["body.not_configured"];
        continue;
      }
      auto body = body_pose_in_world(sample, up_, o_.publish_untracked);
      if (!body.T_world_body) {
        ++counts["body." + std::string(rejection_name(body.rejection))];
        continue;
      }
      const Eigen::Isometry3d T_world_camera = *body.T_world_body * out->T_body_camera;
      const auto pose = dds::to_pose(T_world_camera);
      if (out->pub != nullptr) {
        dds::Sample<ros_msg::PoseStamped> s;
        dds::fill_header(s->header, stamp, o_.frame_id);
        s->pose = pose;
        out->pub->publish(*s);
      } else {
        dds::Sample<ros_msg::PoseWithCovarianceStamped> s;
        dds::fill_header(s->header, stamp, o_.frame_id);
        s->pose.pose = pose;
        // row-major 6x6 over (x, y, z, rot x, rot y, rot z), diagonal
        const double pv = o_.position_stddev_m * o_.position_stddev_m;
        const double ov = o_.orientation_stddev_rad * o_.orientation_stddev_rad;
        for (int k = 0; k < 6; ++k) s->pose.covariance[k * 7] = k < 3 ? pv : ov;
        out->pub_cov->publish(*s);
      }
      ++counts["poses"];
      ++counts["poses." + out->name];
    }
    std::lock_guard lock(mu_);
    for (const auto& [k, v] : counts) worker_counts_[k] += v;
    last_stamp_ = stamp;
  }

  void report() {
    if (!client_) return;
    const auto st = client_->stats();
    ctx_.counter("datagrams") = static_cast<double>(st.datagrams);
    ctx_.counter("frames") = static_cast<double>(st.frames);
    ctx_.counter("server_infos") = static_cast<double>(st.server_infos);
    ctx_.counter("model_defs") = static_cast<double>(st.model_defs);
    ctx_.counter("reconnects") = static_cast<double>(st.reconnects);
    ctx_.counter("send_failures") = static_cast<double>(st.send_failures);
    ctx_.counter("connected") = st.connected ? 1.0 : 0.0;
    ctx_.counter("modeldef_bodies") = static_cast<double>(st.body_names.size());
    if (st.server) {
      ctx_.counter("server_natnet_major") = st.server->natnet_version.major;
      ctx_.counter("server_natnet_minor") = st.server->natnet_version.minor;
    }
    for (const auto& [k, v] : st.rejected) ctx_.counter("rejected." + k) = static_cast<double>(v);
    std::string worker_error;
    {
      std::lock_guard lock(mu_);
      for (const auto& [k, v] : worker_counts_) ctx_.counter(k) = static_cast<double>(v);
      worker_error.swap(worker_error_);
    }
    if (!worker_error.empty()) ctx_.log().error("NatNet worker thread: {}", worker_error);
    if (st.connected && !was_connected_) {
      ctx_.log().info("connected to {} (NatNet {}, server {} {})", o_.server_address,
                      st.server->natnet_version.str(), st.server->app_name,
                      st.server->app_version.str());
    }
    if (!st.connected && was_connected_)
      ctx_.log().warn("lost the NatNet server: {}", st.last_error);
    was_connected_ = st.connected;
    if (st.last_error != last_error_logged_ && !st.last_error.empty()) {
      ctx_.log().warn("natnet: {}", st.last_error);
      last_error_logged_ = st.last_error;
    }
    for (const auto& b : bodies_) {
      bool known = false;
      for (const auto& [id, name] : st.body_names) known = known || name == b.name;
      if (st.model_defs > 0 && !known && !warned_missing_.contains(b.name)) {
        ctx_.log().warn(
            "rigid body '{}' is not in Motive's model list: no pose will be published for it",
            b.name);
        warned_missing_[b.name] = true;
      }
    }
  }

  runtime::Context& ctx_;
  const Params& o_;
  UpAxis up_ = UpAxis::kY;
  std::vector<BodyOut> bodies_;
  std::unique_ptr<NatNetClient> client_;
  std::atomic<bool> running_{false};
  std::thread worker_;
  std::mutex mu_;
  std::map<std::string, std::uint64_t> worker_counts_;  // guarded by mu_
  std::string worker_error_;                            // guarded by mu_: last, not yet logged
  Time last_stamp_{0};                                  // guarded by mu_
  bool was_connected_ = false;
  std::string last_error_logged_;
  std::map<std::string, bool> warned_missing_;
};

}  // namespace
}  // namespace encircle::mocap

ENCIRCLE_REGISTER_COMPONENT(mocap, encircle::mocap::MocapComponent)
