// actioncache.v1.CacheService over a cache::Cache.
//
// The RPC edge only: it decodes and checks the wire format, calls the
// cache, and converts the answer and the absl::Status (rpc::ToGrpcStatus).
// Every semantic rule lives in the cache library, so the embedded and the
// networked modes cannot drift apart.
//
// Each call is authorised first (rpc/auth.h): UNAUTHENTICATED without a
// credential when authentication is on, PERMISSION_DENIED for a role that
// may not make it. Until SetCache is called (recovery still running) and after
// StartDraining, every RPC answers UNAVAILABLE. Calls that may block on
// the durable store (Commit, Abort, namespace changes) run on a small
// worker pool so gRPC's callback threads never wait on fsync; lookups and
// staging are memory-only and run inline.
//
// Thread-safety: all methods are safe to call concurrently; SetCache and
// StartDraining may be called from any thread.
#ifndef ACTIONCACHE_CACHE_GRPC_CACHE_SERVICE_IMPL_H_
#define ACTIONCACHE_CACHE_GRPC_CACHE_SERVICE_IMPL_H_

#include <atomic>
#include <functional>
#include <memory>

#include "absl/status/status.h"
#include "absl/time/time.h"
#include "actioncache/cache/cache.h"
#include "actioncache/common/thread_pool.h"
#include "actioncache/rpc/auth.h"
#include "actioncache/v1/cache_service.grpc.pb.h"

namespace actioncache::cache_grpc {

class WatchCount;

struct CacheServiceOptions {
  // Workers for calls that wait on the store (Commit, Abort and namespace
  // changes). More lets more episodes commit concurrently; the
  // store serialises transactions anyway.
  // A Commit waiting for stages still in flight holds one worker.
  int io_threads = 8;
  // Most keys one LookupBatch may carry.
  int max_batch_keys = 4096;
  // How long a Commit naming expected steps waits for those whose Stage has
  // not arrived yet (in flight from another policy server), within the
  // call's deadline. Longer rides out a slower replica; shorter answers a
  // robot whose stages were lost (a replica died) sooner.
  absl::Duration stage_wait = absl::Seconds(2);
  // Who may call what (rpc/auth.h): data calls need the policy_server
  // role, namespace update and drop and purges the admin role. Not owned; null:
  // authentication off.
  const rpc::Authenticator* auth = nullptr;
  // With authentication on: CreateNamespace for admins only. Off, policy
  // servers may create the namespace their model needs on first use (a
  // create never changes an existing namespace).
  bool admin_creates_namespaces = false;
};

class CacheServiceImpl final : public v1::CacheService::CallbackService {
 public:
  explicit CacheServiceImpl(const CacheServiceOptions& options);
  ~CacheServiceImpl() override;

  // Starts serving over `cache` (not owned; must outlive this service).
  void SetCache(cache::Cache* cache);
  // From now on every RPC answers UNAVAILABLE.
  void StartDraining();

  grpc::ServerUnaryReactor* CreateNamespace(
      grpc::CallbackServerContext* ctx, const v1::CreateNamespaceRequest* req,
      v1::Namespace* resp) override;
  grpc::ServerUnaryReactor* GetNamespace(grpc::CallbackServerContext* ctx,
                                         const v1::GetNamespaceRequest* req,
                                         v1::Namespace* resp) override;
  grpc::ServerUnaryReactor* ListNamespaces(
      grpc::CallbackServerContext* ctx, const v1::ListNamespacesRequest* req,
      v1::ListNamespacesResponse* resp) override;
  grpc::ServerUnaryReactor* UpdateNamespace(
      grpc::CallbackServerContext* ctx, const v1::UpdateNamespaceRequest* req,
      v1::Namespace* resp) override;
  grpc::ServerUnaryReactor* DropNamespace(
      grpc::CallbackServerContext* ctx, const v1::DropNamespaceRequest* req,
      v1::DropNamespaceResponse* resp) override;
  grpc::ServerUnaryReactor* Lookup(grpc::CallbackServerContext* ctx,
                                   const v1::LookupRequest* req,
                                   v1::LookupResponse* resp) override;
  grpc::ServerUnaryReactor* LookupBatch(grpc::CallbackServerContext* ctx,
                                        const v1::LookupBatchRequest* req,
                                        v1::LookupBatchResponse* resp) override;
  grpc::ServerUnaryReactor* OpenEpisode(grpc::CallbackServerContext* ctx,
                                        const v1::OpenEpisodeRequest* req,
                                        v1::Episode* resp) override;
  grpc::ServerUnaryReactor* Stage(grpc::CallbackServerContext* ctx,
                                  const v1::StageRequest* req,
                                  v1::StageResponse* resp) override;
  grpc::ServerUnaryReactor* Commit(grpc::CallbackServerContext* ctx,
                                   const v1::CommitRequest* req,
                                   v1::CommitResponse* resp) override;
  grpc::ServerUnaryReactor* Abort(grpc::CallbackServerContext* ctx,
                                  const v1::AbortRequest* req,
                                  v1::AbortResponse* resp) override;
  grpc::ServerUnaryReactor* GetEpisode(grpc::CallbackServerContext* ctx,
                                       const v1::GetEpisodeRequest* req,
                                       v1::Episode* resp) override;
  grpc::ServerUnaryReactor* GetStats(grpc::CallbackServerContext* ctx,
                                     const v1::GetStatsRequest* req,
                                     v1::NamespaceStats* resp) override;
  grpc::ServerUnaryReactor* GetEntry(grpc::CallbackServerContext* ctx,
                                     const v1::GetEntryRequest* req,
                                     v1::EntryInfo* resp) override;
  grpc::ServerUnaryReactor* ListRobotStats(
      grpc::CallbackServerContext* ctx, const v1::ListRobotStatsRequest* req,
      v1::ListRobotStatsResponse* resp) override;
  grpc::ServerUnaryReactor* Purge(grpc::CallbackServerContext* ctx,
                                  const v1::PurgeRequest* req,
                                  v1::PurgeResponse* resp) override;
  grpc::ServerWriteReactor<v1::NamespaceChanges>* WatchNamespace(
      grpc::CallbackServerContext* ctx,
      const v1::WatchNamespaceRequest* req) override;
  grpc::ServerUnaryReactor* ReportLookups(
      grpc::CallbackServerContext* ctx, const v1::ReportLookupsRequest* req,
      v1::ReportLookupsResponse* resp) override;

 private:
  using Handler = std::function<absl::Status(cache::Cache&)>;
  // kData: policy servers (and admins); kAdmin: admins only; kCreate:
  // either, per admin_creates_namespaces.
  enum class Access { kData, kAdmin, kCreate };
  // Runs `fn` now on the callback thread, or on the worker pool.
  grpc::ServerUnaryReactor* Inline(grpc::CallbackServerContext* ctx,
                                   Access access, Handler fn);
  grpc::ServerUnaryReactor* Offload(grpc::CallbackServerContext* ctx,
                                    Access access, Handler fn);
  absl::Status Run(grpc::CallbackServerContext* ctx, Access access,
                   const Handler& fn);
  // OK while `ctx` may go on: authorised for `access`, not draining.
  absl::Status Admit(grpc::CallbackServerContext* ctx, Access access);

  const CacheServiceOptions options_;
  std::atomic<cache::Cache*> cache_{nullptr};
  std::atomic<bool> draining_{false};
  std::unique_ptr<ThreadPool> pool_;
  std::unique_ptr<WatchCount> watches_;  // WatchNamespace streams running
};

}  // namespace actioncache::cache_grpc

#endif  // ACTIONCACHE_CACHE_GRPC_CACHE_SERVICE_IMPL_H_
