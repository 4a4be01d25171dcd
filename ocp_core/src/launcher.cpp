// Multi-process lockstep: the launcher forks one `ocp container` per process of the descriptor,
// prefixes their output with the process name, drives the clock and supervises the children.
//
// Protocol (topics in the run's partition):
//   /ocp/clock/ack  ClockAck{tick = kTickReady}  each container, once all its ports matched
//   /ocp/clock/tick ClockTick{k, t_k}            master, when every container acked tick k-1
//   /ocp/clock/ack  ClockAck{k}                  each container, after running tick k and
//                                                 after its readers acknowledged its samples
//   /ocp/clock/tick ClockTick{stop = true}       master, at the end
// So a tick starts only when every sample of the previous one is in its readers' histories,
// which makes a distributed run see exactly what a single-process run sees.
#include <ocp/launcher.hpp>

#include <ocp/dds.hpp>
#include <ocp/security.hpp>
#include <ocp/msg/clock_traits.hpp>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>

#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <mutex>
#include <random>
#include <stdexcept>
#include <thread>

namespace ocp {

namespace dds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

namespace {

struct Child {
  std::string name;
  pid_t pid = -1;
  int out_fd = -1;         // the child's stdout and stderr
  std::string partial;     // an unfinished output line
  bool exited = false;
  int status = 0;
  std::uint32_t id = 0;    // fnv1a32 of the name, as in ClockAck.process_id
  bool ready = false;
  std::uint64_t acked = UINT64_MAX;  // last tick acknowledged
  std::map<std::uint32_t, std::uint64_t> written;  // topic id -> samples written so far
  std::chrono::steady_clock::time_point last_heard{};  // real time: its last acknowledgement (heartbeat)
  bool silent = false;                                 // reported as silent, not heard since
};

std::mutex g_print;

void print_line(const std::string& prefix, const std::string& line) {
  std::lock_guard<std::mutex> lock(g_print);
  std::fprintf(stdout, "[%s] %s\n", prefix.c_str(), line.c_str());
  std::fflush(stdout);
}

std::string describe_status(int status) {
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    const char* name = sigabbrev_np(sig);
    return "was killed by signal " + std::to_string(sig) + " (SIG" + (name ? name : "?") + ")";
  }
  return "ended (status " + std::to_string(status) + ")";
}

/// Forks `argv`; the child gets its own process group (the launcher forwards signals), dies
/// with the launcher (PR_SET_PDEATHSIG) and writes stdout and stderr into one pipe.
Child spawn(const std::string& name, const std::vector<std::string>& argv) {
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error("pipe: " + std::string(std::strerror(errno)));
  const pid_t parent = getpid();
  std::vector<char*> args;  // made before the fork: the child only calls async-signal-safe functions
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork: " + std::string(std::strerror(errno)));
  if (pid == 0) {
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);  // the launcher died before prctl took effect
    dup2(fds[1], STDOUT_FILENO);
    dup2(fds[1], STDERR_FILENO);
    // Nothing else of the launcher's goes along: its DDS sockets, its shared-memory lock files.
    close_range(3, ~0U, 0);
    execv(args[0], args.data());
    std::fprintf(stderr, "exec %s: %s\n", args[0], std::strerror(errno));
    _exit(127);
  }
  close(fds[1]);
  Child c;
  c.name = name;
  c.pid = pid;
  c.out_fd = fds[0];
  c.id = detail::fnv1a32(name);
  return c;
}

class Supervisor {
 public:
  explicit Supervisor(std::vector<Child>& children) : children_(children) {
    reader_ = std::thread([this] { pump(); });
  }
  ~Supervisor() {
    stop_ = true;
    if (reader_.joinable()) reader_.join();
  }

  /// Reaps children that ended; returns the first one that ended unexpectedly, or nullptr.
  Child* reap() {
    for (auto& c : children_) {
      if (c.exited) continue;
      int st = 0;
      const pid_t r = waitpid(c.pid, &st, WNOHANG);
      if (r == c.pid) {
        c.exited = true;
        c.status = st;
        if (!expected_) return &c;
      }
    }
    return nullptr;
  }
  void expect_exits() { expected_ = true; }

  bool all_exited() {
    reap();
    for (const auto& c : children_)
      if (!c.exited) return false;
    return true;
  }

  void signal_all(int sig) {
    for (auto& c : children_)
      if (!c.exited) kill(c.pid, sig);
  }

  /// Waits up to `timeout` for every child to end; true if they all did.
  bool wait_all(std::chrono::milliseconds timeout) {
    const auto end = Clock::now() + timeout;
    while (Clock::now() < end) {
      if (all_exited()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return all_exited();
  }

  /// SIGTERM, then SIGKILL for the ones that do not end within 2 s; reaps all.
  void stop_all() {
    expect_exits();
    signal_all(SIGTERM);
    if (!wait_all(std::chrono::milliseconds(2000))) {
      signal_all(SIGKILL);
      wait_all(std::chrono::milliseconds(2000));
    }
  }

 private:
  void pump() {
    std::vector<pollfd> fds;
    while (true) {
      fds.clear();
      for (auto& c : children_)
        if (c.out_fd >= 0) fds.push_back({c.out_fd, POLLIN, 0});
      if (fds.empty()) {
        if (stop_) return;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        continue;
      }
      const int n = poll(fds.data(), fds.size(), 50);
      if (n <= 0) {
        if (stop_) flush_all();
        if (stop_) return;
        continue;
      }
      for (const auto& p : fds) {
        if (!(p.revents & (POLLIN | POLLHUP | POLLERR))) continue;
        for (auto& c : children_) {
          if (c.out_fd != p.fd) continue;
          char buf[4096];
          const ssize_t r = read(c.out_fd, buf, sizeof buf);
          if (r <= 0) {
            if (!c.partial.empty()) print_line(c.name, c.partial);
            c.partial.clear();
            close(c.out_fd);
            c.out_fd = -1;
            continue;
          }
          c.partial.append(buf, static_cast<std::size_t>(r));
          for (std::size_t nl; (nl = c.partial.find('\n')) != std::string::npos;) {
            std::string line = c.partial.substr(0, nl);
            if (!line.empty() && line.back() == '\r') line.pop_back();
            print_line(c.name, line);
            c.partial.erase(0, nl + 1);
          }
        }
      }
    }
  }
  void flush_all() {
    for (auto& c : children_)
      if (!c.partial.empty()) {
        print_line(c.name, c.partial);
        c.partial.clear();
      }
  }

  std::vector<Child>& children_;
  std::thread reader_;
  std::atomic<bool> stop_{false};
  bool expected_ = false;
};

/// The clock master's DDS side: a participant in the run's partition, the tick writer and the
/// acknowledgement reader.
struct Master {
  dds::DomainParticipant* participant = nullptr;
  dds::DataWriter* tick_writer = nullptr;
  dds::DataReader* ack_reader = nullptr;
  std::uint64_t seq = 0;

  Master(int domain, const std::string& partition, const DeploymentConfig& cfg) {
    const std::string& name = cfg.name;
    DdsOptions o;
    apply_dds_config(cfg.dds, o);
    apply_security(cfg, kLauncherIdentity, o);
    o.participant_name = name + "/launcher";
    o.participant_id = 0;
    participant = dds::DomainParticipantFactory::get_instance()->create_participant(
        domain, participant_qos(o));
    if (participant == nullptr) throw std::runtime_error("cannot create the master's participant");
    log_entity_created("participant " + o.participant_name + " domain " + std::to_string(domain));
    dds::TypeSupport tt(new TypeSupport<msg::ClockTick>::PubSubType());
    dds::TypeSupport at(new TypeSupport<msg::ClockAck>::PubSubType());
    tt.register_type(participant, TypeSupport<msg::ClockTick>::kName);
    at.register_type(participant, TypeSupport<msg::ClockAck>::kName);
    auto* ttopic = participant->create_topic("/ocp/clock/tick", TypeSupport<msg::ClockTick>::kName,
                                             dds::TOPIC_QOS_DEFAULT);
    auto* atopic = participant->create_topic("/ocp/clock/ack", TypeSupport<msg::ClockAck>::kName,
                                             dds::TOPIC_QOS_DEFAULT);
    dds::PublisherQos pq = dds::PUBLISHER_QOS_DEFAULT;
    dds::SubscriberQos sq = dds::SUBSCRIBER_QOS_DEFAULT;
    pq.partition().push_back(partition.c_str());
    sq.partition().push_back(partition.c_str());
    // Best effort, repaired by the protocol (dds_binding.cpp, bind_clock, explains why).
    tick_writer = participant->create_publisher(pq)->create_datawriter(ttopic, writer_qos(64, false));
    ack_reader = participant->create_subscriber(sq)->create_datareader(atopic, reader_qos(256, false));
    if (tick_writer == nullptr || ack_reader == nullptr)
      throw std::runtime_error("cannot create the clock writer or reader");
  }
  ~Master() {
    participant->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant);
  }

  void send(std::uint64_t tick, TimeNs t, bool stop, const std::vector<Child>& children) {
    msg::ClockTick m;
    m.header().stamp_ns(t);
    m.header().seq(seq++);
    m.tick(tick);
    m.time_ns(t);
    m.stop(stop);
    std::map<std::uint32_t, std::uint64_t> total;
    for (const auto& c : children)
      for (const auto& [topic, n] : c.written) total[topic] += n;
    for (const auto& [topic, n] : total) {
      msg::TopicCount tc;
      tc.topic_id(topic);
      tc.count(n);
      m.written().push_back(tc);
    }
    tick_writer->write(&m);
  }
};

bool is_fastdds_segment(const std::string& name) {
  return name.rfind("fastrtps_", 0) == 0 || name.rfind("fast_datasharing_", 0) == 0 ||
         name.rfind("sem.fastrtps_", 0) == 0;
}

std::set<std::string> shm_segments() {
  std::set<std::string> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/dev/shm", ec))
    if (is_fastdds_segment(e.path().filename().string())) out.insert(e.path().string());
  return out;
}

/// Files under /dev/shm that some live process other than this one has mapped. (Fast DDS keeps
/// the segments of peers it wrote to mapped for the life of the process, also after its
/// participant is gone; the launcher is about to exit, so its own mappings do not count.)
std::set<std::string> mapped_segments() {
  std::set<std::string> out;
  std::error_code ec;
  const std::string self = std::to_string(getpid());
  for (const auto& p : std::filesystem::directory_iterator("/proc", ec)) {
    const std::string pid = p.path().filename().string();
    if (pid.empty() || !std::isdigit(static_cast<unsigned char>(pid[0])) || pid == self) continue;
    std::ifstream maps(p.path() / "maps");
    for (std::string line; std::getline(maps, line);) {
      const auto pos = line.find("/dev/shm/");
      if (pos == std::string::npos) continue;
      std::string f = line.substr(pos);
      const auto del = f.find(" (deleted)");
      if (del != std::string::npos) f.erase(del);
      out.insert(f);
    }
  }
  return out;
}

/// After a process of the run died: removes the Fast DDS segments created during the run that
/// no live process maps any more (a killed process cannot remove its own). Returns how many.
/// The segment a Fast DDS side file belongs to: "X_el" (its lock file, never mapped) and
/// "sem.X_mutex" (a named semaphore) go with X.
std::string segment_of(const std::string& path) {
  std::string f = path;
  if (f.size() > 3 && f.compare(f.size() - 3, 3, "_el") == 0) f.erase(f.size() - 3);
  const auto slash = f.rfind('/');
  if (f.compare(slash + 1, 4, "sem.") == 0) {
    f.erase(slash + 1, 4);
    if (f.size() > 6 && f.compare(f.size() - 6, 6, "_mutex") == 0) f.erase(f.size() - 6);
  }
  return f;
}

std::size_t clean_segments(const std::set<std::string>& before) {
  const auto mapped = mapped_segments();
  std::size_t n = 0;
  for (const auto& f : shm_segments()) {
    // A side file lives as long as its segment is in use by someone.
    if (before.count(f) || mapped.count(f) || mapped.count(segment_of(f))) continue;
    std::error_code ec;
    if (std::filesystem::remove(f, ec)) ++n;
  }
  return n;
}

}  // namespace

int launch_distributed(const DeploymentConfig& cfg, const LaunchOptions& opts) {
  std::random_device rd;
  const std::string run_id = "ocp-" + std::to_string(rd());
  const int domain = opts.domain >= 0 ? opts.domain : cfg.domain;
  const double stop_s = opts.stop_after_s > 0 ? opts.stop_after_s : cfg.stop.after_s;
  const std::uint64_t last_tick =
      stop_s > 0 ? static_cast<std::uint64_t>(std::ceil(stop_s * cfg.clock.tick_hz - 1e-9)) : UINT64_MAX;
  const auto period = static_cast<TimeNs>(std::llround(1e9 / cfg.clock.tick_hz));

  if (!opts.quiet) {
    std::string placement;
    for (const auto& [p, comps] : cfg.processes) {
      placement += " " + p + "[";
      for (std::size_t i = 0; i < comps.size(); ++i) placement += (i ? "," : "") + comps[i];
      placement += "]";
    }
    char mode[64];
    if (cfg.clock.mode == ClockConfig::Mode::kRealtime)
      std::snprintf(mode, sizeof mode, "real time x%g", cfg.clock.speed > 0 ? cfg.clock.speed : 1.0);
    else
      std::snprintf(mode, sizeof mode, "lockstep at %g Hz", cfg.clock.tick_hz);
    std::fprintf(stderr, "%s: %zu processes:%s; %s, domain %d\n", cfg.name.c_str(),
                 cfg.processes.size(), placement.c_str(), mode, domain);
  }

  const std::set<std::string> segments_before = shm_segments();
  auto master_ptr = std::make_unique<Master>(domain, run_id, cfg);
  Master& master = *master_ptr;
  std::vector<Child> children;
  children.reserve(cfg.processes.size());
  int participant_id = 0;
  for (const auto& [p, comps] : cfg.processes) {
    std::vector<std::string> argv = {opts.exe, "container", opts.file, "--process", p,
                                     "--run-id", run_id, "--domain", std::to_string(domain),
                                     "--participant-id", std::to_string(++participant_id),
                                     "--match-timeout", std::to_string(opts.match_timeout_s)};
    for (const auto& s : opts.sets) {
      argv.push_back("--set");
      argv.push_back(s);
    }
    if (!opts.trace_path.empty()) {
      argv.push_back("--trace");
      argv.push_back(opts.trace_path + "." + p);
    }
    if (!opts.output_dir.empty()) {
      argv.push_back("--out");
      argv.push_back(opts.output_dir);
    }
    if (opts.quiet) argv.push_back("--quiet");
    children.push_back(spawn(p, argv));
  }
  Supervisor sup(children);
  if (!opts.quiet) {
    std::string started;
    for (const auto& c : children)
      started += (started.empty() ? "" : ", ") + c.name + " (pid " + std::to_string(c.pid) + ")";
    std::fprintf(stderr, "%s: started %s\n", cfg.name.c_str(), started.c_str());
  }

  int exit_code = 0;
  std::string failure;
  auto fail = [&](const std::string& why) {
    if (failure.empty()) failure = why;
    exit_code = 1;
  };
  auto check_children = [&]() -> bool {
    if (Child* dead = sup.reap()) {
      fail("process " + dead->name + " " + describe_status(dead->status));
      return false;
    }
    return true;
  };
  // Takes every acknowledgement that arrived; marks readiness and the last tick per process.
  bool stop_requested = false;
  auto take_acks = [&]() {
    msg::ClockAck a;
    dds::SampleInfo info;
    while (master.ack_reader->take_next_sample(&a, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      for (auto& c : children) {
        if (c.id != a.process_id()) continue;
        c.last_heard = Clock::now();
        if (a.tick() == msg::kTickReady) {
          c.ready = true;
        } else {
          c.acked = a.tick();
          for (const auto& tc : a.written()) c.written[tc.topic_id()] = tc.count();
        }
      }
      stop_requested = stop_requested || a.stop_requested();
      if (a.failed()) exit_code = 1;
    }
  };

  const auto wall0 = Clock::now();
  // 1. Every container connected and every port matched.
  const auto ready_deadline = wall0 + std::chrono::duration<double>(opts.match_timeout_s + 5.0);
  while (failure.empty()) {
    if (!check_children()) break;
    if (opts.interrupted && opts.interrupted->load()) {
      fail("interrupted before the start");
      break;
    }
    take_acks();
    bool all = true;
    for (const auto& c : children) all = all && c.ready;
    if (all) break;
    if (Clock::now() > ready_deadline) {
      std::string who;
      for (const auto& c : children)
        if (!c.ready) who += " " + c.name;
      fail("processes not ready after " + std::to_string(opts.match_timeout_s + 5.0) + " s:" + who);
      break;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  // Both clock topics matched from the master's side too, before the first tick.
  while (failure.empty()) {
    dds::PublicationMatchedStatus st;
    master.tick_writer->get_publication_matched_status(st);
    dds::SubscriptionMatchedStatus sr;
    master.ack_reader->get_subscription_matched_status(sr);
    const int n = static_cast<int>(children.size());
    if (st.current_count >= n && sr.current_count >= n) break;
    if (!check_children()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }

  if (failure.empty() && !opts.quiet)
    std::fprintf(stderr, "%s: all %zu processes ready after %.2f s; %s\n", cfg.name.c_str(),
                 children.size(), std::chrono::duration<double>(Clock::now() - wall0).count(),
                 cfg.clock.mode == ClockConfig::Mode::kRealtime ? "starting" : "ticking");

  // 2. Real time: one tick names the shared epoch (CLOCK_MONOTONIC, 100 ms ahead), the next
  //    one ends the run; meanwhile the launcher only supervises.
  if (cfg.clock.mode == ClockConfig::Mode::kRealtime && failure.empty()) {
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    const TimeNs epoch = static_cast<TimeNs>(ts.tv_sec) * kNsPerS + ts.tv_nsec + 100'000'000;
    for (int i = 0; i < 3; ++i) {  // best effort: send the go three times
      master.send(0, epoch, false, children);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    const double speed = cfg.clock.speed > 0 ? cfg.clock.speed : 1.0;
    // The run's time 0 is the epoch (steady_clock is CLOCK_MONOTONIC here): times the launcher
    // prints are the containers' run times.
    const auto t0 = Clock::time_point(std::chrono::nanoseconds(epoch));
    std::string reason = "stop.after_s reached";
    std::string lost;  // optional processes that ended
    std::uint64_t stalls = 0;  // silences reported
    while (true) {
      const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count() * speed;
      if (stop_s > 0 && elapsed >= stop_s) break;
      // In real time a container ends with status 0 only when one of its components asked the
      // run to stop (ground end_mission, an event-based stop): the others are stopped, not
      // failed. Any other end is a failure.
      if (Child* dead = sup.reap()) {
        // A clean exit is a component's stop request (the run ends as usual); an optional
        // process that crashed or was killed is reported and the others run on.
        const bool clean_exit = WIFEXITED(dead->status) && WEXITSTATUS(dead->status) == 0;
        const bool optional = !clean_exit && std::find(cfg.optional_processes.begin(), cfg.optional_processes.end(),
                                                       dead->name) != cfg.optional_processes.end();
        if (optional) {
          // supervision.optional: reported, its segments removed, the others run on.
          exit_code = 1;
          lost += (lost.empty() ? "" : ", ") + dead->name;
          std::fprintf(stderr, "%s: process %s %s at t = %.2f s; the others keep running (supervision.optional)\n",
                       cfg.name.c_str(), dead->name.c_str(), describe_status(dead->status).c_str(), elapsed);
          const std::size_t removed = clean_segments(segments_before);
          if (removed > 0 && !opts.quiet)
            std::fprintf(stderr, "%s: removed %zu shared-memory segments left by %s\n", cfg.name.c_str(), removed,
                         dead->name.c_str());
          if (sup.all_exited()) break;
          continue;
        }
        if (WIFEXITED(dead->status) && WEXITSTATUS(dead->status) == 0) {
          reason = "stop requested by a component (process " + dead->name + " ended)";
        } else {
          fail("process " + dead->name + " " + describe_status(dead->status));
        }
        break;
      }
      if (opts.interrupted && opts.interrupted->load()) {
        reason = "interrupted";
        break;
      }
      take_acks();
      // Liveness: each container acknowledges every 100 ms in real time (its heartbeat); one
      // silent for supervision.stall_report_s is reported by name, and again when heard.
      const auto heard_now = Clock::now();
      for (auto& c : children) {
        if (c.exited) continue;
        const double silent_s = std::chrono::duration<double>(heard_now - std::max(c.last_heard, t0)).count();
        if (!c.silent && silent_s > cfg.stall_report_s) {
          c.silent = true;
          ++stalls;
          std::fprintf(stderr, "%s: warning: process %s silent for %.1f s at t = %.2f s (stopped or hung?)\n",
                       cfg.name.c_str(), c.name.c_str(), silent_s, elapsed);
        } else if (c.silent && silent_s < 0.5) {
          c.silent = false;
          std::fprintf(stderr, "%s: process %s heard again at t = %.2f s\n", cfg.name.c_str(), c.name.c_str(), elapsed);
        }
      }
      if (stop_requested) {
        reason = "stop requested by a component";
        break;
      }
      if (opts.progress) {
        std::fprintf(stderr, "\r%s: t = %.1f s (real time)   ", cfg.name.c_str(), elapsed);
        std::fflush(stderr);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    const double wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
    bool ok = failure.empty();
    if (ok) {
      sup.expect_exits();
      bool all = false;
      for (int i = 0; i < 200 && !all; ++i) {  // best effort: repeat the stop until they end
        master.send(1, 0, true, children);
        all = sup.wait_all(std::chrono::milliseconds(50));
      }
      if (!all) {
        fail("processes did not exit after the stop");
        ok = false;
      }
    }
    if (!ok) sup.stop_all();
    master_ptr.reset();
    if (!ok) clean_segments(segments_before);
    for (const auto& c : children)
      if (c.exited && (!WIFEXITED(c.status) || WEXITSTATUS(c.status) != 0)) exit_code = 1;
    if (!failure.empty())
      std::fprintf(stderr, "%s: error: %s; stopped the other processes\n", cfg.name.c_str(), failure.c_str());
    if (!lost.empty()) reason += "; lost " + lost;
    if (stalls > 0) reason += "; " + std::to_string(stalls) + " silence(s) reported";
    std::printf("%s: %.3f s in real time (x%g) across %zu processes; %s\n", cfg.name.c_str(), wall_s,
                speed, children.size(), failure.empty() ? reason.c_str() : "failed");
    std::fflush(stdout);
    // Interrupted and shut down cleanly: the conventional status of a SIGINT, as in lockstep.
    if (exit_code == 0 && reason == "interrupted") return 130;
    return exit_code;
  }

  // 2. Ticks.
  dds::WaitSet ack_waitset;
  master.ack_reader->get_statuscondition().set_enabled_statuses(dds::StatusMask::data_available());
  ack_waitset.attach_condition(master.ack_reader->get_statuscondition());
  const auto ticks0 = Clock::now();
  auto next_progress = ticks0;
  std::uint64_t k = 0;
  std::uint64_t stalls = 0;  // ticks reported as stalled (supervision.stall_report_s)
  std::string stop_reason;
  for (; failure.empty() && k < last_tick; ++k) {
    const TimeNs t = static_cast<TimeNs>(k) * period;
    if (cfg.clock.speed > 0)
      std::this_thread::sleep_until(ticks0 + std::chrono::nanoseconds(static_cast<std::int64_t>(static_cast<double>(t) / cfg.clock.speed)));
    master.send(k, t, false, children);
    const auto sent = Clock::now();
    bool stall_reported = false;
    auto last_check = sent;
    auto last_send = sent;
    for (int spin = 0;; ++spin) {
      take_acks();
      bool all = true;
      for (const auto& c : children) all = all && c.acked == k;
      if (all) break;
      if (opts.interrupted && opts.interrupted->load()) {
        stop_reason = "interrupted";
        break;
      }
      const auto now = Clock::now();
      if (now - last_send > std::chrono::milliseconds(20)) {  // lost tick or lost ack
        master.send(k, t, false, children);
        last_send = now;
      }
      if (now - last_check > std::chrono::milliseconds(2)) {
        last_check = now;
        if (!check_children()) break;
        const double waited = std::chrono::duration<double>(now - sent).count();
        if (waited > cfg.stall_report_s && !stall_reported) {
          // Reported, not fatal: a process stopped (SIGSTOP), swapped out or in a long task.
          std::string who;
          for (const auto& c : children)
            if (c.acked != k) who += " " + c.name;
          std::fprintf(stderr, "%s: warning: tick %" PRIu64 " (t = %.2f s) not acknowledged for %.1f s by:%s (stopped or hung?)\n",
                       cfg.name.c_str(), k, to_seconds(t), waited, who.c_str());
          stall_reported = true;
          ++stalls;
        }
        if (waited > cfg.stall_fail_s) {
          std::string who;
          for (const auto& c : children)
            if (c.acked != k) who += " " + c.name;
          char within[32];
          std::snprintf(within, sizeof within, "%g", cfg.stall_fail_s);
          fail("tick " + std::to_string(k) + " not acknowledged within " + within + " s by:" + who);
          break;
        }
      }
      if (spin > 50) {
        dds::ConditionSeq active;
        ack_waitset.wait(active, eprosima::fastrtps::Duration_t(0, 1'000'000));
      }
    }
    if (!failure.empty() || !stop_reason.empty()) break;
    if (opts.progress && Clock::now() >= next_progress) {
      std::fprintf(stderr, "\r%s: t = %.1f s%s%.1f s, tick %" PRIu64 "   ", cfg.name.c_str(),
                   to_seconds(t), stop_s > 0 ? " / " : "", stop_s, k);
      std::fflush(stderr);
      next_progress = Clock::now() + std::chrono::milliseconds(200);
    }
    if (stop_requested) {
      stop_reason = "stop requested by a component";
      ++k;
      break;
    }
    if (opts.interrupted && opts.interrupted->load()) {  // checked every tick
      stop_reason = "interrupted";
      ++k;
      break;
    }
  }
  if (stop_reason.empty()) stop_reason = "stop.after_s reached";
  const double wall_s = std::chrono::duration<double>(Clock::now() - ticks0).count();
  if (opts.progress) std::fputc('\n', stderr);

  // 3. Shutdown, in order: the last tick tells containers to stop; then they exit.
  bool clean = failure.empty();
  if (clean) {
    sup.expect_exits();
    bool all = false;
    for (int i = 0; i < 200 && !all; ++i) {  // best effort: repeat the last tick until they end
      master.send(k, static_cast<TimeNs>(k) * period, true, children);
      all = sup.wait_all(std::chrono::milliseconds(50));
    }
    if (!all) {
      fail("processes did not exit after the last tick");
      clean = false;
    }
  }
  if (!clean) sup.stop_all();
  for (const auto& c : children) {
    if (c.exited && WIFEXITED(c.status) && WEXITSTATUS(c.status) != 0 && exit_code == 0) exit_code = 1;
    if (c.exited && WIFSIGNALED(c.status)) exit_code = 1;
  }
  // The master's participant maps the other processes' segments too: it goes first.
  master_ptr.reset();
  if (!clean) {
    const std::size_t removed = clean_segments(segments_before);
    if (removed > 0 && !opts.quiet)
      std::fprintf(stderr, "%s: removed %zu shared-memory segments left by the stopped processes\n",
                   cfg.name.c_str(), removed);
  }

  if (!failure.empty()) {
    std::fprintf(stderr, "%s: error: %s; stopped the other processes\n", cfg.name.c_str(), failure.c_str());
  }
  const double logical_s = to_seconds(static_cast<TimeNs>(k) * period);
  const bool interrupted = stop_reason == "interrupted";
  if (stalls > 0) stop_reason += "; " + std::to_string(stalls) + " stalled tick(s) reported";
  std::printf("%s: %" PRIu64 " ticks, %.3f s logical in %.3f s wall (%.1fx real time) across %zu processes; %s\n",
              cfg.name.c_str(), k, logical_s, wall_s, wall_s > 0 ? logical_s / wall_s : 0.0,
              children.size(), failure.empty() ? stop_reason.c_str() : "failed");
  std::fflush(stdout);
  // Interrupted and shut down cleanly: the conventional status of a SIGINT.
  if (exit_code == 0 && interrupted) return 130;
  return exit_code;
}

}  // namespace ocp
