#pragma once
// Small components for runtime tests: a periodic writer, a relay, and one that fails on demand.
#include <atomic>
#include <stdexcept>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/runtime/registry.hpp"

namespace encircle::test {

struct TickerOptions {
  double period_s = 0.01;
  std::string topic = "rt/test/ticks";
  int count = 3;
  std::string label;
  int stop_after = 0;  // request the end of the run after this many ticks (0 = never)
  int degraded_from = 0;   // report DEGRADED from this tick (0 = never) ...
  int degraded_until = 0;  // ... until this one
  void validate() const {
    OptionChecker c("ticker");
    c.gt("period_s", period_s, 0.0);
    c.in("count", count, 0, 10);
    c.ge("stop_after", stop_after, 0);
    c.ge("degraded_from", degraded_from, 0);
    c.ge("degraded_until", degraded_until, 0);
    c.require(label != "invalid", "label", "must not be 'invalid'");
    c.throw_if_any();
  }
};

/// Writes a Header with seq = 0, 1, 2, ... every period.
class Ticker : public runtime::Component {
 public:
  using Options = TickerOptions;
  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc("writes a numbered header every period");
    d.param("period_s", &Options::period_s, "s", "period");
    d.param("topic", &Options::topic, "", "output topic");
    d.param("count", &Options::count, "1", "a bounded integer");
    d.param("label", &Options::label, "", "free text");
    d.param("stop_after", &Options::stop_after, "1", "ticks before requesting stop");
    d.param("degraded_from", &Options::degraded_from, "1", "first tick reported DEGRADED (0 = never)");
    d.param("degraded_until", &Options::degraded_until, "1", "first tick ACTIVE again");
    d.ports([](const Options& o, runtime::PortSet& p) { p.writes<msg::Header>("out", o.topic, "state"); });
  }
  explicit Ticker(runtime::Context& ctx) : ctx_(ctx), pub_(ctx.publisher<msg::Header>("out")) {
    const auto& o = ctx.options<Options>();
    ctx.every(seconds_to_duration(o.period_s), [this] {
      dds::Sample<msg::Header> h;
      dds::fill_header(*h, ctx_.clock().now(), pub_.next_seq(), "world");
      pub_.publish(*h);
      const int n = static_cast<int>(++ctx_.counter("ticks"));
      const auto& opt = ctx_.options<Options>();
      if (opt.degraded_from > 0 && n >= opt.degraded_from && n < opt.degraded_until) {
        ctx_.set_degraded("device unplugged since tick " + std::to_string(opt.degraded_from));
      } else {
        ctx_.clear_degraded();
      }
      if (ctx_.options<Options>().stop_after > 0 && n >= ctx_.options<Options>().stop_after) {
        ctx_.request_stop("ticked enough");
      }
    });
  }

 private:
  runtime::Context& ctx_;
  runtime::Publisher<msg::Header>& pub_;
};

struct RelayOptions {
  std::string in = "rt/test/ticks";
  std::string out = "rt/test/relayed";
};

/// Re-publishes every input header (same seq, its stamp) on another topic.
class Relay : public runtime::Component {
 public:
  using Options = RelayOptions;
  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc("relays headers");
    d.param("in", &Options::in, "", "input topic");
    d.param("out", &Options::out, "", "output topic");
    d.ports([](const Options& o, runtime::PortSet& p) {
      p.reads<msg::Header>("in", o.in, "state");
      p.writes<msg::Header>("out", o.out, "state");
    });
  }
  explicit Relay(runtime::Context& ctx) : pub_(ctx.publisher<msg::Header>("out")) {
    ctx.subscribe<msg::Header>("in", [this](const msg::Header& h, const runtime::SampleMeta&) { pub_.publish(h); });
  }

 private:
  runtime::Publisher<msg::Header>& pub_;
};

struct FaultyOptions {
  std::string fail_in = "none";
};

inline std::atomic<int> g_faulty_on_error{0};

/// Throws in the named hook.
class Faulty : public runtime::Component {
 public:
  using Options = FaultyOptions;
  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc("fails where told");
    d.param("fail_in", &Options::fail_in, "", "where to throw")
        .choices({"none", "construct", "configure", "activate", "timer"});
    d.ports([](const Options&, runtime::PortSet&) {});
  }
  explicit Faulty(runtime::Context& ctx) : where_(ctx.options<Options>().fail_in) {
    if (where_ == "construct") throw std::runtime_error("injected construct failure");
    ctx.every(std::chrono::milliseconds(10), [this] {
      if (where_ == "timer") throw std::runtime_error("injected timer failure");
    });
  }
  void on_configure() override {
    if (where_ == "configure") throw std::runtime_error("injected configure failure");
  }
  void on_activate() override {
    if (where_ == "activate") throw std::runtime_error("injected activate failure");
  }
  void on_error(const std::string&) override { ++g_faulty_on_error; }

 private:
  std::string where_;
};

struct ImageSinkOptions {
  std::string topic = "rt/test/image";
};

/// Reads images (a second type, for type-consistency checks).
class ImageSink : public runtime::Component {
 public:
  using Options = ImageSinkOptions;
  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc("reads images");
    d.param("topic", &Options::topic, "", "input topic");
    d.ports([](const Options& o, runtime::PortSet& p) {
      p.reads<ros_msg::CompressedImage>("image", o.topic, "sensor_stream");
    });
  }
  explicit ImageSink(runtime::Context&) {}
};

struct SamplerOptions {
  std::string in = "rt/test/ticks";
  std::string out = "rt/test/sampled";
  double period_s = 0.05;
  /// What the callback on `in` does beyond caching (it is declared Delivery::kNoWrite):
  /// "nothing", "publish" (the contract broken: a write), "stop" (request_stop), "timer".
  std::string misbehave = "nothing";
};

/// Caches the newest input header (a callback declared Delivery::kNoWrite) and writes the cached
/// seq from a timer; never requests a stop (declared). Lockstep lookahead lets the other hosts
/// run ahead of it between its timer ticks.
class Sampler : public runtime::Component {
 public:
  using Options = SamplerOptions;
  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc("caches its input, writes the newest from a timer");
    d.param("in", &Options::in, "", "input topic");
    d.param("out", &Options::out, "", "output topic");
    d.param("period_s", &Options::period_s, "s", "write period");
    d.param("misbehave", &Options::misbehave, "", "what the no-write callback does wrongly")
        .choices({"nothing", "publish", "stop", "timer"});
    d.ports([](const Options& o, runtime::PortSet& p) {
      p.reads<msg::Header>("in", o.in, "state");
      p.writes<msg::Header>("out", o.out, "state");
    });
  }
  explicit Sampler(runtime::Context& ctx) : ctx_(ctx), pub_(ctx.publisher<msg::Header>("out")) {
    const auto& o = ctx.options<Options>();
    ctx.never_requests_stop();
    ctx.subscribe<msg::Header>(
        "in",
        [this](const msg::Header& h, const runtime::SampleMeta&) {
          last_ = h.seq;
          const std::string& m = ctx_.options<Options>().misbehave;
          if (m == "publish") pub_.publish(h);
          if (m == "stop") ctx_.request_stop("from a no-write callback");
          if (m == "timer") ctx_.every(std::chrono::milliseconds(10), [] {}, "late timer");
        },
        runtime::Delivery::kNoWrite);
    ctx.every(seconds_to_duration(o.period_s), [this] {
      dds::Sample<msg::Header> h;
      dds::fill_header(*h, ctx_.clock().now(), last_, "sampled");
      pub_.publish(*h);
    }, "sample");
  }

 private:
  runtime::Context& ctx_;
  runtime::Publisher<msg::Header>& pub_;
  std::uint32_t last_ = UINT32_MAX;  // nothing received yet
};

inline runtime::Registry test_registry() {
  runtime::Registry r;
  r.add<Ticker>("ticker");
  r.add<Relay>("relay");
  r.add<Faulty>("faulty");
  r.add<ImageSink>("image_sink");
  r.add<Sampler>("sampler");
  return r;
}

}  // namespace encircle::test
