// What tools see of cache_service from outside: --help, grpc.health.v1
// and server reflection (grpcurl's view). This binary links no project
// library that embeds gRPC's own reflection descriptors, so it can carry
// its own copy of the reflection protocol.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "grpc/health/v1/health.grpc.pb.h"
#include "grpc/reflection/v1alpha/reflection.grpc.pb.h"
#include "support/subprocess.h"

namespace actioncache::testing {
namespace {

using grpc::reflection::v1alpha::ServerReflection;
using grpc::reflection::v1alpha::ServerReflectionRequest;
using grpc::reflection::v1alpha::ServerReflectionResponse;

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class ServerSurfaceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = MakeTempDir("surface_");
    auto p = Subprocess::Start(AC_CACHE_SERVICE_BIN,
                               {"--listen=127.0.0.1:0",
                                "--port_file=" + dir_ + "/port",
                                "--db_path=" + dir_ + "/cache.db",
                                "--drain_grace_ms=500"},
                               dir_ + "/log");
    ASSERT_TRUE(p.ok());
    process_.emplace(std::move(*p));
    auto port = process_->WaitForPortFile(dir_ + "/port", absl::Seconds(20));
    ASSERT_TRUE(port.ok()) << port.status();
    channel_ = grpc::CreateChannel("127.0.0.1:" + std::to_string(*port),
                                   grpc::InsecureChannelCredentials());
  }

  grpc::health::v1::HealthCheckResponse::ServingStatus Health(
      const std::string& service) {
    auto stub = grpc::health::v1::Health::NewStub(channel_);
    for (int attempt = 0; attempt < 100; ++attempt) {
      grpc::ClientContext ctx;
      ctx.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::seconds(2));
      grpc::health::v1::HealthCheckRequest req;
      req.set_service(service);
      grpc::health::v1::HealthCheckResponse resp;
      if (stub->Check(&ctx, req, &resp).ok() &&
          resp.status() == grpc::health::v1::HealthCheckResponse::SERVING) {
        return resp.status();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return grpc::health::v1::HealthCheckResponse::NOT_SERVING;
  }

  std::string dir_;
  std::optional<Subprocess> process_;
  std::shared_ptr<grpc::Channel> channel_;
};

TEST_F(ServerSurfaceTest, HealthReportsServingForServerAndService) {
  EXPECT_EQ(Health(""), grpc::health::v1::HealthCheckResponse::SERVING);
  EXPECT_EQ(Health("actioncache.v1.CacheService"),
            grpc::health::v1::HealthCheckResponse::SERVING);
}

TEST_F(ServerSurfaceTest, ReflectionListsServicesAndDescribesThem) {
  ASSERT_EQ(Health(""), grpc::health::v1::HealthCheckResponse::SERVING);
  auto stub = ServerReflection::NewStub(channel_);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
  auto stream = stub->ServerReflectionInfo(&ctx);
  ServerReflectionRequest list;
  list.set_list_services("");
  ASSERT_TRUE(stream->Write(list));
  ServerReflectionResponse resp;
  ASSERT_TRUE(stream->Read(&resp));
  std::vector<std::string> names;
  for (const auto& s : resp.list_services_response().service()) {
    names.push_back(s.name());
  }
  EXPECT_NE(std::find(names.begin(), names.end(), "actioncache.v1.CacheService"),
            names.end());
  ServerReflectionRequest describe;
  describe.set_file_containing_symbol("actioncache.v1.CacheService");
  ASSERT_TRUE(stream->Write(describe));
  ASSERT_TRUE(stream->Read(&resp));
  EXPECT_GT(resp.file_descriptor_response().file_descriptor_proto_size(), 0);
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
}

TEST(CacheServiceHelpTest, HelpDocumentsEveryFlag) {
  const std::string dir = MakeTempDir("help_");
  auto p = Subprocess::Start(AC_CACHE_SERVICE_BIN, {"--help"}, dir + "/out");
  ASSERT_TRUE(p.ok());
  auto code = p->Stop(0, absl::Seconds(10));  // signal 0: just wait
  ASSERT_TRUE(code.ok());
  const std::string help = ReadFile(dir + "/out");
  for (const char* flag :
       {"--listen", "--port_file", "--db_path", "--sync", "--pending_ttl_s",
        "--max_episode_entries", "--max_pending_entries",
        "--outcome_retention_s", "--checkpoint_interval_s", "--io_threads",
        "--max_message_bytes", "--max_batch_keys", "--drain_grace_ms",
        "--log_level"}) {
    EXPECT_NE(help.find(flag), std::string::npos) << flag;
  }
}

}  // namespace
}  // namespace actioncache::testing
