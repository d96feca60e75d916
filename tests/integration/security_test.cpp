// DDS Security on the service (issue 12 section 5), with real processes: objrec-service --security, and the
// command-line tools with and without an identity folder of scripts/make-security.sh.
//   - a participant without credentials sees none of the secured service's endpoints and gets no answer;
//   - a recognizer identity gets answers, but its enrolment is refused (NOT_PERMITTED), the database unchanged;
//   - an enroller identity enrols;
//   - an identity of another CA is rejected (no service found);
//   - the packets of a request on loopback do not carry the cloud in clear text (a packet socket on lo sees it
//     with a plain service, as a control, and not with the secured one).
#include "support/service_fixture.hpp"

#include "objrec/dds/dds.hpp"
#include "objrec/dds/dds_config.hpp"
#include "objrec/dds/settings.hpp"

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <linux/filter.h>
#include <linux/if_ether.h>
#include <linux/if_packet.h>
#include <net/if.h>
#include <netinet/ip.h>
#include <netinet/udp.h>
#include <sys/socket.h>

#include <atomic>
#include <cstring>
#include <fstream>
#include <random>

#ifndef OBJREC_MAKE_SECURITY
#error "OBJREC_MAKE_SECURITY must name scripts/make-security.sh"
#endif

namespace objrec::itest {
namespace {

constexpr int kDomainBase = 28;
const Watchdog watchdog(std::chrono::seconds(280));

class DdsSecurity : public ::testing::Test {
 protected:
  void SetUp() override {
    dataset = makeDatabase(smallSpec(), tmp);
    domain = testDomain(kDomainBase);
    for (const char* dir : {"sec", "rogue"}) {
      const ProcessResult r = runProcess("bash " + q(OBJREC_MAKE_SECURITY) + " " + q(tmp / dir), tmp.path());
      ASSERT_EQ(r.exit_code, 0) << r.err;
    }
  }
  void TearDown() override { expectCleanStop(service); }

  void startSecured(int d) {
    service = std::make_unique<ServiceProcess>(
        ServiceOptions{tmp / "models.db", d, 2, 16, {"--security", tmp / "sec/service"}, tmp / "service.log"});
  }
  std::string dds(int d, const std::string& identity) const {
    return " --domain " + std::to_string(d) + " --interface lo" +
           (identity.empty() ? std::string() : " --security " + q(tmp / identity));
  }
  ProcessResult recognize(int d, const std::string& identity, const std::string& file, int timeout_ms) {
    return runProcess(std::string(OBJREC_RECOGNIZE_EXE) + dds(d, identity) + " --timeout-ms " +
                          std::to_string(timeout_ms) + " " + q(file), tmp.path());
  }
  ProcessResult enroll(int d, const std::string& identity, const std::string& args) {
    return runProcess(std::string(OBJREC_ENROLL_EXE) + " --service" + dds(d, identity) + " --timeout-ms 20000 " + args,
                      tmp.path());
  }
  /// A frame of an enrolled view of the dataset, to enrol again under another name.
  std::string someFrame() const {
    for (const auto& e : fs::recursive_directory_iterator(fs::path(dataset) / "models"))
      if (e.path().extension() == ".pcd") return e.path().string();
    return "";
  }

  TempDir tmp{"security"};
  std::string dataset;
  int domain = 0;
  std::unique_ptr<ServiceProcess> service;
};

/// The topics of the endpoints a plain participant of this process discovers on `domain` within `wait`.
std::vector<std::string> discoveredTopics(int domain, std::chrono::milliseconds wait) {
  dds::DdsSettings s;
  s.domain_id = domain;
  s.network_interface = "lo";
  dds::Participant p(dds::Domain::acquire(s));
  std::vector<std::string> topics;
  for (dds_entity_t builtin : {DDS_BUILTIN_TOPIC_DCPSPUBLICATION, DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION}) {
    dds::Entity reader(dds::check(dds_create_reader(p.get(), builtin, nullptr, nullptr), "dds_create_reader"), "builtin");
    const auto end = std::chrono::steady_clock::now() + wait;
    while (std::chrono::steady_clock::now() < end) {
      void* samples[16] = {nullptr};
      dds_sample_info_t infos[16];
      const dds_return_t n = dds_take(reader.get(), samples, infos, 16, 16);
      for (dds_return_t i = 0; i < n; ++i)
        if (infos[i].valid_data) topics.push_back(static_cast<dds_builtintopic_endpoint_t*>(samples[i])->topic_name);
      if (n > 0) dds_return_loan(reader.get(), samples, n);
      std::this_thread::sleep_for(50ms);
    }
  }
  return topics;
}

TEST_F(DdsSecurity, OnlyCredentialedIdentitiesSeeTheServiceAndOnlyEnrollersEnrol) {
  startSecured(domain);
  const Query query = readQueries(dataset).front();
  // The recognizer: answered, as a plain service would answer (waits for the service's start-up).
  const ProcessResult ok = recognize(domain, "sec/recognizer", query.file, 30000);
  ASSERT_EQ(ok.exit_code, 0) << ok.err << service->log();
  EXPECT_NE(ok.out.find("\"object\":\"" + query.object + "\""), std::string::npos) << ok.out;

  // No credentials: nothing of the service is discovered, and a request finds no service (exit code 7).
  for (const std::string& t : discoveredTopics(domain, 3s))
    EXPECT_EQ(t.rfind("objrec/", 0), std::string::npos) << "a participant without credentials discovered " << t;
  const ProcessResult plain = recognize(domain, "", query.file, 4000);
  EXPECT_EQ(plain.exit_code, 7) << plain.out << plain.err;
  const ProcessResult plain_list = runProcess(std::string(OBJREC_ENROLL_EXE) + " --service" + dds(domain, "") +
                                                  " --timeout-ms 4000 list", tmp.path());
  EXPECT_NE(plain_list.exit_code, 0) << plain_list.out;

  // Another CA's identity: rejected at authentication.
  const ProcessResult rogue = recognize(domain, "rogue/recognizer", query.file, 4000);
  EXPECT_EQ(rogue.exit_code, 7) << rogue.out << rogue.err;
  // Our CA's recognizer certificate with the enroller's permissions: the permissions name another subject.
  fs::create_directories(tmp / "mixed");
  for (const char* f : dds::kSecurityFiles)
    fs::copy_file(fs::path(tmp / (std::string(f) == "permissions.p7s" ? "sec/enroller" : "sec/recognizer")) / f,
                  fs::path(tmp / "mixed") / f);
  const ProcessResult mixed = recognize(domain, "mixed", query.file, 4000);
  EXPECT_NE(mixed.exit_code, 0) << mixed.out;

  // The config file may name the folder instead (relative to the file).
  {
    std::ofstream cfg(tmp / "recognizer.yaml");
    cfg << "dds:\n  security: sec/recognizer\n";
  }
  const ProcessResult by_config = runProcess(std::string(OBJREC_RECOGNIZE_EXE) + dds(domain, "") + " --config " +
                                                 q(tmp / "recognizer.yaml") + " --timeout-ms 20000 " + q(query.file),
                                             tmp.path());
  EXPECT_EQ(by_config.exit_code, 0) << by_config.out << by_config.err;

  // The recognizer may not enrol; the enroller may.
  const std::string frame = someFrame();
  ASSERT_FALSE(frame.empty());
  const ProcessResult refused = enroll(domain, "sec/recognizer", "add --object intruder --view v1 " + q(frame));
  EXPECT_NE(refused.exit_code, 0) << refused.out;
  EXPECT_NE((refused.out + refused.err).find("NOT_PERMITTED"), std::string::npos) << refused.out << refused.err;
  const ProcessResult added = enroll(domain, "sec/enroller", "add --object operator_obj --view v1 " + q(frame));
  EXPECT_EQ(added.exit_code, 0) << added.out << added.err;
  const ProcessResult list = enroll(domain, "sec/enroller", "list");
  ASSERT_EQ(list.exit_code, 0) << list.err;
  EXPECT_NE(list.out.find("operator_obj"), std::string::npos) << list.out;
  EXPECT_EQ(list.out.find("intruder"), std::string::npos) << list.out;
  EXPECT_NE(service->log().find("event=security"), std::string::npos);
}

TEST(DdsSecurityConfig, TheFolderComesFromTheOptionOrTheConfigFileAndEveryFileIsChecked) {
  TempDir tmp("security-config");
  {
    std::ofstream cfg(tmp / "objrec.yaml");
    cfg << "recognition:\n  input:\n    max_points: 1000\ndds:\n  security: ids/recognizer\n";
  }
  // The main config and the stereo section still read the file; dds.security is relative to it.
  EXPECT_EQ(loadConfig(tmp / "objrec.yaml").recognition.input.max_points, 1000u);
  EXPECT_EQ(dds::loadDdsFileSettings(tmp / "objrec.yaml").security, (fs::path(tmp.path()) / "ids/recognizer").string());
  EXPECT_EQ(dds::chooseSecurityFolder("/x", tmp / "objrec.yaml"), "/x");
  EXPECT_EQ(dds::chooseSecurityFolder("", ""), "");
  try {
    dds::parseDdsFileSettings("dds:\n  secuirty: x\n", "t.yaml");
    ADD_FAILURE() << "an unknown key was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'dds.secuirty'"), std::string::npos) << e.what();
  }
  // A folder missing a file is refused before Cyclone is asked, naming the file.
  fs::create_directories(fs::path(tmp / "ids/recognizer"));
  try {
    dds::securityXml(tmp / "ids/recognizer");
    ADD_FAILURE() << "an empty folder was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::Config);
    EXPECT_NE(std::string(e.what()).find("identity_ca.pem is missing"), std::string::npos) << e.what();
  }
}

/// Captures the UDP payloads on loopback addressed to `domain`'s ports (7400 + 250 d .. + 249) while running.
class LoopbackCapture {
 public:
  explicit LoopbackCapture(int domain) : lo_port_(7400 + 250 * domain), hi_port_(lo_port_ + 249) {
    fd_ = ::socket(AF_PACKET, SOCK_DGRAM, htons(ETH_P_IP));
    if (fd_ < 0) {
      error_ = std::string("packet socket: ") + std::strerror(errno);
      return;
    }
    // Only UDP to this domain's ports reaches the socket (a classic BPF filter on the IP header), so that other
    // tests' loopback traffic (64 MiB requests) cannot fill its buffer while this thread is not scheduled.
    sock_filter code[] = {
        BPF_STMT(BPF_LD + BPF_B + BPF_ABS, 9),                              // IP protocol
        BPF_JUMP(BPF_JMP + BPF_JEQ + BPF_K, IPPROTO_UDP, 0, 5),
        BPF_STMT(BPF_LDX + BPF_B + BPF_MSH, 0),                             // X = IP header length
        BPF_STMT(BPF_LD + BPF_H + BPF_IND, 2),                              // UDP destination port
        BPF_JUMP(BPF_JMP + BPF_JGE + BPF_K, std::uint32_t(lo_port_), 0, 2),
        BPF_JUMP(BPF_JMP + BPF_JGT + BPF_K, std::uint32_t(hi_port_), 1, 0),
        BPF_STMT(BPF_RET + BPF_K, 0x40000),                                 // keep
        BPF_STMT(BPF_RET + BPF_K, 0),                                       // drop
    };
    sock_fprog prog{std::uint16_t(std::size(code)), code};
    if (::setsockopt(fd_, SOL_SOCKET, SO_ATTACH_FILTER, &prog, sizeof prog) != 0) {
      error_ = std::string("SO_ATTACH_FILTER: ") + std::strerror(errno);
      return;
    }
    const int buf = 64 << 20;
    if (::setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &buf, sizeof buf) != 0)
      ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &buf, sizeof buf);
    sockaddr_ll a{};
    a.sll_family = AF_PACKET;
    a.sll_protocol = htons(ETH_P_IP);
    a.sll_ifindex = int(if_nametoindex("lo"));
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      error_ = std::string("bind to lo: ") + std::strerror(errno);
      return;
    }
    timeval tv{0, 100 * 1000};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    thread_ = std::thread([this] { loop(); });
  }
  ~LoopbackCapture() {
    stop();
    if (fd_ >= 0) ::close(fd_);
  }
  const std::string& error() const { return error_; }
  /// Stops capturing; returns the UDP payloads seen, concatenated.
  const std::string& stop() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
    return bytes_;
  }
  std::size_t packets() const { return packets_; }

 private:
  void loop() {
    std::vector<char> buf(1 << 17);
    while (running_ && bytes_.size() < (512u << 20)) {  // bounded: at most 512 MiB kept
      const ssize_t n = ::recv(fd_, buf.data(), buf.size(), 0);
      if (n <= 0) continue;
      const auto* ip = reinterpret_cast<const iphdr*>(buf.data());
      const std::size_t ihl = std::size_t(ip->ihl) * 4;
      if (ip->protocol != IPPROTO_UDP || std::size_t(n) < ihl + sizeof(udphdr)) continue;
      const auto* udp = reinterpret_cast<const udphdr*>(buf.data() + ihl);
      const int port = ntohs(udp->dest);
      if (port < lo_port_ || port > hi_port_) continue;
      ++packets_;
      bytes_.append(buf.data() + ihl + sizeof(udphdr), std::size_t(n) - ihl - sizeof(udphdr));
    }
  }
  int lo_port_, hi_port_;
  int fd_ = -1;
  std::string error_;
  std::atomic<bool> running_{true};
  std::thread thread_;
  std::string bytes_;
  std::size_t packets_ = 0;
};

/// How many of 64 finite points of `cloud` (evenly spread) appear in `bytes` as their x, y, z float32 (12 bytes).
int pointsInClear(const PointCloud& cloud, const std::string& bytes) {
  std::vector<std::size_t> finite;
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (cloud.points[i].allFinite()) finite.push_back(i);
  int found = 0;
  for (int k = 0; k < 64 && !finite.empty(); ++k) {
    const std::size_t i = finite[std::size_t(k) * finite.size() / 64];
    char pattern[12];
    std::memcpy(pattern, cloud.points[i].data(), 12);
    found += bytes.find(std::string(pattern, 12)) != std::string::npos ? 1 : 0;
  }
  return found;
}

TEST_F(DdsSecurity, ARequestOnTheWireDoesNotCarryTheCloudInClearText) {
  {
    LoopbackCapture probe(domain);
    if (!probe.error().empty()) GTEST_SKIP() << "no packet capture on lo here (" << probe.error() << "; needs CAP_NET_RAW)";
  }
  // A cloud of this run only (the query moved by a random few millimetres), so that no other test's traffic
  // can hold the same bytes.
  PointCloud cloud = loadCloud(readQueries(dataset).front().file);
  std::mt19937 rng(std::random_device{}());
  const Eigen::Vector3f shift(std::uniform_real_distribution<float>(0.001f, 0.004f)(rng),
                              std::uniform_real_distribution<float>(0.001f, 0.004f)(rng), 0.f);
  for (auto& p : cloud.points) p += shift;
  const std::string file = tmp / "moved.pcd";
  saveCloud(file, cloud);
  cloud = loadCloud(file);  // exactly the floats the tools will send

  // Control: a plain service on the next domain; the capture sees the cloud's points.
  const int plain_domain = kDomainBase + 15;  // the last of this executable's range, no test's own
  {
    ServiceProcess plain(ServiceOptions{tmp / "models.db", plain_domain, 1, 4, {}, tmp / "plain.log"});
    Client probe(clientOptions(plain_domain));
    ASSERT_TRUE(probe.waitForService(20s)) << plain.log();
    LoopbackCapture capture(plain_domain);
    const ProcessResult r = recognize(plain_domain, "", file, 20000);
    const std::string& bytes = capture.stop();
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const int seen = pointsInClear(cloud, bytes);
    std::printf("[ capture ] plain: %zu packets, %zu bytes, %d of 64 points in clear\n", capture.packets(), bytes.size(), seen);
    ASSERT_GE(seen, 32) << "the capture does not work here: it should see a plain request's points";
    EXPECT_EQ(plain.stop(), 0);
  }
  // Secured: the same request, none of the points.
  startSecured(domain);
  const ProcessResult warm = recognize(domain, "sec/recognizer", readQueries(dataset).front().file, 30000);
  ASSERT_EQ(warm.exit_code, 0) << warm.err << service->log();
  LoopbackCapture capture(domain);
  const ProcessResult r = recognize(domain, "sec/recognizer", file, 20000);
  const std::string& bytes = capture.stop();
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const int seen = pointsInClear(cloud, bytes);
  std::printf("[ capture ] secured: %zu packets, %zu bytes, %d of 64 points in clear\n", capture.packets(), bytes.size(), seen);
  EXPECT_GT(bytes.size(), cloud.size() * 12) << "the request's packets were not captured";
  EXPECT_EQ(seen, 0);
}

}  // namespace
}  // namespace objrec::itest
