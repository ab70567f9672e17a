// The servers' shared start-up pieces (rpc/server_flags.h): options from
// the shared flags, and the periodic maintenance thread.
#include "actioncache/rpc/server_flags.h"

#include <gtest/gtest.h>

#include <atomic>

#include "absl/flags/declare.h"
#include "absl/flags/flag.h"
#include "absl/synchronization/notification.h"

ABSL_DECLARE_FLAG(std::string, port_file);
ABSL_DECLARE_FLAG(std::string, health_listen);
ABSL_DECLARE_FLAG(int32_t, max_message_bytes);
ABSL_DECLARE_FLAG(int64_t, drain_grace_ms);
ABSL_DECLARE_FLAG(std::string, metrics_listen);

namespace actioncache::rpc {
namespace {

TEST(ServerFlagsTest, OptionsComeFromTheSharedFlags) {
  absl::SetFlag(&FLAGS_port_file, "/tmp/port");
  absl::SetFlag(&FLAGS_health_listen, "127.0.0.1:7001");
  absl::SetFlag(&FLAGS_max_message_bytes, 1234);
  absl::SetFlag(&FLAGS_drain_grace_ms, 250);
  absl::SetFlag(&FLAGS_metrics_listen, "127.0.0.1:7002");
  const ServerOptions o =
      ServerOptionsFromFlags("127.0.0.1:7000", "actioncache.v1.Test");
  EXPECT_EQ(o.listen, "127.0.0.1:7000");
  EXPECT_EQ(o.health_service, "actioncache.v1.Test");
  EXPECT_EQ(o.port_file, "/tmp/port");
  EXPECT_EQ(o.health_listen, "127.0.0.1:7001");
  EXPECT_EQ(o.max_message_bytes, 1234);
  EXPECT_EQ(o.drain_grace, absl::Milliseconds(250));
  EXPECT_EQ(MetricsListenFromFlags(), "127.0.0.1:7002");
}

TEST(PeriodicTest, TicksUntilDestroyedAndNotAfter) {
  std::atomic<int> ticks{0};
  absl::Notification third;
  {
    Periodic p(absl::Milliseconds(1), [&] {
      if (++ticks == 3) third.Notify();
    });
    ASSERT_TRUE(third.WaitForNotificationWithTimeout(absl::Seconds(30)));
  }
  const int at_destruction = ticks.load();
  EXPECT_GE(at_destruction, 3);
  absl::SleepFor(absl::Milliseconds(20));
  EXPECT_EQ(ticks.load(), at_destruction);
}

TEST(PeriodicTest, DestroyedBeforeItsFirstPeriodNeverTicks) {
  std::atomic<int> ticks{0};
  {
    Periodic p(absl::Hours(1), [&] { ++ticks; });
  }
  EXPECT_EQ(ticks.load(), 0);
}

}  // namespace
}  // namespace actioncache::rpc
