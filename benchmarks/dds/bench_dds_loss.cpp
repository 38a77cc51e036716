// The lossy-link experiment (design: "measure under loss and tune"). One robot's traffic, from a
// sender process to a receiver process on loopback, with Cyclone's XmitLossiness dropping a
// fraction of every datagram the SENDER sends (data, heartbeats, retransmits, discovery):
//   image    CompressedImage, 40 KB, 30 Hz   profile sensor_stream
//   pose     PoseWithCovarianceStamped, 30 Hz profile state
//   command  TwistStamped, 20 Hz              profile command
//   tracks   FeatureTracks, 1000 features (24 KB), 30 Hz, profile state — only with --tracks
//            (issue 13: "big samples on best-effort profiles fragment like images did")
// each with the shipped profile (qos/profiles.yaml), with the same profile made reliable, and
// reliable keep_all (the "never lose anything" choice), at 0, 5, 10 and 20 % loss. Optional:
// reliable with depth 1 (reliable_depth1), reliable with depth 2 (reliable_depth2: what
// sensor_stream is), and --both-ways (the receiver's acks lossy too).
// Datagrams are WiFi-sized (the MaxMessageSize/FragmentSize of qos/cyclonedds-wifi.xml, 1400 B)
// unless --datagram-bytes 0 (the loopback config's own 65000 B) is given. In 1400 B datagrams a
// 40 KB image is ~32 datagrams, any one of which lost loses the image for a best-effort reader.
//
// Per stream, measured at the receiver (same host, one clock):
//   delivered   distinct samples received / samples scheduled (the index comes from header.stamp
//               = t0 + i / rate: Cyclone's SAMPLE_LOST status does not count network loss)
//   latency     receive time - DDS source timestamp, median and p99
//   age         every 5 ms: now - header.stamp of the newest sample received so far (what a
//               controller acting now would be using), median, p99, max
//   deadline    requested-deadline-missed count (state and command: 500 ms)
//   sender      samples written, skipped (the writer blocked past the next frame: a camera would
//               drop it) and writes that timed out (reliable writer history full)
//
// Run: bench_dds_loss [--seconds S] [--datagram-bytes B] [--losses 0,50,100,200] [--both-ways]
//                     [--variants profiles,reliable,reliable_keep_all,reliable_depth1,
//                      reliable_depth2] [--tracks]
//      (~2 min by default: 8 s runs, the first three variants)
// Internal role (the sender process): bench_dds_loss send ...
#include <time.h>

#include <atomic>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <vector>

#include "bench_common.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/qos_profiles.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/waitset.hpp"
#include "encircle/dds/writer.hpp"

using namespace encircle;
using namespace encircle::dds;
using namespace std::chrono_literals;

namespace {

constexpr int kDomain = 232;  // the highest Cyclone allows; bench_dds uses 230/231, tests 20..219
constexpr std::size_t kImageBytes = 40'000;
constexpr std::size_t kTrackFeatures = 1000;  // feature_tracker's max_features: 24 KB of CDR
constexpr auto kAgeTick = 5ms;

using Image = ros_msg::CompressedImage;
using Pose = ros_msg::PoseWithCovarianceStamped;
using Command = ros_msg::TwistStamped;
using Tracks = msg::FeatureTracks;

struct StreamDef {
  const char* name;
  double rate_hz;
  const char* profile;
};
constexpr StreamDef kStreams[] = {{"image", 30.0, "sensor_stream"},
                                  {"pose", 30.0, "state"},
                                  {"command", 20.0, "command"},
                                  {"tracks", 30.0, "state"}};
constexpr int kImage = 0, kPose = 1, kCommand = 2, kTracks = 3;
constexpr int kMaxStreams = 4;

Duration period_of(const StreamDef& s) {
  return seconds_to_duration(1.0 / s.rate_hz);
}

/// The QoS a stream uses in one variant of the experiment.
QosProfile qos_for(const QosProfileSet& profiles, const StreamDef& s, const std::string& variant) {
  QosProfile q = profiles.get(s.profile);
  if (variant == "reliable" || variant == "reliable_keep_all" || variant == "reliable_depth1" ||
      variant == "reliable_depth2") {
    q.reliability = Reliability::kReliable;
    q.name += "+reliable";
  }
  if (variant == "reliable_depth1") {
    q.depth = 1;
    q.name += "+depth1";
  }
  if (variant == "reliable_depth2") {
    q.history = HistoryKind::kKeepLast;
    q.depth = 2;
    q.name += "+depth2";
  }
  if (variant == "reliable_keep_all") {
    q.history = HistoryKind::kKeepAll;
    q.name += "+keep_all";
  }
  return q;
}

/// Loss emulation and WiFi-sized datagrams, appended to the loopback config.
std::string extra_config(int loss_permille, int datagram_bytes) {
  std::string x;
  if (datagram_bytes > 0) {
    // Same values as qos/cyclonedds-wifi.xml (General/MaxMessageSize, MaxRexmitMessageSize,
    // FragmentSize); FragmentSize leaves ~120 B for the RTPS headers of one DATA_FRAG.
    const int frag = std::min(1280, datagram_bytes - 120);
    x += "<General><MaxMessageSize>" + std::to_string(datagram_bytes) +
         "B</MaxMessageSize><MaxRexmitMessageSize>" +
         std::to_string(std::min(datagram_bytes, 1456)) + "B</MaxRexmitMessageSize><FragmentSize>" +
         std::to_string(frag) + "B</FragmentSize></General>";
  }
  if (loss_permille > 0) {
    x += "<Internal><Test><XmitLossiness>" + std::to_string(loss_permille) +
         "</XmitLossiness></Test></Internal>";
  }
  return x;
}

ParticipantOptions options(int loss_permille, int datagram_bytes) {
  ParticipantOptions o;
  o.domain_id = kDomain;
  o.cyclone_config = bench::loopback_config_path();
  o.extra_config = extra_config(loss_permille, datagram_bytes);
  return o;
}

std::string profiles_path() {
  return std::string(ENCIRCLE_SOURCE_DIR) + "/qos/profiles.yaml";
}
std::string topic_of(const std::string& tag, const StreamDef& s) {
  return "rt/bench/loss/" + tag + "/" + s.name;
}

void fill(Sample<Image>& s) {
  fill_header(s->header, Time{0}, "r1/camera");
  set_string(s->format, "jpeg");
  std::vector<std::uint8_t> data(kImageBytes);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<std::uint8_t>((i * 131) >> 3);
  assign_sequence(s->data, std::span<const std::uint8_t>(data));
}
void fill(Sample<Pose>& s) {
  fill_header(s->header, Time{0}, "world");
  s->pose.pose.position = {1.5, -0.25, 0.0};
  s->pose.pose.orientation = {0.0, 0.0, 0.38268343, 0.92387953};
  for (int i = 0; i < 36; ++i) s->pose.covariance[i] = (i % 7 == 0) ? 0.01 : 0.0;
}
void fill(Sample<Command>& s) {
  fill_header(s->header, Time{0}, "r1/base_link");
  s->twist.linear = {0.3, 0.0, 0.0};
  s->twist.angular = {0.0, 0.0, 0.15};
}

void fill(Sample<Tracks>& s) {
  fill_header(s->header, Time{0}, 0, "r1/camera");
  set_string(s->camera, "r1");
  s->width = 640;
  s->height = 480;
  std::vector<msg::Feature> f(kTrackFeatures);
  for (std::size_t i = 0; i < f.size(); ++i) {
    f[i].id = 100000 + i;
    f[i].x = static_cast<float>(i % 640);
    f[i].y = static_cast<float>((i * 7) % 480);
    f[i].age = static_cast<std::uint32_t>(i % 90);
    f[i].status = i % 10 == 0 ? encircle_msg_FEATURE_NEW : encircle_msg_FEATURE_TRACKED;
  }
  assign_sequence(s->features, std::span<const msg::Feature>(f));
}

// ---- sender (child process) ---------------------------------------------------------------
struct SendCount {
  std::atomic<int> written{0}, skipped{0}, timeouts{0};
};

void sleep_until_wall(Time t) {
  timespec ts{static_cast<time_t>(t.ns / 1'000'000'000), static_cast<long>(t.ns % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_REALTIME, TIMER_ABSTIME, &ts, nullptr) != 0) {
  }
}

/// Writes n samples at t0 + i * period, stamp = that instant; skips a frame when the previous
/// write blocked past it (a camera driver delivers the newest frame, not a backlog).
template <class T>
void send_stream(Writer<T>& w, const StreamDef& def, Time t0, int n, SendCount& c) {
  Sample<T> s;
  fill(s);
  const Duration period = period_of(def);
  for (int i = 0; i < n; ++i) {
    const Time due = t0 + i * period;
    sleep_until_wall(due);
    if (dds::cyclone_now() > due + period) {
      ++c.skipped;
      continue;
    }
    s->header.stamp = to_msg_time(due);
    try {
      w.write(*s);
      ++c.written;
    } catch (const DdsError& e) {
      if (e.code() != DDS_RETCODE_TIMEOUT) throw;
      ++c.timeouts;
    }
  }
}

int run_sender(const std::string& tag, const std::string& variant, int loss, int datagram,
               double seconds, bool tracks) {
  const auto profiles = QosProfileSet::load_file(profiles_path());
  Participant p(options(loss, datagram));
  Writer<Image> wi(p, topic_of(tag, kStreams[kImage]),
                   qos_for(profiles, kStreams[kImage], variant));
  Writer<Pose> wp(p, topic_of(tag, kStreams[kPose]), qos_for(profiles, kStreams[kPose], variant));
  Writer<Command> wc(p, topic_of(tag, kStreams[kCommand]),
                     qos_for(profiles, kStreams[kCommand], variant));
  std::optional<Writer<Tracks>> wt;
  if (tracks)
    wt.emplace(p, topic_of(tag, kStreams[kTracks]), qos_for(profiles, kStreams[kTracks], variant));
  std::vector<const WriterCore*> writers = {&wi, &wp, &wc};
  if (wt) writers.push_back(&*wt);
  for (const WriterCore* w : writers) {
    if (!w->wait_for_readers(1, 30s)) {
      std::printf("error: no reader matched %s\n", w->topic().c_str());
      return 2;
    }
  }
  std::string line;
  if (!std::getline(std::cin, line) || line.rfind("t0 ", 0) != 0) return 3;  // parent gone
  const Time t0{std::stoll(line.substr(3))};
  SendCount counts[kMaxStreams];
  auto n_of = [&](int k) { return static_cast<int>(seconds * kStreams[k].rate_hz + 0.5); };
  std::thread ti([&] { send_stream(wi, kStreams[kImage], t0, n_of(kImage), counts[kImage]); });
  std::thread tp([&] { send_stream(wp, kStreams[kPose], t0, n_of(kPose), counts[kPose]); });
  std::thread tc(
      [&] { send_stream(wc, kStreams[kCommand], t0, n_of(kCommand), counts[kCommand]); });
  std::thread tt;
  if (wt)
    tt = std::thread(
        [&] { send_stream(*wt, kStreams[kTracks], t0, n_of(kTracks), counts[kTracks]); });
  ti.join();
  tp.join();
  tc.join();
  if (tt.joinable()) tt.join();
  if (variant != "profiles") {
    for (const WriterCore* w : writers) w->wait_for_acks(1s);
  }
  for (int k = 0; k < static_cast<int>(writers.size()); ++k) {
    std::printf("stream %s written %d skipped %d timeouts %d\n", kStreams[k].name,
                counts[k].written.load(), counts[k].skipped.load(), counts[k].timeouts.load());
  }
  return 0;
}

// ---- receiver (this process) --------------------------------------------------------------
struct StreamResult {
  std::string qos;
  int scheduled = 0;
  int delivered = 0;
  int duplicates = 0;
  std::vector<double> latency_ms, age_ms;
  int deadline_missed = 0;
  int written = -1, skipped = -1, timeouts = -1;
};

/// Receiver side of one stream: which indices arrived, when, and the newest stamp.
template <class T>
class Rx {
 public:
  Rx(Participant& p, const std::string& topic, const QosProfile& q, const StreamDef& def,
     int scheduled)
      : reader_(p, topic, q),
        period_(period_of(def)),
        seen_(static_cast<std::size_t>(scheduled), false) {}
  Reader<T>& reader() { return reader_; }
  void set_t0(Time t0) {
    t0_ = t0;
    newest_stamp_ = t0;
  }

  void drain(StreamResult& r) {
    for (;;) {
      auto samples = reader_.take();
      if (samples.raw_count() == 0) return;
      const Time now = dds::cyclone_now();
      for (const auto& x : samples) {
        const Time stamp = from_msg_time(x.data.header.stamp);
        const double i_real =
            static_cast<double>((stamp - t0_).count()) / static_cast<double>(period_.count());
        const long i = std::lround(i_real);
        if (i < 0 || static_cast<std::size_t>(i) >= seen_.size() || stamp != t0_ + i * period_)
          continue;  // not ours
        if (seen_[static_cast<std::size_t>(i)]) {
          ++r.duplicates;
          continue;
        }
        seen_[static_cast<std::size_t>(i)] = true;
        ++r.delivered;
        r.latency_ms.push_back(1e-6 * static_cast<double>((now - x.info.source_timestamp).count()));
        newest_stamp_ = std::max(newest_stamp_, stamp);
      }
    }
  }
  Time newest_stamp() const { return newest_stamp_; }

 private:
  Reader<T> reader_;
  Duration period_;
  std::vector<bool> seen_;
  Time t0_{0};
  Time newest_stamp_{0};
};

int parse_after(const std::string& text, const std::string& stream, const std::string& key) {
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line);) {
    if (line.rfind("stream " + stream + " ", 0) != 0) continue;
    const auto pos = line.find(" " + key + " ");
    if (pos != std::string::npos) return std::stoi(line.substr(pos + key.size() + 2));
  }
  return -1;
}

struct RunResult {
  bool ok = false;
  std::string error;
  int n_streams = 3;
  StreamResult streams[kMaxStreams];
};

RunResult run_once(const QosProfileSet& profiles, const std::string& variant, int loss,
                   int datagram, double seconds, bool both_ways, int run_index, bool tracks) {
  RunResult out;
  out.n_streams = tracks ? 4 : 3;
  const int n = out.n_streams;
  const std::string tag = std::to_string(::getpid()) + "_" + std::to_string(run_index);
  // By default the receiver's own datagrams (acks, nacks, its discovery) are not dropped.
  Participant p(options(both_ways ? loss : 0, datagram));
  int scheduled[kMaxStreams];
  for (int k = 0; k < n; ++k) {
    scheduled[k] = static_cast<int>(seconds * kStreams[k].rate_hz + 0.5);
    out.streams[k].scheduled = scheduled[k];
    out.streams[k].qos = describe(qos_for(profiles, kStreams[k], variant));
  }
  Rx<Image> ri(p, topic_of(tag, kStreams[kImage]), qos_for(profiles, kStreams[kImage], variant),
               kStreams[kImage], scheduled[kImage]);
  Rx<Pose> rp(p, topic_of(tag, kStreams[kPose]), qos_for(profiles, kStreams[kPose], variant),
              kStreams[kPose], scheduled[kPose]);
  Rx<Command> rc(p, topic_of(tag, kStreams[kCommand]),
                 qos_for(profiles, kStreams[kCommand], variant), kStreams[kCommand],
                 scheduled[kCommand]);
  std::optional<Rx<Tracks>> rt;
  if (tracks)
    rt.emplace(p, topic_of(tag, kStreams[kTracks]), qos_for(profiles, kStreams[kTracks], variant),
               kStreams[kTracks], scheduled[kTracks]);
  WaitSet ws(p);
  ws.attach(ri.reader().read_condition(), 0);
  ws.attach(rp.reader().read_condition(), 1);
  ws.attach(rc.reader().read_condition(), 2);
  if (rt) ws.attach(rt->reader().read_condition(), 3);

  bench::Child child({bench::self_exe(), "send", tag, variant, std::to_string(loss),
                      std::to_string(datagram), std::to_string(seconds),
                      tracks ? "tracks" : "no-tracks"});
  std::vector<const ReaderCore*> readers = {&ri.reader(), &rp.reader(), &rc.reader()};
  if (rt) readers.push_back(&rt->reader());
  for (const ReaderCore* r : readers) {
    if (!r->wait_for_writers(1, 30s)) {
      out.error = "no writer matched " + r->topic() + ": " + child.output();
      return out;
    }
  }
  const Time t0 = dds::cyclone_now() + 300ms;
  ri.set_t0(t0);
  rp.set_t0(t0);
  rc.set_t0(t0);
  if (rt) rt->set_t0(t0);
  child.send_line("t0 " + std::to_string(t0.ns));

  const Time stream_end = t0 + seconds_to_duration(seconds);
  const Time deadline_snapshot =
      stream_end + 250ms;  // before the 500 ms deadlines fire on the silence after the end
  const Time end = stream_end + 1500ms;  // late (retransmitted) samples still count
  Time next_age = t0 + 200ms;
  bool snapshot_taken = false;
  for (Time now = dds::cyclone_now(); now < end; now = dds::cyclone_now()) {
    const Time wake = std::min(next_age, end);
    ws.wait(std::max(Duration{0}, wake - now));
    ri.drain(out.streams[kImage]);
    rp.drain(out.streams[kPose]);
    rc.drain(out.streams[kCommand]);
    if (rt) rt->drain(out.streams[kTracks]);
    now = dds::cyclone_now();
    if (now >= next_age && now < stream_end) {
      const Time newest[kMaxStreams] = {ri.newest_stamp(), rp.newest_stamp(), rc.newest_stamp(),
                                        rt ? rt->newest_stamp() : Time{0}};
      for (int k = 0; k < n; ++k)
        out.streams[k].age_ms.push_back(1e-6 * static_cast<double>((now - newest[k]).count()));
      while (next_age <= now) next_age += kAgeTick;
    } else if (now >= next_age) {
      next_age = end;
    }
    if (!snapshot_taken && now >= deadline_snapshot) {
      out.streams[kImage].deadline_missed = ri.reader().deadline_missed().total_count;
      out.streams[kPose].deadline_missed = rp.reader().deadline_missed().total_count;
      out.streams[kCommand].deadline_missed = rc.reader().deadline_missed().total_count;
      if (rt) out.streams[kTracks].deadline_missed = rt->reader().deadline_missed().total_count;
      snapshot_taken = true;
    }
  }
  const auto code = child.wait(10s);
  const std::string report = child.output();
  if (!code || *code != 0) {
    out.error = "sender failed (" + (code ? std::to_string(*code) : std::string("timeout")) +
                "): " + report;
    return out;
  }
  for (int k = 0; k < n; ++k) {
    out.streams[k].written = parse_after(report, kStreams[k].name, "written");
    out.streams[k].skipped = parse_after(report, kStreams[k].name, "skipped");
    out.streams[k].timeouts = parse_after(report, kStreams[k].name, "timeouts");
  }
  out.ok = true;
  return out;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string x; std::getline(ss, x, ',');) {
    if (!x.empty()) out.push_back(x);
  }
  return out;
}

int run_all(double seconds, int datagram, const std::vector<int>& losses,
            const std::vector<std::string>& variants, bool both_ways, bool tracks) {
  const auto profiles = QosProfileSet::load_file(profiles_path());
  std::printf(
      "lossy-link experiment — Cyclone DDS on loopback, XmitLossiness on %s, %s datagrams,\n"
      "%.0f s per run; machine: %s\n",
      both_ways ? "both processes" : "the sender only",
      datagram > 0 ? (std::to_string(datagram) + " B").c_str() : "loopback-config (65000 B)",
      seconds, bench::machine_description().c_str());
  std::printf("streams: image 40 KB @ 30 Hz, pose @ 30 Hz, command @ 20 Hz%s; times in ms\n\n",
              tracks ? ", tracks 24 KB @ 30 Hz" : "");
  std::printf(
      "loss  variant            stream   deliv%%  lat p50   p99 |  age p50    p99    max | dl-miss "
      "| "
      "written skipped t/o\n");
  int run_index = 0;
  for (const int loss : losses) {
    for (const auto& variant : variants) {
      const RunResult r =
          run_once(profiles, variant, loss, datagram, seconds, both_ways, run_index++, tracks);
      if (!r.ok) {
        std::printf("%4.1f%% %-18s run failed: %s\n", loss / 10.0, variant.c_str(),
                    r.error.c_str());
        continue;
      }
      for (int k = 0; k < r.n_streams; ++k) {
        const auto& s = r.streams[k];
        std::printf("%4.1f%% %-18s %-8s %6.1f %s %s | %s %s %s | %7d | %7d %7d %3d\n", loss / 10.0,
                    variant.c_str(), kStreams[k].name,
                    100.0 * s.delivered / std::max(1, s.scheduled),
                    bench::cell(bench::percentile(s.latency_ms, 0.5), 7, 2).c_str(),
                    bench::cell(bench::percentile(s.latency_ms, 0.99), 6, 1).c_str(),
                    bench::cell(bench::percentile(s.age_ms, 0.5), 8, 1).c_str(),
                    bench::cell(bench::percentile(s.age_ms, 0.99), 6, 1).c_str(),
                    bench::cell(bench::percentile(s.age_ms, 1.0), 6, 0).c_str(), s.deadline_missed,
                    s.written, s.skipped, s.timeouts);
      }
    }
  }
  std::printf("\nQoS per variant:\n");
  for (const auto& variant : variants) {
    for (int k = 0; k < (tracks ? 4 : 3); ++k) {
      const auto& def = kStreams[k];
      std::printf("  %-18s %-8s %s\n", variant.c_str(), def.name,
                  describe(qos_for(profiles, def, variant)).c_str());
    }
  }
  std::printf(
      "\ndeliv%%: distinct samples received / scheduled. lat: receive - source timestamp. age: "
      "every 5 ms,\n"
      "now - stamp of the newest sample received (a fresh 30 Hz stream has median ~17 ms + "
      "latency).\n"
      "dl-miss: requested deadline missed (500 ms on state and command). skipped: frames the "
      "sender dropped\n"
      "because the previous write blocked past them; t/o: writes that timed out (history full).\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::vector<std::string> args(argv + 1, argv + argc);
    if (args.size() == 7 && args[0] == "send") {
      return run_sender(args[1], args[2], std::stoi(args[3]), std::stoi(args[4]),
                        std::stod(args[5]), args[6] == "tracks");
    }
    double seconds = 8.0;
    int datagram = 1400;
    std::vector<int> losses = {0, 50, 100, 200};
    std::vector<std::string> variants = {"profiles", "reliable", "reliable_keep_all"};
    bool both_ways = false;
    bool tracks = false;
    for (std::size_t i = 0; i < args.size(); ++i) {
      const bool has_value = i + 1 < args.size();
      if (args[i] == "--seconds" && has_value) {
        seconds = std::stod(args[++i]);
      } else if (args[i] == "--datagram-bytes" && has_value) {
        datagram = std::stoi(args[++i]);
      } else if (args[i] == "--losses" && has_value) {
        losses.clear();
        for (const auto& x : split(args[++i])) losses.push_back(std::stoi(x));
      } else if (args[i] == "--variants" && has_value) {
        variants = split(args[++i]);
      } else if (args[i] == "--both-ways") {
        both_ways = true;
      } else if (args[i] == "--tracks") {
        tracks = true;
      } else {
        std::cerr
            << "usage: bench_dds_loss [--seconds S] [--datagram-bytes B] [--losses 0,50,100,200] "
               "[--variants profiles,reliable,reliable_keep_all,reliable_depth1,reliable_depth2] "
               "[--tracks]\n";
        return 2;
      }
    }
    if (!(seconds >= 1.0 && seconds <= 60.0)) {
      std::cerr << "bench_dds_loss: --seconds must be in [1, 60]\n";
      return 2;
    }
    if (datagram != 0 && (datagram < 600 || datagram > 65000)) {
      std::cerr << "bench_dds_loss: --datagram-bytes must be in [600, 65000] (or 0: the loopback "
                   "config's)\n";
      return 2;
    }
    for (int l : losses) {
      if (l < 0 || l > 999) {
        std::cerr << "bench_dds_loss: losses are per mille in [0, 999]\n";
        return 2;
      }
    }
    for (const auto& v : variants) {
      if (v != "profiles" && v != "reliable" && v != "reliable_keep_all" &&
          v != "reliable_depth1" && v != "reliable_depth2") {
        std::cerr << "bench_dds_loss: unknown variant '" << v << "'\n";
        return 2;
      }
    }
    return run_all(seconds, datagram, losses, variants, both_ways, tracks);
  } catch (const std::exception& e) {
    std::cerr << "bench_dds_loss: " << e.what() << "\n";
    return 1;
  }
}
