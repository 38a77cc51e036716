// Cost of encircle's typed DDS layer (Writer<T>/Reader<T> with loaned take) against two baselines:
// the raw Cyclone C API on the same types (dds_write, dds_take of 256 loans: what the layer adds)
// and Cyclone's own ddsperf (what Cyclone can do with its own benchmark type). Loopback, two
// processes, the two sample sizes the system moves: a pose (PoseWithCovarianceStamped, ~370 B of
// CDR) and an image (CompressedImage with 40 KB of data).
//   round trip: ping-pong, reliable keep_last 1 (ddsperf's ping/pong QoS); median, p90, p99.
//   throughput: one way, writer as fast as it can, reliable keep_all and best effort;
//               samples/s, MB/s of payload, and the best-effort loss.
// The secured variant is the typed layer with both participants under DDS Security (Cyclone's
// builtin plugins: PKI-DH authentication, access control, AES-GCM), every topic's data and
// metadata encrypted as a deployment's commands and poses are (docs/security.md); credentials made
// for the run in a temporary directory.
// ddsperf (cyclonedds-tools) runs with the same payload size (`size N`: its KS topic is a
// seq, a key and an octet sequence, N counting all of it), waitset mode, same loopback config.
// ddsperf prints half the round trip per 1-s interval: the table shows it doubled, averaged over
// the intervals after the first (weighted by count).
//
// Run: bench_dds [--seconds S] [--rounds N] [--no-ddsperf]   (~65 s with the defaults S = 2, N = 1;
//      on a loaded machine use --rounds 3: per-figure medians over interleaved rounds)
// Internal roles (this binary run again as the other process): pong, source.
#include <dds/version.h>

#include <array>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>

#include "bench_common.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/serialized.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/security/store.hpp"

using namespace encircle;
using namespace encircle::dds;
using namespace std::chrono_literals;

namespace {

// Domains of this benchmark (typed and raw runs; ddsperf): Cyclone allows up to 232, the test
// suites use 20..219, bench_dds_loss 232.
constexpr int kLayerDomain = 230;
constexpr int kDdsperfDomain = 231;
constexpr std::size_t kImageBytes = 40'000;
constexpr const char* kStop = "stop";

using Pose = ros_msg::PoseWithCovarianceStamped;
using Image = ros_msg::CompressedImage;

// ---- payloads -----------------------------------------------------------------------------
void fill(Sample<Pose>& s) {
  fill_header(s->header, Time{0}, "world");
  s->pose.pose.position = {1.5, -0.25, 0.0};
  s->pose.pose.orientation = {0.0, 0.0, 0.38268343, 0.92387953};
  for (int i = 0; i < 36; ++i) s->pose.covariance[i] = (i % 7 == 0) ? 0.01 : 0.0;
}
void fill(Sample<Image>& s) {
  fill_header(s->header, Time{0}, "r1/camera");
  set_string(s->format, "jpeg");
  std::vector<std::uint8_t> data(kImageBytes);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<std::uint8_t>((i * 131) >> 3);
  assign_sequence(s->data, std::span<const std::uint8_t>(data));
}

// The sequence number rides in header.stamp (ROS headers have no seq field).
template <class T>
void set_seq(T& s, std::int64_t seq) {
  s.header.stamp = to_msg_time(Time{seq});
}
template <class T>
std::int64_t seq_of(const T& s) {
  return from_msg_time(s.header.stamp).ns;
}
template <class T>
bool is_stop(const T& s) {
  return view(s.header.frame_id) == kStop;
}

/// Serialized payload size (CDR without the 4-byte encapsulation header): ddsperf's `size`.
template <class T>
std::size_t payload_bytes() {
  Sample<T> s;
  fill(s);
  return serialize(TypeSupport<T>::descriptor(), &*s).size() - 4;
}

QosProfile reliable_keep_last_1() {
  QosProfile q;
  q.reliability = Reliability::kReliable;
  q.max_blocking_time = 10s;
  return q;
}
QosProfile stream_qos(bool reliable) {
  QosProfile q;
  q.reliability = reliable ? Reliability::kReliable : Reliability::kBestEffort;
  q.max_blocking_time = 10s;
  q.history = HistoryKind::kKeepAll;
  return q;
}

// The identity the participants of this process take in the secured variant ("" = plain).
std::string g_secured_identity;
constexpr const char* kSecurityDirEnv = "ENCIRCLE_BENCH_SECURITY_DIR";

ParticipantOptions loopback(int domain) {
  ParticipantOptions o;
  o.domain_id = static_cast<dds_domainid_t>(domain);
  o.cyclone_config = bench::loopback_config_path();
  if (!g_secured_identity.empty()) {
    const char* dir = std::getenv(kSecurityDirEnv);
    if (!dir) throw std::runtime_error(std::string("secured run without $") + kSecurityDirEnv);
    o.extra_config = security::participant_config(dir, g_secured_identity);
  }
  return o;
}

/// Credentials for the secured variant: identities "parent" and "child", both granted the
/// benchmark's topics, everything encrypted. Returns the directory (also put in the environment).
std::string make_security_dir() {
  char tmpl[] = "/tmp/encircle_bench_security_XXXXXX";
  if (!::mkdtemp(tmpl)) throw std::runtime_error("mkdtemp failed");
  const std::set<std::string> topics = {"rt/bench/ping", "rt/bench/pong", "rt/bench/tp"};
  std::map<std::string, security::Grant> grants;
  for (const char* id : {"parent", "child"}) grants[id] = {id, topics, topics};
  std::vector<security::TopicRule> rules;
  for (const auto& t : topics) rules.push_back({t, security::Protection::kEncrypt});
  rules.push_back({"*", security::Protection::kEncrypt});
  security::InitOptions o;
  o.dir = tmpl;
  o.days = 1;
  o.domain = kLayerDomain;
  security::init("bench-dds", grants, rules, o);
  ::setenv(kSecurityDirEnv, tmpl, 1);
  return tmpl;
}

const char* type_arg(const Pose*) {
  return "pose";
}
const char* type_arg(const Image*) {
  return "image";
}

// ---- the two APIs measured ----------------------------------------------------------------
// Both create the participant the same way (ParticipantOptions, loopback config) and convert
// QoS with dds::Qos; they differ on the data path only.
enum class Api { kTyped, kRaw, kSecured };  // kSecured: the typed layer, participants secured
const char* api_arg(Api a) {
  return a == Api::kTyped ? "typed" : a == Api::kRaw ? "raw" : "secured";
}

/// encircle's Writer<T> / Reader<T> (take() returns LoanedSamples, at most 64 per call).
template <class T>
struct TypedApi {
  struct Out {
    Writer<T> w;
    Out(Participant& p, const std::string& topic, const QosProfile& q) : w(p, topic, q) {}
    void write(const T& s) { w.write(s); }
    bool wait_for_readers(Duration t) { return w.wait_for_readers(1, t); }
    bool wait_for_acks(Duration t) { return w.wait_for_acks(t); }
  };
  struct In {
    Reader<T> r;
    In(Participant& p, const std::string& topic, const QosProfile& q) : r(p, topic, q) {}
    template <class F>
    int take_each(F&& f) {
      auto samples = r.take();
      for (const auto& x : samples) f(x.data);
      return samples.raw_count();
    }
    bool wait_for_data(Duration t) { return r.wait_for_data(t); }
    bool wait_for_writers(Duration t) { return r.wait_for_writers(1, t); }
  };
};

/// Cyclone's C calls directly, as ddsperf does: dds_write, dds_take of up to 256 loaned samples.
template <class T>
struct RawApi {
  struct Out {
    Entity topic, w;
    Out(Participant& p, const std::string& name, const QosProfile& q) {
      topic = Entity(check(dds_create_topic(p.handle(), TypeSupport<T>::descriptor(), name.c_str(),
                                            nullptr, nullptr),
                           "dds_create_topic", name));
      w = Entity(check(dds_create_writer(p.handle(), topic.get(), Qos(q).get(), nullptr),
                       "dds_create_writer", name));
    }
    void write(const T& s) { check(dds_write(w.get(), &s), "dds_write", "raw"); }
    bool wait_for_readers(Duration t) {
      return poll(
          [&] {
            dds_publication_matched_status_t st;
            return dds_get_publication_matched_status(w.get(), &st) == 0 && st.current_count > 0;
          },
          t);
    }
    bool wait_for_acks(Duration t) { return dds_wait_for_acks(w.get(), t.count()) == 0; }
  };
  struct In {
    static constexpr int kMax = 256;
    Entity topic, r, cond, ws;
    std::array<void*, kMax> buf{};
    std::array<dds_sample_info_t, kMax> info{};
    In(Participant& p, const std::string& name, const QosProfile& q) {
      topic = Entity(check(dds_create_topic(p.handle(), TypeSupport<T>::descriptor(), name.c_str(),
                                            nullptr, nullptr),
                           "dds_create_topic", name));
      r = Entity(check(dds_create_reader(p.handle(), topic.get(), Qos(q).get(), nullptr),
                       "dds_create_reader", name));
      cond = Entity(check(dds_create_readcondition(r.get(), DDS_ANY_STATE),
                          "dds_create_readcondition", name));
      ws = Entity(check(dds_create_waitset(p.handle()), "dds_create_waitset", name));
      check(dds_waitset_attach(ws.get(), cond.get(), 0), "dds_waitset_attach", name);
    }
    template <class F>
    int take_each(F&& f) {
      buf.fill(nullptr);
      const int n =
          check(dds_take(r.get(), buf.data(), info.data(), kMax, kMax), "dds_take", "raw");
      for (int i = 0; i < n; ++i) {
        if (info[i].valid_data) f(*static_cast<const T*>(buf[i]));
      }
      if (n > 0) dds_return_loan(r.get(), buf.data(), n);
      return n;
    }
    bool wait_for_data(Duration t) {
      return check(dds_waitset_wait(ws.get(), nullptr, 0, t.count()), "wait", "raw") > 0;
    }
    bool wait_for_writers(Duration t) {
      return poll(
          [&] {
            dds_subscription_matched_status_t st;
            return dds_get_subscription_matched_status(r.get(), &st) == 0 && st.current_count > 0;
          },
          t);
    }
  };
  template <class F>
  static bool poll(F&& done, Duration t) {
    const auto end = std::chrono::steady_clock::now() + t;
    while (!done()) {
      if (std::chrono::steady_clock::now() > end) return false;
      std::this_thread::sleep_for(1ms);
    }
    return true;
  }
};

// ---- child roles --------------------------------------------------------------------------
template <class T, template <class> class A>
int run_pong(int domain) {
  Participant p(loopback(domain));
  typename A<T>::In in(p, "rt/bench/ping", reliable_keep_last_1());
  typename A<T>::Out out(p, "rt/bench/pong", reliable_keep_last_1());
  const auto give_up = std::chrono::steady_clock::now() + 60s;
  bool stop = false;
  while (!stop && std::chrono::steady_clock::now() < give_up) {
    if (!in.wait_for_data(100ms)) continue;
    in.take_each([&](const T& s) {
      if (is_stop(s)) {
        stop = true;
      } else {
        out.write(s);
      }
    });
  }
  return stop ? 0 : 1;
}

template <class T, template <class> class A>
int run_source(int domain, bool reliable, double seconds) {
  Participant p(loopback(domain));
  typename A<T>::Out w(p, "rt/bench/tp", stream_qos(reliable));
  if (!w.wait_for_readers(10s)) return 2;
  Sample<T> s;
  fill(s);
  const auto end = std::chrono::steady_clock::now() + seconds_to_duration(seconds);
  std::int64_t seq = 0;
  while ((seq & 63) != 0 || std::chrono::steady_clock::now() < end) {
    set_seq(*s, seq++);
    w.write(*s);
  }
  if (reliable) w.wait_for_acks(5s);
  set_string(s->header.frame_id, kStop);
  for (int i = 0; i < 5; ++i) {  // best effort may lose one
    w.write(*s);
    std::this_thread::sleep_for(10ms);
  }
  std::printf("written %lld\n", static_cast<long long>(seq));
  return 0;
}

// ---- measurements (the parent's side) -----------------------------------------------------
struct Latency {
  double p50_us = std::nan(""), p90_us = std::nan(""), p99_us = std::nan("");
  std::size_t count = 0;
  std::size_t timeouts = 0;
};

template <class T, template <class> class A>
Latency measure_latency(Api api, double seconds) {
  Participant p(loopback(kLayerDomain));
  typename A<T>::Out ping(p, "rt/bench/ping", reliable_keep_last_1());
  typename A<T>::In pong(p, "rt/bench/pong", reliable_keep_last_1());
  bench::Child child({bench::self_exe(), "pong", type_arg(static_cast<T*>(nullptr)), api_arg(api),
                      std::to_string(kLayerDomain)});
  Latency out;
  if (!ping.wait_for_readers(10s) || !pong.wait_for_writers(10s)) {
    std::cerr << "latency: pong did not match\n" << child.output();
    return out;
  }
  Sample<T> s;
  fill(s);
  std::vector<double> rtt_us;
  const auto start = std::chrono::steady_clock::now();
  const auto measure_from = start + 300ms;  // warm-up: caches, first loans
  const auto end = measure_from + seconds_to_duration(seconds);
  std::int64_t seq = 0;
  for (auto now = start; now < end && rtt_us.size() < 500'000;
       now = std::chrono::steady_clock::now()) {
    set_seq(*s, ++seq);
    const auto t0 = std::chrono::steady_clock::now();
    ping.write(*s);
    bool got = false;
    while (!got) {
      if (!pong.wait_for_data(1s)) {
        ++out.timeouts;
        break;
      }
      pong.take_each([&](const T& x) { got |= seq_of(x) == seq; });
    }
    const auto t1 = std::chrono::steady_clock::now();
    if (got && t0 >= measure_from)
      rtt_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
  set_string(s->header.frame_id, kStop);
  ping.write(*s);
  child.wait(5s);
  out.count = rtt_us.size();
  out.p50_us = bench::percentile(rtt_us, 0.50);
  out.p90_us = bench::percentile(rtt_us, 0.90);
  out.p99_us = bench::percentile(rtt_us, 0.99);
  return out;
}

struct Throughput {
  double samples_per_s = std::nan("");
  double mb_per_s = std::nan("");
  double loss = std::nan("");  ///< fraction of the samples written in the window never received
};

template <class T, template <class> class A>
Throughput measure_throughput(Api api, bool reliable, double seconds) {
  constexpr auto kWarm = 500ms;
  Participant p(loopback(kLayerDomain));
  typename A<T>::In r(p, "rt/bench/tp", stream_qos(reliable));
  const double source_seconds = to_seconds(kWarm) + seconds + 0.5;
  bench::Child child({bench::self_exe(), "source", type_arg(static_cast<T*>(nullptr)), api_arg(api),
                      std::to_string(kLayerDomain), reliable ? "reliable" : "best_effort",
                      std::to_string(source_seconds)});
  Throughput out;
  if (!r.wait_for_writers(10s)) {
    std::cerr << "throughput: source did not match\n" << child.output();
    return out;
  }
  using Clock = std::chrono::steady_clock;
  std::optional<Clock::time_point> first;
  std::size_t n = 0;
  std::int64_t min_seq = INT64_MAX, max_seq = -1;
  bool stop = false;
  const auto give_up = Clock::now() + seconds_to_duration(source_seconds + 10.0);
  Clock::time_point now{};
  bool in_window = false;
  auto on_sample = [&](const T& x) {
    if (is_stop(x)) {
      stop = true;
      return;
    }
    if (!first) first = now;
    if (!in_window) return;
    ++n;
    min_seq = std::min(min_seq, seq_of(x));
    max_seq = std::max(max_seq, seq_of(x));
  };
  while (!stop && Clock::now() < give_up) {
    now = Clock::now();
    in_window =
        first && now >= *first + kWarm && now < *first + kWarm + seconds_to_duration(seconds);
    if (r.take_each(on_sample) == 0) {
      r.wait_for_data(100ms);
      if (child.wait(0ms) && r.take_each(on_sample) == 0) break;  // source gone, cache empty
    }
  }
  child.wait(10s);
  if (n == 0) return out;
  out.samples_per_s = static_cast<double>(n) / seconds;
  out.mb_per_s = out.samples_per_s * static_cast<double>(payload_bytes<T>()) / 1e6;
  out.loss = 1.0 - static_cast<double>(n) / static_cast<double>(max_seq - min_seq + 1);
  return out;
}

template <class T>
Latency latency(Api api, double seconds) {
  g_secured_identity = api == Api::kSecured ? "parent" : "";
  return api == Api::kRaw ? measure_latency<T, RawApi>(api, seconds)
                          : measure_latency<T, TypedApi>(api, seconds);
}
template <class T>
Throughput throughput(Api api, bool reliable, double seconds) {
  g_secured_identity = api == Api::kSecured ? "parent" : "";
  return api == Api::kRaw ? measure_throughput<T, RawApi>(api, reliable, seconds)
                          : measure_throughput<T, TypedApi>(api, reliable, seconds);
}

// ---- ddsperf ------------------------------------------------------------------------------
std::vector<std::string> tokens(const std::string& line) {
  std::vector<std::string> t;
  std::stringstream ss(line);
  for (std::string w; ss >> w;) t.push_back(w);
  return t;
}
// The number after keyword `key` (its n-th occurrence), NaN if absent. "42.47us" -> 42.47.
double after(const std::vector<std::string>& t, const std::string& key, int nth = 0) {
  for (std::size_t i = 0; i + 1 < t.size(); ++i) {
    if (t[i] == key && nth-- == 0) return std::strtod(t[i + 1].c_str(), nullptr);
  }
  return std::nan("");
}

std::vector<std::string> ddsperf_env() {
  return {"CYCLONEDDS_URI=file://" + bench::loopback_config_path()};
}

Latency ddsperf_latency(const std::string& ddsperf, std::size_t size, double seconds) {
  const std::string dom = std::to_string(kDdsperfDomain);
  const int dur = static_cast<int>(std::ceil(seconds)) + 1;
  bench::Child pong({ddsperf, "-i", dom, "-D", std::to_string(dur + 10), "pong", "waitset"},
                    ddsperf_env());
  std::this_thread::sleep_for(200ms);
  bench::Child ping({ddsperf, "-i", dom, "-D", std::to_string(dur), "-Qminmatch:1", "-Qinitwait:10",
                     "ping", "size", std::to_string(size), "waitset"},
                    ddsperf_env());
  ping.wait(std::chrono::seconds(dur + 15));
  pong.signal(SIGTERM);
  pong.wait(5s);
  // "[pid] 2.000  host:pid size 350 mean 46.2us min 7.5us 50% 42.5us 90% 63.6us 99% 113.1us max ...
  // cnt 10785"
  Latency out;
  double w = 0, s50 = 0, s90 = 0, s99 = 0;
  int line_no = 0;
  std::stringstream ss(ping.output());
  for (std::string line; std::getline(ss, line);) {
    const auto t = tokens(line);
    const double cnt = after(t, "cnt");
    if (std::isnan(cnt) || std::isnan(after(t, "50%"))) continue;
    if (line_no++ == 0) continue;  // first interval: discovery and warm-up
    w += cnt;
    s50 += cnt * after(t, "50%");
    s90 += cnt * after(t, "90%");
    s99 += cnt * after(t, "99%");
  }
  if (w == 0) {
    std::cerr << "ddsperf ping printed no latency:\n" << ping.output();
    return out;
  }
  out.count = static_cast<std::size_t>(w);
  out.p50_us = 2.0 * s50 / w;  // ddsperf reports half the round trip
  out.p90_us = 2.0 * s90 / w;
  out.p99_us = 2.0 * s99 / w;
  return out;
}

Throughput ddsperf_throughput(const std::string& ddsperf, std::size_t size, bool reliable,
                              double seconds) {
  const std::string dom = std::to_string(kDdsperfDomain);
  const int dur = static_cast<int>(std::ceil(seconds)) + 2;
  std::vector<std::string> common = {ddsperf, "-i", dom, "-D", std::to_string(dur), "-k", "all"};
  if (!reliable) common.push_back("-u");
  auto sub_args = common;
  sub_args.insert(sub_args.end(), {"sub", "waitset"});
  auto pub_args = common;
  pub_args.insert(pub_args.end(), {"pub", "size", std::to_string(size)});
  bench::Child sub(sub_args, ddsperf_env());
  std::this_thread::sleep_for(200ms);
  bench::Child pub(pub_args, ddsperf_env());
  pub.wait(std::chrono::seconds(dur + 15));
  sub.wait(std::chrono::seconds(10));
  // "[pid] 2.000  size 350 total 1234 lost 0 delta 1000 lost 0 rate 1000.00 kS/s 2800.00 Mb/s
  // (...)"
  std::vector<std::array<double, 3>> rows;  // rate kS/s, delta, lost delta
  std::stringstream ss(sub.output());
  for (std::string line; std::getline(ss, line);) {
    const auto t = tokens(line);
    const double rate = after(t, "rate");
    if (std::isnan(rate) || std::isnan(after(t, "delta"))) continue;
    rows.push_back({rate, after(t, "delta"), after(t, "lost", 1)});
  }
  Throughput out;
  if (rows.size() < 3) {
    std::cerr << "ddsperf sub printed too few intervals:\n" << sub.output();
    return out;
  }
  // Skip the first interval (discovery, start) and the last (the publisher stops inside it).
  double rate = 0, delta = 0, lost = 0;
  for (std::size_t i = 1; i + 1 < rows.size(); ++i) {
    rate += rows[i][0];
    delta += rows[i][1];
    lost += rows[i][2];
  }
  const double k = static_cast<double>(rows.size() - 2);
  out.samples_per_s = 1e3 * rate / k;
  out.mb_per_s = out.samples_per_s * static_cast<double>(size) / 1e6;
  out.loss = delta + lost > 0 ? lost / (delta + lost) : 0.0;
  return out;
}

// ---- report -------------------------------------------------------------------------------
std::string ratio(double a, double b) {
  return bench::cell(a / b, 5, 2);
}

double median_of(const std::vector<double>& v) {
  return bench::percentile(v, 0.5);
}
/// Per-figure median over rounds (each figure on its own: a round's p99 with another's p50).
Latency median(const std::vector<Latency>& v) {
  Latency m;
  std::vector<double> a, b, c;
  for (const auto& x : v) {
    a.push_back(x.p50_us);
    b.push_back(x.p90_us);
    c.push_back(x.p99_us);
    m.count += x.count;
    m.timeouts += x.timeouts;
  }
  m.p50_us = median_of(a);
  m.p90_us = median_of(b);
  m.p99_us = median_of(c);
  return m;
}
Throughput median(const std::vector<Throughput>& v) {
  Throughput m;
  std::vector<double> a, b, c;
  for (const auto& x : v) {
    a.push_back(x.samples_per_s);
    b.push_back(x.mb_per_s);
    c.push_back(x.loss);
  }
  m.samples_per_s = median_of(a);
  m.mb_per_s = median_of(b);
  m.loss = median_of(c);
  return m;
}

std::string load_average() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

int run_all(double seconds, int rounds, bool with_ddsperf) {
  const std::string ddsperf = with_ddsperf ? bench::find_program("ddsperf") : "";
  if (with_ddsperf && ddsperf.empty())
    std::cerr << "ddsperf not found on PATH (cyclonedds-tools): baseline skipped\n";
  const std::size_t pose_b = payload_bytes<Pose>(), image_b = payload_bytes<Image>();
  std::printf(
      "encircle typed DDS layer vs the raw C API (same types) vs ddsperf — Cyclone DDS %s, "
      "loopback\n"
      "(qos/cyclonedds-loopback.xml), two processes; machine: %s\n%.1f s per figure, median of %d "
      "round(s); load average at start %s\n\n",
      DDS_VERSION, bench::machine_description().c_str(), seconds, rounds, load_average().c_str());

  struct LatRow {
    std::string name;
    std::size_t bytes;
    Latency typed, raw, ref, secured;
  };
  const std::string security_dir = make_security_dir();
  std::vector<LatRow> lat = {{"pose", pose_b, {}, {}, {}, {}}, {"image", image_b, {}, {}, {}, {}}};
  for (auto& r : lat) {
    const bool pose = r.name == "pose";
    std::vector<Latency> typed, raw, ref, secured;
    for (int k = 0; k < rounds; ++k) {  // interleaved, so that background load hits all alike
      typed.push_back(pose ? latency<Pose>(Api::kTyped, seconds)
                           : latency<Image>(Api::kTyped, seconds));
      raw.push_back(pose ? latency<Pose>(Api::kRaw, seconds) : latency<Image>(Api::kRaw, seconds));
      if (!ddsperf.empty()) ref.push_back(ddsperf_latency(ddsperf, r.bytes, seconds));
      secured.push_back(pose ? latency<Pose>(Api::kSecured, seconds)
                             : latency<Image>(Api::kSecured, seconds));
    }
    r.typed = median(typed);
    r.raw = median(raw);
    r.secured = median(secured);
    if (!ref.empty()) r.ref = median(ref);
  }
  std::printf("round trip (us), reliable keep_last 1\n");
  std::printf(
      "sample  bytes |  typed layer p50/p90/p99  |  raw C API p50/p90/p99   |  ddsperf p50/p90/p99 "
      "    | typed/raw | typed/ddsperf\n");
  for (const auto& r : lat) {
    std::printf(
        "%-6s %6zu | %s %s %s | %s %s %s | %s %s %s | %s %s | %s %s\n", r.name.c_str(), r.bytes,
        bench::cell(r.typed.p50_us, 7, 1).c_str(), bench::cell(r.typed.p90_us, 7, 1).c_str(),
        bench::cell(r.typed.p99_us, 7, 1).c_str(), bench::cell(r.raw.p50_us, 7, 1).c_str(),
        bench::cell(r.raw.p90_us, 7, 1).c_str(), bench::cell(r.raw.p99_us, 7, 1).c_str(),
        bench::cell(r.ref.p50_us, 7, 1).c_str(), bench::cell(r.ref.p90_us, 7, 1).c_str(),
        bench::cell(r.ref.p99_us, 7, 1).c_str(), ratio(r.typed.p50_us, r.raw.p50_us).c_str(),
        ratio(r.typed.p99_us, r.raw.p99_us).c_str(), ratio(r.typed.p50_us, r.ref.p50_us).c_str(),
        ratio(r.typed.p99_us, r.ref.p99_us).c_str());
  }
  std::printf("  (round trips: typed %zu / %zu, raw %zu / %zu; timeouts: typed %zu / %zu)\n",
              lat[0].typed.count, lat[1].typed.count, lat[0].raw.count, lat[1].raw.count,
              lat[0].typed.timeouts, lat[1].typed.timeouts);
  std::printf(
      "\nround trip (us), reliable keep_last 1, DDS Security (authenticated, access-controlled, "
      "data and metadata encrypted) vs plain, typed layer both\n");
  std::printf(
      "sample  bytes |  secured p50/p90/p99      |  plain p50/p90/p99       | secured/plain p50 "
      "p99\n");
  for (const auto& r : lat) {
    std::printf(
        "%-6s %6zu | %s %s %s | %s %s %s | %s %s\n", r.name.c_str(), r.bytes,
        bench::cell(r.secured.p50_us, 7, 1).c_str(), bench::cell(r.secured.p90_us, 7, 1).c_str(),
        bench::cell(r.secured.p99_us, 7, 1).c_str(), bench::cell(r.typed.p50_us, 7, 1).c_str(),
        bench::cell(r.typed.p90_us, 7, 1).c_str(), bench::cell(r.typed.p99_us, 7, 1).c_str(),
        ratio(r.secured.p50_us, r.typed.p50_us).c_str(),
        ratio(r.secured.p99_us, r.typed.p99_us).c_str());
  }
  std::printf("  (round trips: secured %zu / %zu; timeouts %zu / %zu)\n", lat[0].secured.count,
              lat[1].secured.count, lat[0].secured.timeouts, lat[1].secured.timeouts);

  struct TpRow {
    std::string name;
    std::size_t bytes;
    bool reliable;
    Throughput typed, raw, ref, secured;
  };
  std::vector<TpRow> tp = {{"pose", pose_b, true, {}, {}, {}, {}},
                           {"pose", pose_b, false, {}, {}, {}, {}},
                           {"image", image_b, true, {}, {}, {}, {}},
                           {"image", image_b, false, {}, {}, {}, {}}};
  for (auto& r : tp) {
    const bool pose = r.name == "pose";
    std::vector<Throughput> typed, raw, ref, secured;
    for (int k = 0; k < rounds; ++k) {
      typed.push_back(pose ? throughput<Pose>(Api::kTyped, r.reliable, seconds)
                           : throughput<Image>(Api::kTyped, r.reliable, seconds));
      raw.push_back(pose ? throughput<Pose>(Api::kRaw, r.reliable, seconds)
                         : throughput<Image>(Api::kRaw, r.reliable, seconds));
      if (!ddsperf.empty())
        ref.push_back(ddsperf_throughput(ddsperf, r.bytes, r.reliable, seconds));
      secured.push_back(pose ? throughput<Pose>(Api::kSecured, r.reliable, seconds)
                             : throughput<Image>(Api::kSecured, r.reliable, seconds));
    }
    r.typed = median(typed);
    r.raw = median(raw);
    r.secured = median(secured);
    if (!ref.empty()) r.ref = median(ref);
  }
  std::printf("\nthroughput, one way, writer as fast as it can (kS/s, MB/s, %% lost)\n");
  std::printf(
      "sample QoS          |  typed layer            |  raw C API              |  ddsperf          "
      "      | typed/raw | typed/ddsperf\n");
  for (const auto& r : tp) {
    auto three = [](const Throughput& t) {
      return bench::cell(t.samples_per_s / 1e3, 7, 1) + bench::cell(t.mb_per_s, 8, 1) +
             bench::cell(100.0 * t.loss, 7, 1);
    };
    std::printf("%-6s %-13s | %s | %s | %s | %s     | %s\n", r.name.c_str(),
                r.reliable ? "reliable" : "best effort", three(r.typed).c_str(),
                three(r.raw).c_str(), three(r.ref).c_str(),
                ratio(r.typed.samples_per_s, r.raw.samples_per_s).c_str(),
                ratio(r.typed.samples_per_s, r.ref.samples_per_s).c_str());
  }
  std::printf(
      "\nthroughput, one way, DDS Security (everything encrypted) vs plain, typed layer both "
      "(kS/s, MB/s, %% lost)\n");
  std::printf(
      "sample QoS          |  secured                |  plain                  | secured/plain\n");
  for (const auto& r : tp) {
    auto three = [](const Throughput& t) {
      return bench::cell(t.samples_per_s / 1e3, 7, 1) + bench::cell(t.mb_per_s, 8, 1) +
             bench::cell(100.0 * t.loss, 7, 1);
    };
    std::printf("%-6s %-13s | %s | %s | %s\n", r.name.c_str(),
                r.reliable ? "reliable" : "best effort", three(r.secured).c_str(),
                three(r.typed).c_str(),
                ratio(r.secured.samples_per_s, r.typed.samples_per_s).c_str());
  }
  std::error_code ec;
  std::filesystem::remove_all(security_dir, ec);
  std::printf(
      "\nThroughput QoS: keep_all on both sides (reliable: max_blocking_time 10 s). MB/s counts "
      "payload bytes\n"
      "(1 MB = 1e6 B); best-effort loss = 1 - received / written over the window (the receiver "
      "cannot keep up).\n"
      "ddsperf types: KeyedSeq (seq, key, octet sequence) of the same payload size; its latency "
      "figures are its\n"
      "per-second percentiles of half the round trip, doubled and count-weighted over the "
      "intervals after the\n"
      "first. The system needs per robot: 30 images/s (1.2 MB/s) and 30 poses/s. Load average at "
      "end: %s\n",
      load_average().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::vector<std::string> args(argv + 1, argv + argc);
    if (args.size() == 4 && args[0] == "pong") {
      const bool pose = args[1] == "pose", typed = args[2] != "raw";
      if (args[2] == "secured") g_secured_identity = "child";
      const int d = std::stoi(args[3]);
      if (pose) return typed ? run_pong<Pose, TypedApi>(d) : run_pong<Pose, RawApi>(d);
      return typed ? run_pong<Image, TypedApi>(d) : run_pong<Image, RawApi>(d);
    }
    if (args.size() == 6 && args[0] == "source") {
      const bool pose = args[1] == "pose", typed = args[2] != "raw";
      if (args[2] == "secured") g_secured_identity = "child";
      const int d = std::stoi(args[3]);
      const bool rel = args[4] == "reliable";
      const double s = std::stod(args[5]);
      if (pose)
        return typed ? run_source<Pose, TypedApi>(d, rel, s) : run_source<Pose, RawApi>(d, rel, s);
      return typed ? run_source<Image, TypedApi>(d, rel, s) : run_source<Image, RawApi>(d, rel, s);
    }
    double seconds = 2.0;
    int rounds = 1;
    bool with_ddsperf = true;
    for (std::size_t i = 0; i < args.size(); ++i) {
      if (args[i] == "--seconds" && i + 1 < args.size()) {
        seconds = std::stod(args[++i]);
      } else if (args[i] == "--rounds" && i + 1 < args.size()) {
        rounds = std::stoi(args[++i]);
      } else if (args[i] == "--no-ddsperf") {
        with_ddsperf = false;
      } else {
        std::cerr << "usage: bench_dds [--seconds S] [--rounds N] [--no-ddsperf]\n";
        return 2;
      }
    }
    if (!(seconds > 0.0 && seconds <= 20.0) || rounds < 1 || rounds > 9) {
      std::cerr << "bench_dds: --seconds must be in (0, 20], --rounds in [1, 9]\n";
      return 2;
    }
    return run_all(seconds, rounds, with_ddsperf);
  } catch (const std::exception& e) {
    std::cerr << "bench_dds: " << e.what() << "\n";
    return 1;
  }
}
