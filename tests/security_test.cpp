// DDS Security through the `ocp` executable: `ocp security init` (its files checked with the
// openssl command, an independent implementation), the descriptor check of those files, a
// secured run that records what the unsecured run records, and intruders on the same host,
// written for the test with Fast DDS directly: without a certificate, with a certificate whose
// permissions do not let it write, and with permissions forged by another authority. Each test
// uses its own DDS domain.
#include <ocp/dds.hpp>
#include <ocp/mcap.hpp>
#include <ocp/mcap_compare.hpp>
#include <ocp/msg/ground_traits.hpp>
#include <ocp/msg/vehicle_traits.hpp>
#include <ocp/serialized_port.hpp>

#include "exe_util.hpp"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <gtest/gtest.h>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace {

using ocp::test::run;
using ocp::test::slurp;
using ocp::test::start;
using ocp::test::wait_exit;

namespace fs = std::filesystem;
namespace dds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

const std::string kSrc = OCP_SOURCE_DIR;

std::string tmp(const std::string& name) { return ocp::test::scratch("ocp_sec_", name); }

std::string write(const std::string& name, const std::string& text) {
  const std::string p = tmp(name);
  std::ofstream(p) << text;
  return p;
}

/// The exit status of a shell command (the openssl command line), its output in `out`.
int shell(const std::string& cmd, const std::string& out) {
  const int st = std::system((cmd + " >" + out + " 2>&1").c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128;
}

/// ground_and_target (three processes: aircraft, avionics, ground) secured, with `extra` lines.
std::string secured(const std::string& name, const std::string& dir, const std::string& extra = "") {
  return write(name, "extends: " + kSrc + "/tests/data/ground_and_target.yaml\n"
                     "security: {dir: " + dir + "}\n" + extra);
}

std::set<std::string> topics_in(const std::string& permissions_xml, const std::string& rule) {
  const std::string text = slurp(permissions_xml);
  const auto a = text.find("<" + rule + ">"), b = text.find("</" + rule + ">");
  std::set<std::string> s;
  if (a == std::string::npos) return s;
  const std::string part = text.substr(a, b - a);
  const std::regex topic("<topic>([^<]*)</topic>");
  for (auto it = std::sregex_iterator(part.begin(), part.end(), topic); it != std::sregex_iterator(); ++it)
    s.insert((*it)[1]);
  return s;
}

TEST(Security, InitMakesFilesOpensslVerifiesWithPermissionsFromTheWiring) {
  const std::string dir = tmp("init_files");
  const std::string file = secured("init.yaml", dir);
  ASSERT_EQ(run({"security", "init", file}, tmp("init.out")), 0) << slurp(tmp("init.out"));
  const std::vector<std::string> ids = {"aircraft", "avionics", "ground", "_all", "_launcher", "_observer"};
  for (const auto& id : ids) {
    const std::string d = dir + "/" + id;
    EXPECT_EQ(shell("openssl verify -CAfile " + dir + "/ca.pem " + d + "/cert.pem", tmp("v.out")), 0)
        << id << ": " << slurp(tmp("v.out"));
    EXPECT_EQ(shell("openssl smime -verify -text -in " + d + "/permissions.p7s -CAfile " + dir +
                        "/ca.pem -out " + tmp("content.xml"), tmp("s.out")), 0)
        << id << ": " << slurp(tmp("s.out"));
    // What is signed is the permissions document beside it.
    std::string signed_text = slurp(tmp("content.xml"));
    signed_text.erase(std::remove(signed_text.begin(), signed_text.end(), '\r'), signed_text.end());
    EXPECT_EQ(signed_text, slurp(d + "/permissions.xml")) << id;
    struct stat st {};
    ASSERT_EQ(::stat((d + "/key.pem").c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0600u) << id;
    EXPECT_NE(slurp(d + "/permissions.xml").find("<subject_name>CN=ground_and_target." + id + "</subject_name>"),
              std::string::npos) << id;
  }
  EXPECT_EQ(shell("openssl smime -verify -text -in " + dir + "/governance.p7s -CAfile " + dir + "/ca.pem -out /dev/null",
                  tmp("g.out")), 0) << slurp(tmp("g.out"));
  // A process may publish exactly what its components write, plus its health and clock
  // acknowledgements; the ground station cannot write surface commands, the avionics no
  // ground commands, the observer nothing.
  EXPECT_EQ(topics_in(dir + "/avionics/permissions.xml", "publish"),
            (std::set<std::string>{"/ap/status", "/ap/surfaces", "/ocp/clock/ack", "/ocp/health", "/tracker/target"}));
  EXPECT_EQ(topics_in(dir + "/ground/permissions.xml", "publish"),
            (std::set<std::string>{"/ground/commands", "/ground/obstacles", "/ocp/clock/ack", "/ocp/health"}));
  EXPECT_EQ(topics_in(dir + "/aircraft/permissions.xml", "subscribe"),
            (std::set<std::string>{"/ap/surfaces", "/ground/commands", "/ocp/clock/tick", "/sim/state"}));
  EXPECT_EQ(topics_in(dir + "/_launcher/permissions.xml", "publish"), (std::set<std::string>{"/ocp/clock/tick"}));
  EXPECT_TRUE(topics_in(dir + "/_observer/permissions.xml", "publish").empty());
  EXPECT_EQ(topics_in(dir + "/_observer/permissions.xml", "subscribe"), (std::set<std::string>{"*"}));
  // Run again: the authority is kept, the identities are new.
  const std::string ca = slurp(dir + "/ca.pem"), cert = slurp(dir + "/ground/cert.pem");
  ASSERT_EQ(run({"security", "init", file}, tmp("init2.out")), 0) << slurp(tmp("init2.out"));
  EXPECT_EQ(slurp(dir + "/ca.pem"), ca);
  EXPECT_NE(slurp(dir + "/ground/cert.pem"), cert);
  // Without the authority's key beside its certificate: refused, nothing overwritten.
  fs::rename(dir + "/ca_key.pem", tmp("ca_key_elsewhere.pem"));
  EXPECT_EQ(run({"security", "init", file}, tmp("init3.out")), 1);
  EXPECT_NE(slurp(tmp("init3.out")).find("has no ca_key.pem beside it"), std::string::npos) << slurp(tmp("init3.out"));
  EXPECT_EQ(slurp(dir + "/ca.pem"), ca);
}

TEST(Security, MissingStaleOrTamperedFilesStopTheStartAtTheSecurityKey) {
  const std::string dir = tmp("check_files");
  const std::string file = secured("check.yaml", dir);
  const std::string loc = file + ":2:";  // the security: line
  const std::string entities = tmp("entities.log");
  setenv("OCP_ENTITY_LOG", entities.c_str(), 1);
  // No files yet.
  EXPECT_EQ(run({"launch", file, "--domain", "90", "-q"}, tmp("c1.out")), 2);
  EXPECT_NE(slurp(tmp("c1.out")).find(loc), std::string::npos) << slurp(tmp("c1.out"));
  EXPECT_NE(slurp(tmp("c1.out")).find("security.dir: expected a directory made by `ocp security init`"),
            std::string::npos) << slurp(tmp("c1.out"));
  ASSERT_EQ(run({"security", "init", file}, tmp("c2.out")), 0) << slurp(tmp("c2.out"));
  EXPECT_EQ(run({"validate", file}, tmp("c3.out")), 0) << slurp(tmp("c3.out"));
  // The wiring changed since: the tracker writes another topic.
  EXPECT_EQ(run({"validate", file, "--set", "components.tracker.ports.target=/tracker/other"}, tmp("c4.out")), 2);
  EXPECT_NE(slurp(tmp("c4.out")).find("the wiring now needs 'avionics publish /tracker/other', which the permissions do not grant"),
            std::string::npos) << slurp(tmp("c4.out"));
  // Permissions edited after signing: the signature no longer verifies.
  {
    std::string p7s = slurp(dir + "/ground/permissions.p7s");
    const auto at = p7s.find("<topic>/ground/commands</topic>");
    ASSERT_NE(at, std::string::npos);
    p7s.replace(at, 31, "<topic>/ap/surfaces</topic>    ");
    std::ofstream(dir + "/ground/permissions.p7s") << p7s;
  }
  EXPECT_EQ(run({"launch", file, "--domain", "90", "-q"}, tmp("c5.out")), 2);
  EXPECT_NE(slurp(tmp("c5.out")).find("does not verify against the deployment's CA"), std::string::npos)
      << slurp(tmp("c5.out"));
  unsetenv("OCP_ENTITY_LOG");
  EXPECT_EQ(slurp(entities), "");  // nothing was started
}

TEST(Security, ASecuredRunInThreeProcessesOrOneRecordsWhatTheUnsecuredRunRecords) {
  const std::string record = "record: {topics: [\"*\"], exclude: [/ocp/health], file: all.mcap, process: ground}\n";
  const std::string file = secured("recorded.yaml", tmp("recorded_files"), record);
  const std::string plain = write("plain.yaml", "extends: " + kSrc + "/tests/data/ground_and_target.yaml\n" + record);
  ASSERT_EQ(run({"security", "init", file}, tmp("r0.out")), 0) << slurp(tmp("r0.out"));
  ASSERT_EQ(run({"launch", file, "--domain", "91", "--out", tmp("secured_run"), "-q"}, tmp("r1.out")), 0)
      << slurp(tmp("r1.out"));
  ASSERT_EQ(run({"launch", plain, "--domain", "91", "--out", tmp("plain_run"), "-q", "--single-process"}, tmp("r2.out")), 0)
      << slurp(tmp("r2.out"));
  // And in one process: the single-process identity (every component's topics).
  ASSERT_EQ(run({"launch", file, "--domain", "91", "--out", tmp("secured_single"), "-q", "--single-process"}, tmp("r3.out")), 0)
      << slurp(tmp("r3.out"));
  const std::string a = tmp("secured_run") + "/all.mcap", b = tmp("plain_run") + "/all.mcap";
  const ocp::CompareResult cmp = ocp::compare_recordings(a, b);
  EXPECT_TRUE(cmp.equal) << cmp.report();
  const ocp::CompareResult single = ocp::compare_recordings(tmp("secured_single") + "/all.mcap", b);
  EXPECT_TRUE(single.equal) << single.report();
  ocp::McapReader r(a);
  std::uint64_t states = 0;
  r.read({.topics = {"/sim/state"}}, [&](const ocp::McapMessageView&) { ++states; });
  EXPECT_EQ(states, 4510u);
}

constexpr std::uint32_t kIntruder = 0xBADBAD;

/// A participant of the test's own, in every partition (as an attacker on this host would
/// be): reads the vehicle state, writes ground commands (stop the autopilot) and surface
/// commands (full aileron) at 50 Hz.
struct Intruder {
  dds::DomainParticipant* participant = nullptr;
  dds::DataReader* state = nullptr;
  dds::DataWriter* commands = nullptr;
  dds::DataWriter* surfaces = nullptr;
  std::uint64_t states_read = 0;

  Intruder(int domain, ocp::DdsOptions o) {
    o.participant_name = "intruder";
    participant = dds::DomainParticipantFactory::get_instance()->create_participant(domain, ocp::participant_qos(o));
    if (participant == nullptr) throw std::runtime_error("no intruder participant");
    dds::TypeSupport st(new ocp::TypeSupport<ocp::msg::VehicleState>::PubSubType());
    dds::TypeSupport gc(new ocp::TypeSupport<ocp::msg::GroundCommand>::PubSubType());
    dds::TypeSupport cs(new ocp::TypeSupport<ocp::msg::ControlSurfaces>::PubSubType());
    st.register_type(participant, ocp::TypeSupport<ocp::msg::VehicleState>::kName);
    gc.register_type(participant, ocp::TypeSupport<ocp::msg::GroundCommand>::kName);
    cs.register_type(participant, ocp::TypeSupport<ocp::msg::ControlSurfaces>::kName);
    dds::PublisherQos pq = dds::PUBLISHER_QOS_DEFAULT;
    dds::SubscriberQos sq = dds::SUBSCRIBER_QOS_DEFAULT;
    pq.partition().push_back("*");
    sq.partition().push_back("*");
    auto* pub = participant->create_publisher(pq);
    auto* sub = participant->create_subscriber(sq);
    auto* t_state = participant->create_topic("/sim/state", ocp::TypeSupport<ocp::msg::VehicleState>::kName, dds::TOPIC_QOS_DEFAULT);
    auto* t_cmd = participant->create_topic("/ground/commands", ocp::TypeSupport<ocp::msg::GroundCommand>::kName, dds::TOPIC_QOS_DEFAULT);
    auto* t_surf = participant->create_topic("/ap/surfaces", ocp::TypeSupport<ocp::msg::ControlSurfaces>::kName, dds::TOPIC_QOS_DEFAULT);
    if (t_state) state = sub->create_datareader(t_state, ocp::reader_qos(256, false));
    // Reliable: the deployment's readers of topics between processes are.
    if (t_cmd) commands = pub->create_datawriter(t_cmd, ocp::writer_qos(16, true));
    if (t_surf) surfaces = pub->create_datawriter(t_surf, ocp::writer_qos(16, true));
  }
  ~Intruder() {
    participant->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant);
  }

  void act(std::uint64_t k, ocp::TimeNs stamp) {
    if (commands) {
      ocp::msg::GroundCommand c;
      c.header().stamp_ns(stamp);
      c.header().seq(k);
      c.header().source_id(kIntruder);
      c.command(ocp::msg::kCmdStopComponent);
      c.command_id(static_cast<std::uint32_t>(9000 + k));
      c.target("autopilot");
      commands->write(&c);
    }
    if (surfaces) {
      ocp::msg::ControlSurfaces s;
      s.header().stamp_ns(stamp);
      s.header().seq(k);
      s.header().source_id(kIntruder);
      s.aileron_rad(0.35);
      s.thrust_n(0.0);
      surfaces->write(&s);
    }
    if (state) {
      ocp::msg::VehicleState v;
      dds::SampleInfo info;
      while (state->take_next_sample(&v, &info) == ReturnCode_t::RETCODE_OK)
        if (info.valid_data) ++states_read;
    }
  }
};

struct Attack {
  int exit_status = -1;
  std::string output;
  std::uint64_t injected_commands = 0;  ///< intruder samples in the deployment's recording
  std::uint64_t injected_surfaces = 0;
};

/// Runs `file` in real time (three processes, 6 s) with the intruders acting throughout, and
/// counts the intruders' samples the deployment's recorder received.
Attack attack(const std::string& file, const std::string& out, int domain, std::vector<Intruder*> intruders) {
  Attack a;
  const pid_t pid = start({"launch", file, "--domain", std::to_string(domain), "--out", out, "-q",
                           "--set", "clock.mode=realtime", "--set", "clock.speed=1", "--stop-after", "6"},
                          out + ".txt");
  const auto t0 = Clock::now();
  int st = 0;
  for (std::uint64_t k = 0;; ++k) {
    const pid_t done = waitpid(pid, &st, WNOHANG);
    if (done == pid) break;
    const ocp::TimeNs stamp = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count();
    for (Intruder* i : intruders) i->act(k, stamp);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  a.exit_status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  a.output = slurp(out + ".txt");
  if (!fs::exists(out + "/attacked.mcap")) return a;
  ocp::McapReader r(out + "/attacked.mcap");
  r.read({}, [&](const ocp::McapMessageView& m) {
    std::vector<std::uint8_t> bytes(m.data, m.data + m.size);
    std::uint32_t source = 0;
    if (!ocp::read_header(bytes, nullptr, nullptr, &source) || source != kIntruder) return;
    const std::string& topic = m.channel->topic;
    (topic == "/ground/commands" ? a.injected_commands : a.injected_surfaces)++;
  });
  return a;
}

TEST(Security, IntrudersWithoutACertificateOrPermissionNeitherReadNorInject) {
  const std::string record = "record: {topics: [/ground/commands, /ap/surfaces], file: attacked.mcap, process: aircraft}\n";
  const std::string dir = tmp("attack_files");
  const std::string file = secured("attacked.yaml", dir, record);
  const std::string plain = write("attacked_plain.yaml", "extends: " + kSrc + "/tests/data/ground_and_target.yaml\n" + record);
  ASSERT_EQ(run({"security", "init", file}, tmp("a0.out")), 0) << slurp(tmp("a0.out"));

  // The same intruder, unsecured deployment: it reads the state and is obeyed (the test can fail).
  {
    ocp::DdsOptions o;
    o.participant_id = 20;
    Intruder open(92, o);
    const Attack a = attack(plain, tmp("open_run"), 92, {&open});
    EXPECT_EQ(a.exit_status, 0) << a.output;
    EXPECT_GT(open.states_read, 100u);
    EXPECT_GT(a.injected_commands, 10u);
    EXPECT_GT(a.injected_surfaces, 10u);
  }

  // A second authority and permissions it signed for the observer's certificate, granting
  // everything: made with the openssl command, as an attacker would.
  const std::string rogue = tmp("rogue");
  fs::create_directories(rogue);
  ASSERT_EQ(shell("openssl ecparam -name prime256v1 -genkey -noout -out " + rogue + "/ca_key.pem && "
                  "openssl req -new -x509 -key " + rogue + "/ca_key.pem -out " + rogue + "/ca.pem -days 2 "
                  "-subj /CN=rogue -addext keyUsage=critical,keyCertSign,digitalSignature", tmp("rogue.out")), 0)
      << slurp(tmp("rogue.out"));
  std::string forged = slurp(dir + "/_observer/permissions.xml");
  forged.replace(forged.find("<subscribe>"), 0,
                 "<publish><topics><topic>*</topic></topics><partitions><partition>*</partition></partitions></publish>\n");
  std::ofstream(rogue + "/permissions.xml") << forged;
  for (const std::string doc : {"permissions", "governance"}) {
    const std::string in = doc == "permissions" ? rogue + "/permissions.xml" : dir + "/governance.xml";
    ASSERT_EQ(shell("openssl smime -sign -text -in " + in + " -out " + rogue + "/" + doc + ".p7s -signer " + rogue +
                        "/ca.pem -inkey " + rogue + "/ca_key.pem", tmp("sign.out")), 0)
        << slurp(tmp("sign.out"));
  }

  ocp::DdsOptions none;  // no certificate at all
  none.participant_id = 21;
  ocp::DdsOptions observer;  // the deployment's observer: may read, not write
  observer.participant_id = 22;
  observer.security.ca = dir + "/ca.pem";
  observer.security.certificate = dir + "/_observer/cert.pem";
  observer.security.private_key = dir + "/_observer/key.pem";
  observer.security.governance = dir + "/governance.p7s";
  observer.security.permissions = dir + "/_observer/permissions.p7s";
  // The observer's identity (its certificate is genuine), with permissions of its own making:
  // it validates them against the authority that signed them, the deployment's participants
  // against the deployment's.
  ocp::DdsOptions forger = observer;
  forger.participant_id = 23;
  forger.security.permissions_ca = rogue + "/ca.pem";
  forger.security.governance = rogue + "/governance.p7s";
  forger.security.permissions = rogue + "/permissions.p7s";

  Intruder a(93, none), b(93, observer), c(93, forger);
  // Access control refuses the observer's writers where they are made.
  EXPECT_EQ(b.commands, nullptr);
  EXPECT_EQ(b.surfaces, nullptr);
  ASSERT_NE(b.state, nullptr);
  ASSERT_NE(c.commands, nullptr);  // the forger's own permissions let it make them
  const Attack r = attack(file, tmp("secured_attack"), 93, {&a, &b, &c});
  EXPECT_EQ(r.exit_status, 0) << r.output;
  EXPECT_EQ(a.states_read, 0u);
  EXPECT_EQ(c.states_read, 0u);
  EXPECT_GT(b.states_read, 100u);  // a participant with permission to read does
  EXPECT_EQ(r.injected_commands, 0u);
  EXPECT_EQ(r.injected_surfaces, 0u);
  EXPECT_EQ(r.output.find("stopped by ground command"), std::string::npos) << r.output;
  // Each process's health names the refusals.
  for (const char* p : {"[aircraft] health warning: DDS Security refused", "[avionics] health warning: DDS Security refused",
                        "[ground] health warning: DDS Security refused"})
    EXPECT_NE(r.output.find(p), std::string::npos) << p << "\n" << r.output;
}

}  // namespace
