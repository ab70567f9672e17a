// CacheServiceImpl in-process on a loopback port: the RPC edge's own
// behaviour before recovery finishes and while draining.
#include "actioncache/cache_grpc/cache_service_impl.h"

#include <gtest/gtest.h>

#include "actioncache/cache/local_cache.h"
#include "actioncache/client/channel.h"
#include "actioncache/client/remote_cache.h"
#include "actioncache/rpc/server_runner.h"

namespace actioncache::cache_grpc {
namespace {

class CacheServiceImplTest : public ::testing::Test {
 protected:
  void SetUp() override {
    rpc::ServerOptions o;
    o.health_service = "actioncache.v1.CacheService";
    o.drain_grace = absl::Milliseconds(200);
    auto runner = rpc::ServerRunner::Start(o, {&service_});
    ASSERT_TRUE(runner.ok()) << runner.status();
    runner_ = std::move(*runner);
    client::RemoteCacheOptions ro;
    ro.channel.target = "127.0.0.1:" + std::to_string(runner_->port());
    ro.max_attempts = 1;
    remote_ = client::NewRemoteCache(ro);
    channel_ = client::MakeChannel(ro.channel);
  }
  void TearDown() override { runner_->Drain(); }

  CacheServiceImpl service_{CacheServiceOptions{}};
  std::unique_ptr<rpc::ServerRunner> runner_;
  std::unique_ptr<cache::Cache> remote_;
  std::shared_ptr<grpc::Channel> channel_;
};

TEST_F(CacheServiceImplTest, UnavailableAndNotServingUntilRecovered) {
  EXPECT_EQ(remote_->ListNamespaces().status().code(),
            absl::StatusCode::kUnavailable);
  EXPECT_FALSE(client::WaitForServing(channel_, "actioncache.v1.CacheService",
                                      absl::Milliseconds(300))
                   .ok());
  cache::CacheOptions co;
  co.db_path = ":memory:";
  auto cache = cache::OpenLocalCache(co);
  ASSERT_TRUE(cache.ok());
  service_.SetCache(cache->get());
  runner_->SetServing(true);
  EXPECT_TRUE(client::WaitForServing(channel_, "actioncache.v1.CacheService",
                                     absl::Seconds(5))
                  .ok());
  EXPECT_TRUE(remote_->ListNamespaces().ok());
  service_.StartDraining();
  EXPECT_EQ(remote_->ListNamespaces().status().code(),
            absl::StatusCode::kUnavailable);
  runner_->Drain();
  service_.SetCache(nullptr);
}

}  // namespace
}  // namespace actioncache::cache_grpc
