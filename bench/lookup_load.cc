#include "lookup_load.h"

#include <time.h>

#include <atomic>
#include <memory>
#include <thread>

#include "absl/synchronization/mutex.h"
#include "absl/time/clock.h"
#include "actioncache/client/channel.h"
#include "actioncache/client/remote_cache.h"
#include "actioncache/rpc/tensor_codec.h"
#include "actioncache/v1/cache_service.grpc.pb.h"

namespace actioncache::bench {
namespace {

namespace v1 = actioncache::v1;

double CpuSeconds(clockid_t clock) {
  timespec t;
  clock_gettime(clock, &t);
  return static_cast<double>(t.tv_sec) + t.tv_nsec * 1e-9;
}

client::ChannelOptions ChannelFor(const LoadOptions& o, int index) {
  client::ChannelOptions c;
  c.target = "127.0.0.1:" + std::to_string(o.port);
  // Distinct channel arguments give each client its own subchannel, so
  // its own TCP connection.
  c.keepalive = absl::Seconds(20) + absl::Milliseconds(index);
  return c;
}

struct ClientLog {
  std::vector<double> us;
  int64_t errors = 0;
  double cpu_s = 0;
};

// ---- kSync: one thread per client, blocked in RemoteCache.

void SyncClient(const LoadOptions& o, int index,
                const std::atomic<bool>& stop, ClientLog* log) {
  client::RemoteCacheOptions ro;
  ro.channel = ChannelFor(o, index);
  ro.lookup_timeout = absl::Seconds(5);
  std::unique_ptr<cache::Cache> remote = client::NewRemoteCache(ro);
  const auto call = [&](const std::vector<float>& q) {
    return q.size() == static_cast<size_t>(o.key_dim)
               ? remote->Lookup(o.ns, o.fingerprint, q, {}).ok()
               : remote->LookupBatch(o.ns, o.fingerprint, q, {}).ok();
  };
  call(o.calls[index % o.calls.size()]);  // connect
  const double cpu0 = CpuSeconds(CLOCK_THREAD_CPUTIME_ID);
  for (size_t i = index; !stop.load(std::memory_order_relaxed); ++i) {
    const absl::Time start = absl::Now();
    const bool ok = call(o.calls[i % o.calls.size()]);
    log->us.push_back(absl::ToDoubleMicroseconds(absl::Now() - start));
    log->errors += !ok;
  }
  log->cpu_s = CpuSeconds(CLOCK_THREAD_CPUTIME_ID) - cpu0;
}

// ---- kCallback: each completion issues the client's next call.

// Thread-safety: calls run one at a time per client; `mu_` guards `done_`
// between the last completion and Wait().
class CallbackClient {
 public:
  CallbackClient(const LoadOptions& o, int index, const std::atomic<bool>& stop,
                 ClientLog* log)
      : o_(o),
        stop_(stop),
        log_(log),
        next_(index),
        stub_(v1::CacheService::NewStub(client::MakeChannel(ChannelFor(o, index)))) {
    for (const std::vector<float>& q : o.calls) {
      v1::LookupRequest r;
      r.set_namespace_name(o.ns);
      r.set_key_space_fingerprint(o.fingerprint);
      rpc::EncodeFloat32(q, {static_cast<int64_t>(q.size())}, r.mutable_key());
      requests_.push_back(std::move(r));
    }
  }

  void Start() { Issue(); }

  void Wait() {
    absl::MutexLock lock(&mu_);
    mu_.Await(absl::Condition(&done_));
  }

 private:
  void Issue() {
    ctx_ = std::make_unique<grpc::ClientContext>();
    ctx_->set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(5)));
    start_ = absl::Now();
    const v1::LookupRequest& req = requests_[next_++ % requests_.size()];
    stub_->async()->Lookup(ctx_.get(), &req, &resp_,
                           [this](grpc::Status s) { OnDone(s); });
  }

  void OnDone(const grpc::Status& s) {
    log_->us.push_back(absl::ToDoubleMicroseconds(absl::Now() - start_));
    log_->errors += !s.ok();
    if (!stop_.load(std::memory_order_relaxed)) return Issue();
    absl::MutexLock lock(&mu_);
    done_ = true;
  }

  const LoadOptions& o_;
  const std::atomic<bool>& stop_;
  ClientLog* const log_;
  size_t next_;
  std::unique_ptr<v1::CacheService::Stub> stub_;
  std::vector<v1::LookupRequest> requests_;
  std::unique_ptr<grpc::ClientContext> ctx_;
  v1::LookupResponse resp_;
  absl::Time start_;
  absl::Mutex mu_;
  bool done_ = false;
};

LoadResult Merge(std::vector<ClientLog>& logs, double process_cpu_s,
                 bool client_cpu) {
  LoadResult r;
  r.process_cpu_s = process_cpu_s;
  if (client_cpu) r.client_cpu_s = 0;
  for (ClientLog& log : logs) {
    r.latency_us.insert(r.latency_us.end(), log.us.begin(), log.us.end());
    r.errors += log.errors;
    if (client_cpu) r.client_cpu_s += log.cpu_s;
  }
  return r;
}

}  // namespace

LoadResult RunLookupLoad(const LoadOptions& o) {
  std::vector<ClientLog> logs(o.clients);
  std::atomic<bool> stop{false};
  if (o.api == ClientApi::kSync) {
    const double cpu0 = CpuSeconds(CLOCK_PROCESS_CPUTIME_ID);
    std::vector<std::thread> threads;
    for (int i = 0; i < o.clients; ++i) {
      threads.emplace_back(SyncClient, std::cref(o), i, std::cref(stop), &logs[i]);
    }
    absl::SleepFor(o.duration);
    stop = true;
    for (std::thread& t : threads) t.join();
    return Merge(logs, CpuSeconds(CLOCK_PROCESS_CPUTIME_ID) - cpu0, true);
  }
  std::vector<std::unique_ptr<CallbackClient>> clients;
  for (int i = 0; i < o.clients; ++i) {
    clients.push_back(std::make_unique<CallbackClient>(o, i, stop, &logs[i]));
  }
  const double cpu0 = CpuSeconds(CLOCK_PROCESS_CPUTIME_ID);
  for (auto& c : clients) c->Start();
  absl::SleepFor(o.duration);
  stop = true;
  for (auto& c : clients) c->Wait();
  return Merge(logs, CpuSeconds(CLOCK_PROCESS_CPUTIME_ID) - cpu0, false);
}

}  // namespace actioncache::bench
