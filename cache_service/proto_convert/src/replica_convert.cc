#include "actioncache/cache_proto/replica_convert.h"

#include <algorithm>

#include "actioncache/common/status_macros.h"
#include "actioncache/rpc/tensor_codec.h"

namespace actioncache::cache_proto {
namespace {

using Kind = cache::NamespaceChange::Kind;

void ToProto(const cache::OpenEpisodeRef& e, v1::EpisodeOwner* out) {
  out->set_episode_id(e.episode_id);
  out->set_robot_id(e.robot_id);
}

cache::OpenEpisodeRef FromProto(const v1::EpisodeOwner& p) {
  return {p.episode_id(), p.robot_id()};
}

size_t EntryBytes(const cache::ReplicaEntry& e) {
  return (e.key.size() + e.value.size()) * sizeof(float) + 64;
}

}  // namespace

void ToProto(const cache::ReplicaEntry& entry, v1::ReplicaEntry* out) {
  out->set_entry_id(entry.id);
  const int64_t key_dim = static_cast<int64_t>(entry.key.size());
  const int64_t value_size = static_cast<int64_t>(entry.value.size());
  rpc::EncodeFloat32(entry.key, {key_dim}, out->mutable_key());
  rpc::EncodeFloat32(entry.value, {value_size}, out->mutable_value());
}

absl::StatusOr<cache::ReplicaEntry> FromProto(const v1::ReplicaEntry& proto) {
  cache::ReplicaEntry e;
  e.id = proto.entry_id();
  ASSIGN_OR_RETURN(e.key, rpc::DecodeFloat32("key", proto.key()));
  ASSIGN_OR_RETURN(e.value, rpc::DecodeFloat32("value", proto.value()));
  return e;
}

void ToProto(const cache::NamespaceChange& change, v1::NamespaceChange* out) {
  out->set_sequence(change.sequence);
  switch (change.kind) {
    case Kind::kCommitted:
      for (const auto& e : change.entries) {
        ToProto(e, out->mutable_committed()->add_entries());
      }
      break;
    case Kind::kRemoved:
      out->mutable_removed()->mutable_entry_ids()->Assign(
          change.removed.begin(), change.removed.end());
      break;
    case Kind::kEpisodeOpened:
      ToProto(change.episode, out->mutable_episode_opened());
      break;
    case Kind::kEpisodeClosed:
      ToProto(change.episode, out->mutable_episode_closed());
      break;
    case Kind::kSettings:
      out->mutable_settings()->set_default_t_hit(change.default_t_hit);
      out->mutable_settings()->set_read_only(change.read_only);
      break;
  }
}

absl::StatusOr<cache::NamespaceChange> FromProto(
    const v1::NamespaceChange& proto) {
  cache::NamespaceChange c;
  c.sequence = proto.sequence();
  switch (proto.change_case()) {
    case v1::NamespaceChange::kCommitted:
      c.kind = Kind::kCommitted;
      for (const v1::ReplicaEntry& e : proto.committed().entries()) {
        ASSIGN_OR_RETURN(cache::ReplicaEntry entry, FromProto(e));
        c.entries.push_back(std::move(entry));
      }
      return c;
    case v1::NamespaceChange::kRemoved:
      c.kind = Kind::kRemoved;
      c.removed.assign(proto.removed().entry_ids().begin(),
                       proto.removed().entry_ids().end());
      return c;
    case v1::NamespaceChange::kEpisodeOpened:
      c.kind = Kind::kEpisodeOpened;
      c.episode = FromProto(proto.episode_opened());
      return c;
    case v1::NamespaceChange::kEpisodeClosed:
      c.kind = Kind::kEpisodeClosed;
      c.episode = FromProto(proto.episode_closed());
      return c;
    case v1::NamespaceChange::kSettings:
      c.kind = Kind::kSettings;
      c.default_t_hit = proto.settings().default_t_hit();
      c.read_only = proto.settings().read_only();
      return c;
    case v1::NamespaceChange::CHANGE_NOT_SET:
      break;
  }
  return absl::InvalidArgumentError("a namespace change of no known kind");
}

std::vector<v1::NamespaceChanges> ToMessages(const cache::ChangeBatch& batch,
                                             size_t max_bytes,
                                             int64_t sent_unix_micros) {
  std::vector<v1::NamespaceChanges> out(1);
  if (batch.snapshot) {
    out.back().set_snapshot_begin(true);
    size_t bytes = 0;
    for (const cache::ReplicaEntry& e : batch.entries) {
      if (bytes > 0 && bytes + EntryBytes(e) > max_bytes) {
        out.emplace_back();
        bytes = 0;
      }
      ToProto(e, out.back().add_snapshot_entries());
      bytes += EntryBytes(e);
    }
    v1::NamespaceChanges& last = out.back();
    last.set_snapshot_end(true);
    for (const auto& ep : batch.open_episodes) ToProto(ep, last.add_open_episodes());
    last.mutable_settings()->set_default_t_hit(batch.default_t_hit);
    last.mutable_settings()->set_read_only(batch.read_only);
  }
  for (const cache::NamespaceChange& c : batch.changes) {
    ToProto(c, out.back().add_changes());
  }
  // A snapshot's parts all name where it stands; the replica applies it
  // at the last part.
  for (v1::NamespaceChanges& m : out) {
    m.set_epoch(batch.cursor.epoch);
    m.set_sequence(batch.cursor.sequence);
    m.set_sent_unix_micros(sent_unix_micros);
  }
  return out;
}

void ToProto(const cache::ReportedLookup& lookup, v1::ReportedLookup* out) {
  out->set_hit(lookup.hit);
  out->set_entry_id(lookup.entry_id);
  out->set_similarity(lookup.similarity);
  out->set_read_only(!lookup.touch);
  if (!lookup.step.episode_id.empty()) {
    out->mutable_step()->set_episode_id(lookup.step.episode_id);
    out->mutable_step()->set_robot_id(lookup.step.robot_id);
    out->mutable_step()->set_step(lookup.step.step);
  }
}

cache::ReportedLookup FromProto(const v1::ReportedLookup& proto) {
  cache::ReportedLookup l;
  l.hit = proto.hit();
  l.entry_id = proto.entry_id();
  l.similarity = proto.similarity();
  l.touch = !proto.read_only();
  l.step = {proto.step().episode_id(), proto.step().robot_id(),
            proto.step().step()};
  return l;
}

}  // namespace actioncache::cache_proto
