// encircle record / play / bag info: recordings of DDS topics in MCAP bags (docs/bag-format.md,
// "Recording and replay"). The work is done by encircle::recorder; this file parses options,
// turns SIGINT/SIGTERM into a stop request and prints what happened.
#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <iostream>
#include <stop_token>
#include <thread>

#include "cli.hpp"
#include "encircle/bag/bag_reader.hpp"
#include "encircle/dds/qos_profiles.hpp"
#include "encircle/recorder/bag_info.hpp"
#include "encircle/recorder/player.hpp"
#include "encircle/recorder/recorder.hpp"

namespace {

std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs a lock-free flag");

extern "C" void on_stop_signal(int sig) {
  g_signal.store(sig);
}

/// SIGINT / SIGTERM request a clean stop (the handler is reset after the first: a second Ctrl-C
/// kills). A watcher thread turns the flag into a stop request, since request_stop() is not
/// async-signal-safe; it also calls `tick` about every `period`.
class SignalStop {
 public:
  explicit SignalStop(std::function<void()> tick = {},
                      std::chrono::seconds period = std::chrono::seconds(10)) {
    g_signal.store(0);
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND;
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
    watcher_ = std::jthread([this, tick = std::move(tick), period](std::stop_token st) {
      auto next_tick = std::chrono::steady_clock::now() + period;
      while (!st.stop_requested()) {
        if (g_signal.load() != 0) {
          source_.request_stop();
          return;
        }
        if (tick && std::chrono::steady_clock::now() >= next_tick) {
          tick();
          next_tick += period;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    });
  }
  ~SignalStop() {
    watcher_.request_stop();
    watcher_.join();
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  SignalStop(const SignalStop&) = delete;
  SignalStop& operator=(const SignalStop&) = delete;

  std::stop_token token() const { return source_.get_token(); }
  int signal() const { return g_signal.load(); }

 private:
  std::stop_source source_;
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
  std::jthread watcher_;
};

std::string mb(std::uint64_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f MB", static_cast<double>(bytes) / 1e6);
  return buf;
}

/// The shipped QoS profiles, to name the QoS of recorded topics; none if the file is not found.
std::vector<encircle::dds::QosProfile> known_profiles() {
  std::vector<encircle::dds::QosProfile> out;
  try {
    const auto set =
        encircle::dds::QosProfileSet::load_file(encircle::runtime::default_qos_profiles_path());
    for (const auto& n : set.names()) out.push_back(set.get(n));
  } catch (const std::exception& e) {
    std::cerr << "record: QoS profiles not loaded (" << e.what()
              << "): channels carry QoS values only\n";
  }
  return out;
}

void setup_record(CLI::App& root, int& exit_code) {
  auto* cmd = root.add_subcommand(
      "record", "record topics into an MCAP bag (stop with Ctrl-C or --duration)");
  auto dom = std::make_shared<encircle::cli::DomainArgs>();
  dom->add(cmd);
  auto opt = std::make_shared<encircle::recorder::RecorderOptions>();
  auto output = std::make_shared<std::string>();
  auto duration_s = std::make_shared<double>(0.0);
  auto zstd = std::make_shared<bool>(false);
  cmd->add_option("output", *output, "the .mcap file to write (replaced if it exists)")->required();
  cmd->add_option("--topics,-t", opt->topics,
                  "DDS topic names, e.g. rt/r1/camera/image/compressed");
  cmd->add_flag("--all,-a", opt->all_topics, "record every topic of a project type on the bus");
  cmd->add_option("--duration", *duration_s, "stop after this many seconds (default: until Ctrl-C)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--depth", opt->min_reader_depth, "keep_last depth of the recorder's readers")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--zstd", *zstd, "compress chunks with zstd (JPEG images barely shrink)");
  cmd->callback([=, &exit_code] {
    if (opt->topics.empty() && !opt->all_topics) {
      std::cerr << "record: give --topics T1 T2 ... or --all\n";
      exit_code = 2;
      return;
    }
    auto o = *opt;
    o.output = *output;
    o.duration = encircle::seconds_to_duration(*duration_s);
    o.known_profiles = known_profiles();
    if (*zstd) o.bag.compression = encircle::bag::Compression::kZstd;
    encircle::dds::Participant p(encircle::cli::tool_participant(*dom));
    encircle::recorder::Recorder rec(p, o);
    rec.set_log([](const std::string& line) { std::cerr << "record: " << line << "\n"; });
    std::cerr << "record: writing " << o.output.string() << " on domain " << p.domain_id()
              << (o.duration.count() > 0 ? " for " + fmt::format("{:g}", *duration_s) + " s"
                                         : std::string(" until Ctrl-C"))
              << "\n";
    SignalStop stop([&rec] {
      const auto s = rec.progress();
      std::cerr << "record: " << s.messages << " messages, " << mb(s.bytes) << " on "
                << s.topics.size() << " topic(s) so far\n";
    });
    const auto summary = rec.run(stop.token());
    std::cout << "recorded " << summary.path.string() << ": " << summary.messages << " messages, "
              << mb(summary.bytes) << " in " << encircle::to_seconds(summary.elapsed) << " s"
              << (stop.signal() ? " (stopped by signal " + std::to_string(stop.signal()) + ")"
                                : std::string())
              << "\n";
    for (const auto& t : summary.topics) {
      std::cout << "  " << t.topic << "  " << t.messages << " msgs  " << mb(t.bytes) << "  ["
                << t.dds_type_name << "]" << (t.qos_profile.empty() ? "" : "  " + t.qos_profile)
                << "\n";
    }
    for (const auto& w : summary.warnings) std::cerr << "record: warning: " << w << "\n";
    for (const auto& t : summary.missing)
      std::cerr << "record: no writer of " << t << " was found: not recorded\n";
    exit_code = summary.missing.empty() ? 0 : 1;
  });
}

void setup_play(CLI::App& root, int& exit_code) {
  auto* cmd = root.add_subcommand("play", "replay an MCAP bag onto DDS with its original timing");
  auto dom = std::make_shared<encircle::cli::DomainArgs>();
  dom->add(cmd);
  auto opt = std::make_shared<encircle::recorder::PlayerOptions>();
  auto input = std::make_shared<std::string>();
  auto clock = std::make_shared<std::string>("log");
  auto restamp = std::make_shared<bool>(false);
  auto wait_s = std::make_shared<double>(10.0);
  cmd->add_option("input", *input, "the .mcap file")->required()->check(CLI::ExistingFile);
  auto* rate = cmd->add_option("--rate,-r", opt->rate, "time scale (2 = twice as fast)")
                   ->check(CLI::Range(0.001, 1000.0));
  cmd->add_flag("--as-fast-as-possible", opt->as_fast_as_possible,
                "no pacing: reliable keep-all writers, as fast as reliable readers acknowledge")
      ->excludes(rate);
  cmd->add_option("--topics,-t", opt->topics, "play only these topics (default: all)");
  cmd->add_flag("--loop,-l", opt->loop, "start over at the end until Ctrl-C");
  cmd->add_option(
         "--clock", *clock,
         "pace by 'log' (reception) time or 'publish' (source timestamp, e.g. simulation) time")
      ->check(CLI::IsMember({"log", "publish"}));
  cmd->add_flag("--restamp", *restamp,
                "write with the current time, not the recorded source timestamps");
  cmd->add_option("--wait-for-readers", opt->wait_for_readers,
                  "before starting, wait for this many readers per topic")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--wait-timeout", *wait_s, "... for at most this many seconds")
      ->check(CLI::NonNegativeNumber);
  cmd->callback([=, &exit_code] {
    auto o = *opt;
    o.input = *input;
    o.pacing = *clock == "publish" ? encircle::recorder::PacingTime::kPublishTime
                                   : encircle::recorder::PacingTime::kLogTime;
    o.keep_source_timestamps = !*restamp;
    o.wait_for_readers_timeout = encircle::seconds_to_duration(*wait_s);
    encircle::dds::Participant p(encircle::cli::tool_participant(*dom));
    std::unique_ptr<encircle::recorder::Player> player;
    try {
      player = std::make_unique<encircle::recorder::Player>(p, o);
    } catch (const encircle::bag::BagError& e) {
      std::cerr << "play: " << e.what() << "\n";
      exit_code = 2;
      return;
    } catch (const encircle::InvalidArgument& e) {
      std::cerr << "play: " << e.what() << "\n";
      exit_code = 2;
      return;
    }
    player->set_log([](const std::string& line) { std::cerr << "play: " << line << "\n"; });
    const auto& plan = player->plan();
    std::cerr << "play: " << o.input.string() << " on domain " << p.domain_id() << ", "
              << (o.as_fast_as_possible ? std::string("as fast as possible")
                                        : "rate " + fmt::format("{:g}", o.rate))
              << (o.loop ? ", looping" : "") << "\n";
    for (const auto& t : plan.topics)
      std::cerr << "  " << t.topic << "  [" << t.dds_type_name << "]  " << t.qos << "\n";
    for (const auto& s : plan.skipped) std::cerr << "play: skipped " << s << "\n";
    SignalStop stop;
    const auto r = player->run(stop.token());
    std::cout << "played " << r.messages << " messages in " << encircle::to_seconds(r.wall_time)
              << " s (" << r.loops << " complete pass(es), recording span "
              << encircle::to_seconds(r.recording_span) << " s, max lateness "
              << encircle::to_seconds(r.max_lateness) * 1e3 << " ms)"
              << (r.stopped ? ", stopped early" : "") << "\n";
    for (const auto& t : r.topics) {
      std::cout << "  " << t.topic << "  " << t.messages << " msgs  readers " << t.readers_at_start;
      if (t.invalid) std::cout << "  invalid " << t.invalid;
      if (t.failed) std::cout << "  failed " << t.failed;
      if (!t.acknowledged) std::cout << "  not all acknowledged";
      std::cout << "\n";
    }
    for (const auto& w : r.warnings) std::cerr << "play: warning: " << w << "\n";
    for (const auto& e : r.errors) std::cerr << "play: " << e << "\n";
    if (!r.damage.empty()) {
      std::cerr << "play: " << o.input.string() << " is damaged; everything readable was played:\n";
      for (const auto& d : r.damage)
        std::cerr << "  at byte " << d.offset << ": " << d.what << "\n";
    }
    exit_code = r.clean() ? 0 : 1;
  });
}

void setup_bag(CLI::App& root, int& exit_code) {
  auto* bag = root.add_subcommand("bag", "inspect recordings");
  bag->require_subcommand(1);
  auto* info =
      bag->add_subcommand("info", "topics, types, counts, rates, times and damage of a bag");
  auto file = std::make_shared<std::string>();
  auto verify = std::make_shared<bool>(false);
  info->add_option("file", *file, "the .mcap file")->required()->check(CLI::ExistingFile);
  info->add_flag("--verify", *verify, "read every chunk and check every CRC (slower)");
  info->callback([file, verify, &exit_code] {
    try {
      encircle::bag::BagReader reader(*file);
      if (*verify) reader.verify();
      const auto i = reader.info();
      std::cout << encircle::recorder::format_bag_info(i);
      exit_code = i.damage.empty() ? 0 : 1;
    } catch (const encircle::bag::BagError& e) {
      std::cerr << "bag info: " << e.what() << "\n";
      exit_code = 2;
    }
  });
}

ENCIRCLE_CLI_COMMAND(setup_record)
ENCIRCLE_CLI_COMMAND(setup_play)
ENCIRCLE_CLI_COMMAND(setup_bag)
}  // namespace
