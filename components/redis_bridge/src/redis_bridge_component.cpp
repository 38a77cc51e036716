// redis_bridge component: chosen topics mirrored to a Redis server and back (seed 000 §IV: the base
// station posts the robots' poses to a Redis server). Any project type: samples are encoded as JSON
// through the run-time type model (introspection, docs/json-encoding.md), not per-type code.
//   to_redis:   reads <topic>  -> SET <prefix><topic> <json>; XADD <prefix><topic>:stream MAXLEN ~
//   n from_redis: XREAD <prefix><topic>:stream -> writes <topic>
// Redis I/O runs on the mirror's worker thread; the DDS side never waits for the server. Values
// that do not parse as their type are counted and named on the status, and skipped.
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "encircle/core/check.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/owned_sample.hpp"
#include "encircle/dds/serialized.hpp"
#include "encircle/dds/type_names.hpp"
#include "encircle/introspection/cdr.hpp"
#include "encircle/introspection/json.hpp"
#include "encircle/introspection/type_registry.hpp"
#include "encircle/redis_bridge/mirror.hpp"
#include "encircle/runtime/registry.hpp"

namespace encircle::redis_bridge {
namespace {

struct BridgeTopic {
  std::string topic;
  std::string type;     ///< DDS type name (resolved)
  std::string profile;  ///< QoS profile of the port
};

/// host, port, stream_maxlen and queue_capacity bind straight into the mirror's options; the
/// periods are given in seconds and become its Durations in mirror().
struct Params {
  // Built by a constructor: value-initialising the aggregate made GCC 12 (-O3) warn that
  // core.redis.host "may be used uninitialized" (a false positive, -Werror).
  Params() : core() {}
  MirrorOptions core;
  std::string key_prefix = "encircle:";
  std::vector<BridgeTopic> to_redis;
  std::vector<BridgeTopic> from_redis;
  double connect_timeout_s = 1.0;
  double command_timeout_s = 1.0;
  double reconnect_period_s = 1.0;
  double poll_period_s = 0.02;
  double status_period_s = 0.5;

  std::string key(const std::string& topic) const { return key_prefix + topic; }

  MirrorOptions mirror() const {
    MirrorOptions m = core;
    m.redis.connect_timeout = seconds_to_duration(connect_timeout_s);
    m.redis.command_timeout = seconds_to_duration(command_timeout_s);
    m.reconnect_period = seconds_to_duration(reconnect_period_s);
    m.poll_period = seconds_to_duration(poll_period_s);
    return m;
  }

  void validate() const {
    OptionChecker c("redis_bridge");
    c.require(!to_redis.empty() || !from_redis.empty(), "to_redis",
              "give at least one topic in to_redis or from_redis");
    for (const auto& a : to_redis) {
      for (const auto& b : from_redis) {
        c.require(a.topic != b.topic, "from_redis",
                  "'" + a.topic + "' is also in to_redis: the bridge would echo its own values");
      }
    }
    c.gt("status_period_s", status_period_s, 0.0);
    c.nested([&] { mirror().validate(); });
    c.throw_if_any();
  }
};

/// Parses `[{topic: rt/r1/pose, type: geometry_msgs/msg/PoseStamped, profile: state}, ...]`.
void parse_topics(std::vector<BridgeTopic>& out, const runtime::ParamNode& n,
                  std::vector<runtime::Diagnostic>& errors, const std::string& name) {
  if (n.kind != runtime::ParamNode::Kind::kSequence) {
    errors.push_back(
        n.error("parameter '" + name + "': expected a list of {topic, type[, profile]}"));
    return;
  }
  out.clear();
  for (std::size_t i = 0; i < n.items.size(); ++i) {
    const auto& item = n.items[i];
    const std::string where = "parameter '" + name + "' entry " + std::to_string(i);
    if (item.kind != runtime::ParamNode::Kind::kMap) {
      errors.push_back(item.error(where + ": expected {topic: ..., type: ...[, profile: ...]}"));
      continue;
    }
    BridgeTopic t;
    t.profile = "state";
    bool ok = true;
    for (std::size_t k = 0; k < item.entries.size(); ++k) {
      const auto& [key, v] = item.entries[k];
      if (v.kind != runtime::ParamNode::Kind::kScalar) {
        errors.push_back(v.error(where + ": '" + key + "' must be a string"));
        ok = false;
      } else if (key == "topic") {
        t.topic = v.scalar;
      } else if (key == "type") {
        auto resolved = dds::resolve_type_name(v.scalar);
        if (!resolved) {
          errors.push_back(
              v.error(where + ": type '" + v.scalar +
                      "' is not an encircle type (give its DDS name, e.g. "
                      "geometry_msgs::msg::dds_::PoseStamped_, or geometry_msgs/msg/PoseStamped)"));
          ok = false;
        } else {
          t.type = *resolved;
        }
      } else if (key == "profile") {
        t.profile = v.scalar;
      } else {
        errors.push_back(
            v.error(where + ": unknown key '" + key + "' (keys: topic, type, profile)"));
        ok = false;
      }
    }
    if (t.topic.empty() || (t.type.empty() && ok)) {
      errors.push_back(item.error(where + ": needs both topic and type"));
      ok = false;
    }
    if (ok) out.push_back(std::move(t));
  }
}

std::string format_topics(const std::vector<BridgeTopic>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) {
    s += (i ? ", " : "") + std::string("{topic: ") + v[i].topic + ", type: " + v[i].type + "}";
  }
  return s + "]";
}

class RedisBridgeComponent : public runtime::Component {
 public:
  using Options = Params;

  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc(
        "mirrors chosen topics (any project type, as JSON) to a Redis server — latest value per "
        "key and "
        "a capped stream per topic — and topics back from Redis streams; reconnects when the "
        "server "
        "restarts, bounded queue dropping the oldest");
    d.param("host", &Params::core, &MirrorOptions::redis, &RedisOptions::host, "",
            "Redis server address");
    d.param("port", &Params::core, &MirrorOptions::redis, &RedisOptions::port, "",
            "Redis server port");
    d.param("key_prefix", &Params::key_prefix, "",
            "prefix of every key: <prefix><topic>, <prefix><topic>:stream");
    d.custom(
        "to_redis", "list<{topic, type, profile}>",
        "topics written to Redis (type: DDS or ROS name)",
        [](Params& o, const runtime::ParamNode& n, std::vector<runtime::Diagnostic>& e) {
          parse_topics(o.to_redis, n, e, "to_redis");
        },
        [](const Params& o) { return format_topics(o.to_redis); });
    d.custom(
        "from_redis", "list<{topic, type, profile}>", "topics published from Redis streams",
        [](Params& o, const runtime::ParamNode& n, std::vector<runtime::Diagnostic>& e) {
          parse_topics(o.from_redis, n, e, "from_redis");
        },
        [](const Params& o) { return format_topics(o.from_redis); });
    d.param("stream_maxlen", &Params::core, &MirrorOptions::stream_maxlen, "1",
            "entries kept per stream (XADD MAXLEN ~)");
    d.param("queue_capacity", &Params::core, &MirrorOptions::queue_capacity, "1",
            "outbound values held while the server is away (oldest dropped beyond)");
    d.param("connect_timeout_s", &Params::connect_timeout_s, "s", "Redis connect timeout");
    d.param("command_timeout_s", &Params::command_timeout_s, "s", "Redis command timeout");
    d.param("reconnect_period_s", &Params::reconnect_period_s, "s",
            "retry period while the server is away");
    d.param("poll_period_s", &Params::poll_period_s, "s",
            "period of reading the from_redis streams");
    d.param("status_period_s", &Params::status_period_s, "s",
            "period of the status counters' update");
    d.ports([](const Options& o, runtime::PortSet& p) {
      for (std::size_t i = 0; i < o.to_redis.size(); ++i) {
        p.reads_type("to_redis_" + std::to_string(i), o.to_redis[i].topic,
                     dds::descriptor_by_type_name(o.to_redis[i].type), o.to_redis[i].profile,
                     "mirrored to Redis key " + o.key(o.to_redis[i].topic));
      }
      for (std::size_t i = 0; i < o.from_redis.size(); ++i) {
        p.writes_type("from_redis_" + std::to_string(i), o.from_redis[i].topic,
                      dds::descriptor_by_type_name(o.from_redis[i].type), o.from_redis[i].profile,
                      "published from Redis stream " + o.key(o.from_redis[i].topic) + ":stream");
      }
    });
  }

  explicit RedisBridgeComponent(runtime::Context& ctx) : ctx_(ctx), o_(ctx.options<Options>()) {
    const auto types =
        introspection::TypeRegistry::from_paths(introspection::TypeRegistry::default_paths());
    std::vector<std::string> out_keys, out_types, in_keys;
    for (const auto& t : o_.to_redis) {
      out_.push_back(types.at(t.type));
      out_keys.push_back(o_.key(t.topic));
      out_types.push_back(t.type);
    }
    for (const auto& t : o_.from_redis) {
      in_.push_back(types.at(t.type));
      in_keys.push_back(o_.key(t.topic));
    }
    mirror_ = std::make_unique<RedisMirror>(o_.mirror(), out_keys, out_types, in_keys,
                                            [this](const InboundValue& v) { inbound(v); });
    for (std::size_t i = 0; i < o_.to_redis.size(); ++i) {
      const std::string port = "to_redis_" + std::to_string(i);
      const auto* desc = ctx.port_descriptor(port);
      ctx.subscribe_untyped(
          port, [this, i, desc](const void* sample, const runtime::SampleMeta& meta) {
            const auto bytes = dds::serialize(desc, sample);
            mirror_->offer({i,
                            introspection::cdr_to_json(*out_[i], bytes)
                                .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace),
                            meta.source_timestamp.ns});
            ++ctx_.counter("to_redis." + o_.to_redis[i].topic);
          });
    }
    ctx.every(
        seconds_to_duration(o_.status_period_s), [this] { report(); }, "status");
  }

  ~RedisBridgeComponent() override { mirror_->stop(); }

  void on_activate() override {
    mirror_->start();
    ctx_.log().info("Redis {}:{}, {} topic(s) to Redis, {} from Redis", o_.core.redis.host,
                    o_.core.redis.port, o_.to_redis.size(), o_.from_redis.size());
  }
  void on_deactivate() override {
    mirror_->stop();
    report();
  }

 private:
  // Mirror worker thread: JSON -> CDR -> sample -> topic.
  void inbound(const InboundValue& v) {
    const auto& topic = o_.from_redis[v.key_index].topic;
    std::string problem, counter;
    try {
      const auto j = nlohmann::json::parse(v.json);
      const auto bytes = introspection::json_to_cdr(*in_[v.key_index], j);
      const auto* desc = ctx_.port_descriptor("from_redis_" + std::to_string(v.key_index));
      auto sample = dds::OwnedSample::from_cdr(desc, bytes);
      ctx_.publish_untyped("from_redis_" + std::to_string(v.key_index), sample.get());
      counter = "from_redis." + topic;
    } catch (const nlohmann::json::parse_error& e) {
      counter = "from_redis.bad_json";
      problem = e.what();
    } catch (const introspection::JsonError& e) {
      counter = "from_redis.wrong_type";
      problem = e.what();
    } catch (const std::exception& e) {
      counter = "from_redis.invalid_sample";
      problem = e.what();
    }
    std::lock_guard lock(mu_);
    ++inbound_counts_[counter];
    if (!problem.empty()) {
      inbound_problem_ = o_.key(topic) + ":stream entry " + v.id + ": " + problem;
    }
  }

  void report() {
    const auto st = mirror_->stats();
    ctx_.counter("written") = static_cast<double>(st.written);
    ctx_.counter("dropped_oldest") = static_cast<double>(st.dropped_oldest);
    ctx_.counter("dropped_failed") = static_cast<double>(st.dropped_failed);
    ctx_.counter("redis_errors") = static_cast<double>(st.redis_errors);
    ctx_.counter("inbound_malformed") = static_cast<double>(st.inbound_malformed);
    ctx_.counter("connects") = static_cast<double>(st.connects);
    ctx_.counter("disconnects") = static_cast<double>(st.disconnects);
    ctx_.counter("queued") = static_cast<double>(st.queued);
    ctx_.counter("connected") = st.connected ? 1.0 : 0.0;
    std::string problem;
    {
      std::lock_guard lock(mu_);
      for (const auto& [k, n] : inbound_counts_) ctx_.counter(k) = static_cast<double>(n);
      problem = inbound_problem_;
    }
    if (st.connected && !was_connected_)
      ctx_.log().info("connected to Redis {}:{}", o_.core.redis.host, o_.core.redis.port);
    if (st.disconnects > disconnects_logged_) {
      ctx_.log().warn("lost Redis {}:{}: {} (reconnecting every {} s)", o_.core.redis.host,
                      o_.core.redis.port, st.last_error, o_.reconnect_period_s);
      disconnects_logged_ = st.disconnects;
    }
    was_connected_ = st.connected;
    if (!problem.empty() && problem != last_problem_logged_) {
      ctx_.log().warn("skipped: {}", problem);
      last_problem_logged_ = problem;
    }
  }

  runtime::Context& ctx_;
  const Params& o_;
  std::vector<std::shared_ptr<const introspection::StructType>> out_, in_;
  std::unique_ptr<RedisMirror> mirror_;
  std::mutex mu_;
  std::map<std::string, std::uint64_t> inbound_counts_;  // guarded by mu_
  std::string inbound_problem_;                          // guarded by mu_
  bool was_connected_ = false;
  std::uint64_t disconnects_logged_ = 0;
  std::string last_problem_logged_;
};

}  // namespace
}  // namespace encircle::redis_bridge

ENCIRCLE_REGISTER_COMPONENT(redis_bridge, encircle::redis_bridge::RedisBridgeComponent)
