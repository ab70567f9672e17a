#include "actioncache/cache_proto/proto_convert.h"

#include "actioncache/common/status_macros.h"
#include "actioncache/rpc/tensor_codec.h"

namespace actioncache::cache_proto {

cache::PolicyKind FromProto(v1::ReplacementPolicy policy) {
  switch (policy) {
    case v1::REPLACEMENT_POLICY_LFU: return cache::PolicyKind::kLfu;
    case v1::REPLACEMENT_POLICY_FIFO: return cache::PolicyKind::kFifo;
    case v1::REPLACEMENT_POLICY_RANDOM: return cache::PolicyKind::kRandom;
    default: return cache::PolicyKind::kLru;
  }
}

v1::ReplacementPolicy ToProto(cache::PolicyKind kind) {
  switch (kind) {
    case cache::PolicyKind::kLfu: return v1::REPLACEMENT_POLICY_LFU;
    case cache::PolicyKind::kFifo: return v1::REPLACEMENT_POLICY_FIFO;
    case cache::PolicyKind::kRandom: return v1::REPLACEMENT_POLICY_RANDOM;
    case cache::PolicyKind::kLru: break;
  }
  return v1::REPLACEMENT_POLICY_LRU;
}

absl::StatusOr<cache::NamespaceConfig> FromProto(const v1::NamespaceConfig& p) {
  if (p.policy() < 0 || p.policy() > v1::REPLACEMENT_POLICY_RANDOM) {
    return absl::InvalidArgumentError("unknown replacement policy");
  }
  cache::NamespaceConfig c;
  c.key_space_fingerprint = p.key_space_fingerprint();
  c.key_dim = p.key_dim();
  c.value_shape.assign(p.value_shape().begin(), p.value_shape().end());
  c.tau_levels.assign(p.tau_levels().begin(), p.tau_levels().end());
  c.capacity = p.capacity();
  c.policy = FromProto(p.policy());
  c.policy_seed = p.policy_seed();
  c.default_t_hit = p.default_t_hit();
  c.read_only = p.read_only();
  if (p.pending_ttl_seconds() < 0) {
    return absl::InvalidArgumentError("pending_ttl_seconds must be >= 0");
  }
  c.pending_ttl = absl::Seconds(p.pending_ttl_seconds());
  c.max_episode_entries = p.max_episode_entries();
  return c;
}

void ToProto(const cache::NamespaceConfig& c, v1::NamespaceConfig* out) {
  out->set_key_space_fingerprint(c.key_space_fingerprint);
  out->set_key_dim(c.key_dim);
  out->mutable_value_shape()->Assign(c.value_shape.begin(),
                                     c.value_shape.end());
  out->mutable_tau_levels()->Assign(c.tau_levels.begin(), c.tau_levels.end());
  out->set_capacity(c.capacity);
  out->set_policy(ToProto(c.policy));
  out->set_policy_seed(c.policy_seed);
  out->set_default_t_hit(c.default_t_hit);
  out->set_read_only(c.read_only);
  out->set_pending_ttl_seconds(absl::ToInt64Seconds(c.pending_ttl));
  out->set_max_episode_entries(c.max_episode_entries);
}

void ToProto(const cache::NamespaceInfo& info, v1::Namespace* out) {
  out->set_name(info.name);
  ToProto(info.config, out->mutable_config());
  out->set_create_time_unix(info.create_time_unix);
}

absl::StatusOr<cache::NamespaceInfo> FromProto(const v1::Namespace& p) {
  cache::NamespaceInfo info;
  info.name = p.name();
  ASSIGN_OR_RETURN(info.config, FromProto(p.config()));
  info.create_time_unix = p.create_time_unix();
  return info;
}

cache::LookupOptions FromProto(const v1::LookupOptions& p) {
  cache::LookupOptions o;
  if (p.has_t_hit()) o.t_hit = p.t_hit();
  o.read_only = p.read_only();
  o.prefill = p.prefill();
  o.with_value = !p.omit_value();
  return o;
}

void ToProto(const cache::LookupOptions& o, v1::LookupOptions* out) {
  if (o.t_hit) out->set_t_hit(*o.t_hit);
  out->set_read_only(o.read_only);
  out->set_prefill(o.prefill);
  out->set_omit_value(!o.with_value);
}

void ToProto(const cache::LookupResult& r,
             const std::vector<int64_t>& value_shape,
             v1::LookupResponse* out) {
  out->set_hit(r.hit);
  out->set_entry_id(r.entry_id);
  out->set_similarity(r.similarity);
  out->set_t_hit(r.t_hit);
  out->set_episode_open(r.episode_open);
  if (!r.value.empty()) {
    rpc::EncodeFloat32(r.value, value_shape, out->mutable_value());
  }
}

absl::StatusOr<cache::LookupResult> FromProto(const v1::LookupResponse& p) {
  cache::LookupResult r;
  r.hit = p.hit();
  r.entry_id = p.entry_id();
  r.similarity = p.similarity();
  r.t_hit = p.t_hit();
  r.episode_open = p.episode_open();
  if (p.has_value()) {
    ASSIGN_OR_RETURN(r.value, rpc::DecodeFloat32("value", p.value()));
  }
  return r;
}

void ToProto(const cache::NamespaceStats& s, v1::NamespaceStats* out) {
  out->set_entries(s.entries);
  out->set_capacity(s.capacity);
  out->set_pending_episodes(s.pending_episodes);
  out->set_pending_entries(s.pending_entries);
  out->set_hits(s.hits);
  out->set_misses(s.misses);
  out->set_hit_rate(s.hit_rate());
  out->set_mean_hit_similarity(s.mean_hit_similarity());
  out->set_commits(s.commits);
  out->set_aborts(s.aborts);
  out->set_expired(s.expired);
  out->set_evictions(s.evictions);
  out->set_committed_entries_total(s.committed_entries_total);
  out->set_purged(s.purged);
}

cache::NamespaceStats FromProto(const v1::NamespaceStats& p) {
  cache::NamespaceStats s;
  s.entries = p.entries();
  s.capacity = p.capacity();
  s.pending_episodes = p.pending_episodes();
  s.pending_entries = p.pending_entries();
  s.hits = p.hits();
  s.misses = p.misses();
  s.hit_similarity_sum = p.mean_hit_similarity() * p.hits();
  s.commits = p.commits();
  s.aborts = p.aborts();
  s.expired = p.expired();
  s.evictions = p.evictions();
  s.committed_entries_total = p.committed_entries_total();
  s.purged = p.purged();
  return s;
}

namespace {

v1::Episode::State ToProto(cache::EpisodeState s) {
  switch (s) {
    case cache::EpisodeState::kPending: return v1::Episode::STATE_PENDING;
    case cache::EpisodeState::kCommitted: return v1::Episode::STATE_COMMITTED;
    case cache::EpisodeState::kAborted: return v1::Episode::STATE_ABORTED;
    case cache::EpisodeState::kExpired: return v1::Episode::STATE_EXPIRED;
  }
  return v1::Episode::STATE_UNSPECIFIED;
}

cache::EpisodeState FromProto(v1::Episode::State s) {
  switch (s) {
    case v1::Episode::STATE_COMMITTED: return cache::EpisodeState::kCommitted;
    case v1::Episode::STATE_ABORTED: return cache::EpisodeState::kAborted;
    case v1::Episode::STATE_EXPIRED: return cache::EpisodeState::kExpired;
    default: return cache::EpisodeState::kPending;
  }
}

}  // namespace

void ToProto(const cache::EpisodeInfo& info, v1::Episode* out) {
  out->set_episode_id(info.episode_id);
  out->set_state(ToProto(info.state));
  out->set_entries(info.entries);
  out->set_request_id(info.request_id);
  out->set_robot_id(info.robot_id);
  out->set_task(info.task);
  out->set_steps(info.counts.steps);
  out->set_hits(info.counts.hits);
}

cache::EpisodeInfo FromProto(const v1::Episode& p) {
  cache::EpisodeInfo info;
  info.episode_id = p.episode_id();
  info.state = FromProto(p.state());
  info.entries = p.entries();
  info.request_id = p.request_id();
  info.robot_id = p.robot_id();
  info.task = p.task();
  info.counts = {p.steps(), p.hits()};
  return info;
}

cache::EpisodeStart FromProto(const v1::OpenEpisodeRequest& p) {
  return {p.episode_id(), p.robot_id(), p.task(), p.key_space_fingerprint()};
}

void ToProto(absl::string_view ns, const cache::EpisodeStart& start,
             v1::OpenEpisodeRequest* out) {
  out->set_namespace_name(std::string(ns));
  out->set_key_space_fingerprint(start.key_space_fingerprint);
  out->set_episode_id(start.episode_id);
  out->set_robot_id(start.robot_id);
  out->set_task(start.task);
}

cache::CommitRequest FromProto(const v1::CommitRequest& p) {
  cache::CommitRequest r;
  r.episode_id = p.episode_id();
  r.robot_id = p.robot_id();
  r.request_id = p.request_id();
  if (p.has_expected_steps()) {
    const auto& steps = p.expected_steps().steps();
    r.expected_steps.emplace(steps.begin(), steps.end());
  }
  return r;
}

void ToProto(absl::string_view ns, const cache::CommitRequest& r,
             v1::CommitRequest* out) {
  out->set_namespace_name(std::string(ns));
  out->set_episode_id(r.episode_id);
  out->set_robot_id(r.robot_id);
  out->set_request_id(r.request_id);
  if (r.expected_steps) {
    out->mutable_expected_steps()->mutable_steps()->Assign(
        r.expected_steps->begin(), r.expected_steps->end());
  }
}

void ToProto(const cache::CommitResult& r, v1::CommitResponse* out) {
  out->set_committed_entries(r.entry_ids.size());
  out->mutable_entry_ids()->Assign(r.entry_ids.begin(), r.entry_ids.end());
  out->set_evicted_entries(r.evicted);
  out->set_replayed(r.replayed);
  out->set_discarded_entries(r.discarded);
  out->set_steps(r.counts.steps);
  out->set_hits(r.counts.hits);
}

cache::CommitResult FromProto(const v1::CommitResponse& p) {
  return cache::CommitResult{{p.entry_ids().begin(), p.entry_ids().end()},
                             p.evicted_entries(),
                             p.replayed(),
                             p.discarded_entries(),
                             {p.steps(), p.hits()}};
}

void ToProto(const cache::AbortResult& r, v1::AbortResponse* out) {
  out->set_discarded_entries(r.discarded);
  out->set_replayed(r.replayed);
  out->set_steps(r.counts.steps);
  out->set_hits(r.counts.hits);
}

cache::AbortResult FromProto(const v1::AbortResponse& p) {
  return cache::AbortResult{p.discarded_entries(), p.replayed(),
                            {p.steps(), p.hits()}};
}

std::vector<cache::EpisodeStep> FromProto(
    const google::protobuf::RepeatedPtrField<v1::EpisodeStep>& steps) {
  std::vector<cache::EpisodeStep> out;
  out.reserve(steps.size());
  for (const v1::EpisodeStep& s : steps) {
    out.push_back({s.episode_id(), s.robot_id(), s.step()});
  }
  return out;
}

void ToProto(const std::vector<cache::EpisodeStep>& steps,
             v1::LookupBatchRequest* out) {
  for (const cache::EpisodeStep& s : steps) {
    v1::EpisodeStep* step = out->add_steps();
    step->set_episode_id(s.episode_id);
    step->set_robot_id(s.robot_id);
    step->set_step(s.step);
  }
}

void ToProto(const cache::EntryProvenance& e, v1::EntryInfo* out) {
  out->set_entry_id(e.id);
  out->set_episode_id(e.episode_id);
  out->set_step(e.step);
  out->set_robot_id(e.robot_id);
  out->set_task(e.task);
  out->set_key_space_fingerprint(e.key_space_fingerprint);
  out->set_commit_time_unix_ms(absl::ToUnixMillis(e.committed_at));
}

cache::EntryProvenance FromProto(const v1::EntryInfo& p) {
  return {p.entry_id(),  p.episode_id(),
          p.step(),      p.robot_id(),
          p.task(),      p.key_space_fingerprint(),
          absl::FromUnixMillis(p.commit_time_unix_ms())};
}

void ToProto(const cache::RobotStats& r, v1::RobotStats* out) {
  out->set_robot_id(r.robot_id);
  out->set_entries(r.entries);
  out->set_commits(r.commits);
  out->set_aborts(r.aborts);
  out->set_expired(r.expired);
  out->set_committed_entries_total(r.committed_entries_total);
  out->set_purged(r.purged);
  out->set_steps(r.steps);
  out->set_hits(r.hits);
}

cache::RobotStats FromProto(const v1::RobotStats& p) {
  return {p.robot_id(), p.entries(),
          p.commits(),  p.aborts(),
          p.expired(),  p.committed_entries_total(),
          p.purged(),   p.steps(),
          p.hits()};
}

cache::PurgeFilter FromProto(const v1::PurgeRequest& p) {
  cache::PurgeFilter f;
  if (p.has_robot_id()) f.robot_id = p.robot_id();
  if (p.has_episode_id()) f.episode_id = p.episode_id();
  if (p.has_committed_after_unix_ms()) {
    f.committed_after = absl::FromUnixMillis(p.committed_after_unix_ms());
  }
  if (p.has_committed_before_unix_ms()) {
    f.committed_before = absl::FromUnixMillis(p.committed_before_unix_ms());
  }
  return f;
}

void ToProto(absl::string_view ns, const cache::PurgeFilter& f,
             v1::PurgeRequest* out) {
  out->set_namespace_name(std::string(ns));
  if (f.robot_id) out->set_robot_id(*f.robot_id);
  if (f.episode_id) out->set_episode_id(*f.episode_id);
  if (f.committed_after) {
    out->set_committed_after_unix_ms(absl::ToUnixMillis(*f.committed_after));
  }
  if (f.committed_before) {
    out->set_committed_before_unix_ms(absl::ToUnixMillis(*f.committed_before));
  }
}

}  // namespace actioncache::cache_proto
