// Tests of the SQLite Store through the Store interface: exact round trips,
// durability across reopen, transaction atomicity, counters, error codes,
// the on-disk settings (WAL, user_version) and the fsync count of a commit.

#include <sqlite3.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/synchronization/notification.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "actioncache/cache/store.h"
#include "actioncache/cache/types.h"
#include "gtest/gtest.h"
#include "sqlite_test_files.h"

namespace actioncache::cache {
namespace {

// Every field differs from its default; the floats include values that a
// decimal or double round trip could change (a denormal, a float just above
// 0.75, a 64-bit seed with the top bit set).
NamespaceInfo MakeInfo(const std::string& name) {
  NamespaceInfo info;
  info.name = name;
  NamespaceConfig& c = info.config;
  c.key_space_fingerprint = "clip-b32/proj-7";
  c.key_dim = 4;
  c.value_shape = {2, 3};
  c.tau_levels = {0.9f, std::nextafter(0.75f, 1.0f), 1e-40f};
  c.capacity = 1234;
  c.policy = PolicyKind::kRandom;
  c.policy_seed = 0xFEDCBA9876543210ULL;
  c.default_t_hit = 0.8123457f;
  c.read_only = true;
  c.pending_ttl = absl::Milliseconds(90005);
  c.max_episode_entries = 77;
  info.create_time_unix = 1700000123;
  return info;
}

std::vector<uint32_t> Bits(const std::vector<float>& v) {
  std::vector<uint32_t> bits(v.size());
  if (!v.empty()) std::memcpy(bits.data(), v.data(), v.size() * sizeof(float));
  return bits;
}

uint32_t Bits(float f) { return Bits(std::vector<float>{f})[0]; }

void ExpectSameInfo(const NamespaceInfo& got, const NamespaceInfo& want) {
  const NamespaceConfig& g = got.config;
  const NamespaceConfig& w = want.config;
  EXPECT_EQ(got.name, want.name);
  EXPECT_EQ(got.create_time_unix, want.create_time_unix);
  EXPECT_EQ(g.key_space_fingerprint, w.key_space_fingerprint);
  EXPECT_EQ(g.key_dim, w.key_dim);
  EXPECT_EQ(g.value_shape, w.value_shape);
  EXPECT_EQ(Bits(g.tau_levels), Bits(w.tau_levels));
  EXPECT_EQ(g.capacity, w.capacity);
  EXPECT_EQ(g.policy, w.policy);
  EXPECT_EQ(g.policy_seed, w.policy_seed);
  EXPECT_EQ(Bits(g.default_t_hit), Bits(w.default_t_hit));
  EXPECT_EQ(g.read_only, w.read_only);
  EXPECT_EQ(g.pending_ttl, w.pending_ttl);
  EXPECT_EQ(g.max_episode_entries, w.max_episode_entries);
}

// Keys and values with bit patterns a lossy encoding would disturb.
StoredEntry MakeEntry(EntryId id, const std::string& episode, int64_t step,
                      int key_dim = 4, int value_size = 18) {
  StoredEntry e;
  e.id = id;
  e.episode_id = episode;
  e.step = step;
  for (int i = 0; i < key_dim; ++i) {
    e.key.push_back(i % 4 == 1 ? -0.0f : (i % 4 == 3 ? 1e-42f : 0.1f * id + i));
  }
  for (int i = 0; i < value_size; ++i) {
    e.value.push_back(std::nextafter(static_cast<float>(id * 100 + i), 0.0f));
  }
  return e;
}

EpisodeRecord Outcome(const std::string& episode, EpisodeState state,
                      absl::Time at, std::vector<EntryId> ids = {}) {
  EpisodeRecord r;
  r.episode_id = episode;
  r.state = state;
  r.request_id = "req-" + episode;
  r.entry_ids = std::move(ids);
  r.decided_at = at;
  return r;
}

std::vector<StoredEntry> EntriesOf(Store& store, const std::string& ns) {
  std::vector<StoredEntry> out;
  absl::Status status = store.ForEachEntry(
      ns, [&](StoredEntry&& e) { out.push_back(std::move(e)); });
  EXPECT_TRUE(status.ok()) << status;
  return out;
}

std::vector<EntryId> IdsOf(const std::vector<StoredEntry>& entries) {
  std::vector<EntryId> ids;
  for (const StoredEntry& e : entries) ids.push_back(e.id);
  return ids;
}

StoredNamespace Find(Store& store, const std::string& ns) {
  absl::StatusOr<std::vector<StoredNamespace>> all = store.LoadNamespaces();
  EXPECT_TRUE(all.ok()) << all.status();
  if (all.ok()) {
    for (StoredNamespace& n : *all) {
      if (n.info.name == ns) return n;
    }
  }
  ADD_FAILURE() << "namespace " << ns << " not stored";
  return {};
}

void ExpectSameEntry(const StoredEntry& got, const StoredEntry& want) {
  EXPECT_EQ(got.id, want.id);
  EXPECT_EQ(got.episode_id, want.episode_id);
  EXPECT_EQ(got.step, want.step);
  EXPECT_EQ(Bits(got.key), Bits(want.key));
  EXPECT_EQ(Bits(got.value), Bits(want.value));
}

const absl::Time kT0 = absl::FromUnixMillis(1700000000000);

// ---- Namespaces ------------------------------------------------------------

TEST(SqliteStoreTest, CreateAndLoadRoundTripsEveryConfigField) {
  std::unique_ptr<Store> store = OpenStore(":memory:");
  ASSERT_NE(store, nullptr);
  const NamespaceInfo info = MakeInfo("ns.a");
  ASSERT_TRUE(store->CreateNamespace(info).ok());

  absl::StatusOr<std::vector<StoredNamespace>> all = store->LoadNamespaces();
  ASSERT_TRUE(all.ok()) << all.status();
  ASSERT_EQ(all->size(), 1u);
  ExpectSameInfo((*all)[0].info, info);
  const DurableCounters& c = (*all)[0].counters;
  EXPECT_EQ(c.commits, 0);
  EXPECT_EQ(c.aborts, 0);
  EXPECT_EQ(c.expired, 0);
  EXPECT_EQ(c.evictions, 0);
  EXPECT_EQ(c.committed_entries_total, 0);
  EXPECT_EQ(c.next_entry_id, 1u);
}

TEST(SqliteStoreTest, NamespacesSurviveReopen) {
  TempDb db;
  NamespaceInfo a = MakeInfo("alpha");
  NamespaceInfo b = MakeInfo("beta");
  b.config.policy = PolicyKind::kLfu;
  b.config.policy_seed = ~0ULL;
  b.config.read_only = false;
  b.config.value_shape = {50, 6};
  {
    std::unique_ptr<Store> store = OpenStore(db.path());
    ASSERT_NE(store, nullptr);
    ASSERT_TRUE(store->CreateNamespace(a).ok());
    ASSERT_TRUE(store->CreateNamespace(b).ok());
  }
  std::unique_ptr<Store> store = OpenStore(db.path());
  ASSERT_NE(store, nullptr);
  absl::StatusOr<std::vector<StoredNamespace>> all = store->LoadNamespaces();
  ASSERT_TRUE(all.ok()) << all.status();
  ASSERT_EQ(all->size(), 2u);
  ExpectSameInfo(Find(*store, "alpha").info, a);
  ExpectSameInfo(Find(*store, "beta").info, b);
}

TEST(SqliteStoreTest, CreateExistingNamespaceIsAlreadyExists) {
  std::unique_ptr<Store> store = OpenStore(":memory:");
  ASSERT_NE(store, nullptr);
  const NamespaceInfo original = MakeInfo("ns");
  ASSERT_TRUE(store->CreateNamespace(original).ok());
  NamespaceInfo other = MakeInfo("ns");
  other.config.capacity = 1;
  EXPECT_TRUE(absl::IsAlreadyExists(store->CreateNamespace(other)));
  ExpectSameInfo(Find(*store, "ns").info, original);
}

TEST(SqliteStoreTest, UpdateReplacesConfigAndKeepsCounters) {
  std::unique_ptr<Store> store = OpenStore(":memory:");
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->CreateNamespace(MakeInfo("ns")).ok());
  ASSERT_TRUE(
      store
          ->ApplyCommit("ns", Outcome("e1", EpisodeState::kCommitted, kT0, {1}),
                        {MakeEntry(1, "e1", 0)}, {})
          .ok());

  NamespaceInfo updated = MakeInfo("ns");
  NamespaceConfig& c = updated.config;
  c.key_space_fingerprint = "other-fp";
  c.key_dim = 8;
  c.value_shape = {50, 6};
  c.tau_levels = {0.5f};
  c.capacity = 99;
  c.policy = PolicyKind::kFifo;
  c.policy_seed = 0x8000000000000001ULL;
  c.default_t_hit = 0.333333343f;
  c.read_only = false;
  c.pending_ttl = absl::Seconds(3);
  c.max_episode_entries = 5;
  ASSERT_TRUE(store->UpdateNamespace(updated).ok());

  const StoredNamespace got = Find(*store, "ns");
  ExpectSameInfo(got.info, updated);
  EXPECT_EQ(got.counters.commits, 1);
  EXPECT_EQ(got.counters.next_entry_id, 2u);
  EXPECT_EQ(EntriesOf(*store, "ns").size(), 1u);
}

TEST(SqliteStoreTest, UpdateOrDropUnknownNamespaceIsNotFound) {
  std::unique_ptr<Store> store = OpenStore(":memory:");
  ASSERT_NE(store, nullptr);
  EXPECT_TRUE(absl::IsNotFound(store->UpdateNamespace(MakeInfo("missing"))));
  EXPECT_TRUE(absl::IsNotFound(store->DropNamespace("missing")));
  absl::StatusOr<std::vector<StoredNamespace>> all = store->LoadNamespaces();
  ASSERT_TRUE(all.ok());
  EXPECT_TRUE(all->empty());  // the failed update created nothing
}

TEST(SqliteStoreTest, DropRemovesEntriesOutcomesAndCheckpoint) {
  std::unique_ptr<Store> store = OpenStore(":memory:");
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->CreateNamespace(MakeInfo("gone")).ok());
  ASSERT_TRUE(store->CreateNamespace(MakeInfo("kept")).ok());
  for (const char* ns : {"gone", "kept"}) {
    ASSERT_TRUE(store
                    ->ApplyCommit(
                        ns, Outcome("e", EpisodeState::kCommitted, kT0, {1, 2}),
                        {MakeEntry(1, "e", 0), MakeEntry(2, "e", 1)}, {})
                    .ok());
    ASSERT_TRUE(store->SaveCheckpoint(ns, "ckpt").ok());
  }
  ASSERT_TRUE(store->DropNamespace("gone").ok());

  EXPECT_TRUE(absl::IsNotFound(
      store->ForEachEntry("gone", [](StoredEntry&&) { FAIL(); })));
  EXPECT_TRUE(absl::IsNotFound(store->LoadOutcomes("gone", kT0).status()));
  EXPECT_TRUE(absl::IsNotFound(store->LoadCheckpoint("gone").status()));
  EXPECT_EQ(EntriesOf(*store, "kept").size(), 2u);

  // Re-creating the name must not resurrect any of the old rows.
  ASSERT_TRUE(store->CreateNamespace(MakeInfo("gone")).ok());
  EXPECT_TRUE(EntriesOf(*store, "gone").empty());
  absl::StatusOr<std::vector<EpisodeRecord>> outcomes =
      store->LoadOutcomes("gone", absl::InfinitePast());
  ASSERT_TRUE(outcomes.ok());
  EXPECT_TRUE(outcomes->empty());
  EXPECT_TRUE(absl::IsNotFound(store->LoadCheckpoint("gone").status()));
  EXPECT_EQ(Find(*store, "gone").counters.commits, 0);
}

// ---- Commits -----------------------------------------------------------

TEST(SqliteStoreTest, ApplyCommitSurvivesReopenBitExact) {
  TempDb db;
  const std::vector<StoredEntry> first = {MakeEntry(1, "ep-1", 0),
                                          MakeEntry(2, "ep-1", 1)};
  const std::vector<StoredEntry> second = {MakeEntry(3, "ep-2", 0),
                                           MakeEntry(4, "ep-2", 7),
                                           MakeEntry(5, "ep-2", 9)};
  EpisodeRecord rec1 = Outcome("ep-1", EpisodeState::kCommitted, kT0, {1, 2});
  EpisodeRecord rec2 = Outcome("ep-2", EpisodeState::kCommitted,
                               kT0 + absl::Seconds(1), {3, 4, 5});
  {
    std::unique_ptr<Store> store = OpenStore(db.path());
    ASSERT_NE(store, nullptr);
    ASSERT_TRUE(store->CreateNamespace(MakeInfo("ns")).ok());
    ASSERT_TRUE(store->ApplyCommit("ns", rec1, first, {}).ok());
    ASSERT_TRUE(store->ApplyCommit("ns", rec2, second, {}).ok());
  }
  std::unique_ptr<Store> store = OpenStore(db.path());
  ASSERT_NE(store, nullptr);
  const std::vector<StoredEntry> got = EntriesOf(*store, "ns");
  ASSERT_EQ(got.size(), 5u);
  for (size_t i = 0; i < 2; ++i) ExpectSameEntry(got[i], first[i]);
  for (size_t i = 0; i < 3; ++i) ExpectSameEntry(got[2 + i], second[i]);

  absl::StatusOr<std::vector<EpisodeRecord>> outcomes =
      store->LoadOutcomes("ns", absl::InfinitePast());
  ASSERT_TRUE(outcomes.ok()) << outcomes.status();
  ASSERT_EQ(outcomes->size(), 2u);
  EXPECT_EQ((*outcomes)[0].episode_id, "ep-1");
  EXPECT_EQ((*outcomes)[0].state, EpisodeState::kCommitted);
  EXPECT_EQ((*outcomes)[0].request_id, "req-ep-1");
  EXPECT_EQ((*outcomes)[0].entry_ids, (std::vector<EntryId>{1, 2}));
  EXPECT_EQ((*outcomes)[0].decided_at, kT0);
  EXPECT_EQ((*outcomes)[1].entry_ids, (std::vector<EntryId>{3, 4, 5}));
  EXPECT_EQ((*outcomes)[1].decided_at, kT0 + absl::Seconds(1));

  const DurableCounters c = Find(*store, "ns").counters;
  EXPECT_EQ(c.commits, 2);
  EXPECT_EQ(c.committed_entries_total, 5);
  EXPECT_EQ(c.evictions, 0);
  EXPECT_EQ(c.next_entry_id, 6u);
}

TEST(SqliteStoreTest, ApplyCommitDeletesEvictedIds) {
  std::unique_ptr<Store> store = OpenStore(":memory:");
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->CreateNamespace(MakeInfo("ns")).ok());
  ASSERT_TRUE(
      store
          ->ApplyCommit("ns",
                        Outcome("a", EpisodeState::kCommitted, kT0, {1, 2, 3}),
                        {MakeEntry(1, "a", 0), MakeEntry(2, "a", 1),
                         MakeEntry(3, "a", 2)},
                        {})
          .ok());
  EpisodeRecord rec = Outcome("b", EpisodeState::kCommitted, kT0, {4, 5});
  rec.evicted = 2;
  ASSERT_TRUE(store
                  ->ApplyCommit("ns", rec,
                                {MakeEntry(4, "b", 0), MakeEntry(5, "b", 1)},
                                {1, 3})
                  .ok());

  EXPECT_EQ(IdsOf(EntriesOf(*store, "ns")), (std::vector<EntryId>{2, 4, 5}));
  const DurableCounters c = Find(*store, "ns").counters;
  EXPECT_EQ(c.evictions, 2);
  EXPECT_EQ(c.commits, 2);
  EXPECT_EQ(c.committed_entries_total, 5);
  absl::StatusOr<std::vector<EpisodeRecord>> outcomes =
      store->LoadOutcomes("ns", absl::InfinitePast());
  ASSERT_TRUE(outcomes.ok());
  ASSERT_EQ(outcomes->size(), 2u);
  EXPECT_EQ((*outcomes)[1].episode_id, "b");
  EXPECT_EQ((*outcomes)[1].evicted, 2);
}

TEST(SqliteStoreTest, ApplyCommitNeverLowersNextEntryId) {
  std::unique_ptr<Store> store = OpenStore(":memory:");
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->CreateNamespace(MakeInfo("ns")).ok());
  ASSERT_TRUE(store
                  ->ApplyCommit("ns",
                                Outcome("a", EpisodeState::kCommitted, kT0),
                                {MakeEntry(10, "a", 0)}, {})
                  .ok());
  EXPECT_EQ(Find(*store, "ns").counters.next_entry_id, 11u);
  ASSERT_TRUE(store
                  ->ApplyCommit("ns",
                                Outcome("b", EpisodeState::kCommitted, kT0),
                                {MakeEntry(4, "b", 0)}, {})
                  .ok());
  EXPECT_EQ(Find(*store, "ns").counters.next_entry_id, 11u);
  // An empty commit still counts as a commit and leaves the id alone.
  ASSERT_TRUE(store
                  ->ApplyCommit(
                      "ns", Outcome("c", EpisodeState::kCommitted, kT0), {}, {})
                  .ok());
  const DurableCounters c = Find(*store, "ns").counters;
  EXPECT_EQ(c.next_entry_id, 11u);
  EXPECT_EQ(c.commits, 3);
  EXPECT_EQ(c.committed_entries_total, 2);
}

TEST(SqliteStoreTest, FailedApplyCommitChangesNothing) {
  std::unique_ptr<Store> store = OpenStore(":memory:");
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->CreateNamespace(MakeInfo("ns")).ok());
  ASSERT_TRUE(
      store
          ->ApplyCommit("ns", Outcome("a", EpisodeState::kCommitted, kT0),
                        {MakeEntry(1, "a", 0), MakeEntry(2, "a", 1)}, {})
          .ok());
  // Entry 7 is inserted and id 1 evicted before the duplicate id 2 fails:
  // all of it must roll back.
  absl::Status status =
      store->ApplyCommit("ns", Outcome("b", EpisodeState::kCommitted, kT0),
                         {MakeEntry(7, "b", 0), MakeEntry(2, "b", 1)}, {1});
  EXPECT_FALSE(status.ok());

  EXPECT_EQ(IdsOf(EntriesOf(*store, "ns")), (std::vector<EntryId>{1, 2}));
  const DurableCounters c = Find(*store, "ns").counters;
  EXPECT_EQ(c.commits, 1);
  EXPECT_EQ(c.committed_entries_total, 2);
  EXPECT_EQ(c.evictions, 0);
  EXPECT_EQ(c.next_entry_id, 3u);
  absl::StatusOr<std::vector<EpisodeRecord>> outcomes =
      store->LoadOutcomes("ns", absl::InfinitePast());
  ASSERT_TRUE(outcomes.ok());
  ASSERT_EQ(outcomes->size(), 1u);
  EXPECT_EQ((*outcomes)[0].episode_id, "a");
  // The store is still usable after the rollback.
  EXPECT_TRUE(store
                  ->ApplyCommit("ns",
                                Outcome("b", EpisodeState::kCommitted, kT0),
                                {MakeEntry(3, "b", 0)}, {})
                  .ok());
}

TEST(SqliteStoreTest, ApplyCommitRejectsNonCommittedStateAndBadIds) {
  std::unique_ptr<Store> store = OpenStore(":memory:");
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->CreateNamespace(MakeInfo("ns")).ok());
  for (EpisodeState s : {EpisodeState::kPending, EpisodeState::kAborted,
                         EpisodeState::kExpired}) {
    EXPECT_TRUE(absl::IsInvalidArgument(store->ApplyCommit(
        "ns", Outcome("a", s, kT0), {MakeEntry(1, "a", 0)}, {})));
  }
  for (EntryId bad : {EntryId{0}, ~EntryId{0}}) {
    EXPECT_TRUE(absl::IsInvalidArgument(
        store->ApplyCommit("ns", Outcome("a", EpisodeState::kCommitted, kT0),
                           {MakeEntry(bad, "a", 0)}, {})));
  }
  EXPECT_TRUE(EntriesOf(*store, "ns").empty());
  EXPECT_EQ(Find(*store, "ns").counters.commits, 0);
}

// ---- Outcomes ------------------------------------------------------------

TEST(SqliteStoreTest, RecordOutcomeCountsAbortsAndExpiriesDurably) {
  TempDb db;
  {
    std::unique_ptr<Store> store = OpenStore(db.path());
    ASSERT_NE(store, nullptr);
    ASSERT_TRUE(store->CreateNamespace(MakeInfo("ns")).ok());
    EpisodeRecord aborted = Outcome("ab", EpisodeState::kAborted, kT0);
    aborted.discarded = 4;
    ASSERT_TRUE(store->RecordOutcome("ns", aborted).ok());
    ASSERT_TRUE(store
                    ->RecordOutcome("ns", Outcome("ex1", EpisodeState::kExpired,
                                                  kT0 + absl::Seconds(1)))
                    .ok());
    ASSERT_TRUE(store
                    ->RecordOutcome("ns", Outcome("ex2", EpisodeState::kExpired,
                                                  kT0 + absl::Seconds(2)))
                    .ok());
  }
  std::unique_ptr<Store> store = OpenStore(db.path());
  ASSERT_NE(store, nullptr);
  const DurableCounters c = Find(*store, "ns").counters;
  EXPECT_EQ(c.aborts, 1);
  EXPECT_EQ(c.expired, 2);
  EXPECT_EQ(c.commits, 0);
  absl::StatusOr<std::vector<EpisodeRecord>> outcomes =
      store->LoadOutcomes("ns", absl::InfinitePast());
  ASSERT_TRUE(outcomes.ok()) << outcomes.status();
  ASSERT_EQ(outcomes->size(), 3u);
  EXPECT_EQ((*outcomes)[0].episode_id, "ab");
  EXPECT_EQ((*outcomes)[0].state, EpisodeState::kAborted);
  EXPECT_EQ((*outcomes)[0].discarded, 4);
  EXPECT_EQ((*outcomes)[0].request_id, "req-ab");
  EXPECT_TRUE((*outcomes)[0].entry_ids.empty());
  EXPECT_EQ((*outcomes)[1].state, EpisodeState::kExpired);
  EXPECT_EQ((*outcomes)[2].state, EpisodeState::kExpired);
}

TEST(SqliteStoreTest, RecordOutcomeRejectsPendingAndCommitted) {
  std::unique_ptr<Store> store = OpenStore(":memory:");
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->CreateNamespace(MakeInfo("ns")).ok());
  EXPECT_TRUE(absl::IsInvalidArgument(
      store->RecordOutcome("ns", Outcome("a", EpisodeState::kPending, kT0))));
  EXPECT_TRUE(absl::IsInvalidArgument(
      store->RecordOutcome("ns", Outcome("a", EpisodeState::kCommitted, kT0))));
  absl::StatusOr<std::vector<EpisodeRecord>> outcomes =
      store->LoadOutcomes("ns", absl::InfinitePast());
  ASSERT_TRUE(outcomes.ok());
  EXPECT_TRUE(outcomes->empty());
  const DurableCounters c = Find(*store, "ns").counters;
  EXPECT_EQ(c.aborts + c.expired + c.commits, 0);
}

TEST(SqliteStoreTest, RecordOutcomeReplacesEarlierRecordOfSameEpisode) {
  std::unique_ptr<Store> store = OpenStore(":memory:");
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->CreateNamespace(MakeInfo("ns")).ok());
  ASSERT_TRUE(
      store->RecordOutcome("ns", Outcome("e", EpisodeState::kExpired, kT0))
          .ok());
  EpisodeRecord later =
      Outcome("e", EpisodeState::kAborted, kT0 + absl::Seconds(5));
  later.discarded = 3;
  ASSERT_TRUE(store->RecordOutcome("ns", later).ok());

  absl::StatusOr<std::vector<EpisodeRecord>> outcomes =
      store->LoadOutcomes("ns", absl::InfinitePast());
  ASSERT_TRUE(outcomes.ok());
  ASSERT_EQ(outcomes->size(), 1u);
  EXPECT_EQ((*outcomes)[0].state, EpisodeState::kAborted);
  EXPECT_EQ((*outcomes)[0].discarded, 3);
  EXPECT_EQ((*outcomes)[0].decided_at, kT0 + absl::Seconds(5));
}

std::vector<std::string> EpisodesSince(Store& store, const std::string& ns,
                                       absl::Time since) {
  absl::StatusOr<std::vector<EpisodeRecord>> outcomes =
      store.LoadOutcomes(ns, since);
  EXPECT_TRUE(outcomes.ok()) << outcomes.status();
  std::vector<std::string> ids;
  if (outcomes.ok()) {
    for (const EpisodeRecord& r : *outcomes) ids.push_back(r.episode_id);
  }
  return ids;
}

TEST(SqliteStoreTest, LoadOutcomesFiltersByDecisionTime) {
  std::unique_ptr<Store> store = OpenStore(":memory:");
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->CreateNamespace(MakeInfo("ns")).ok());
  ASSERT_TRUE(store
                  ->ApplyCommit("ns",
                                Outcome("c0", EpisodeState::kCommitted, kT0),
                                {}, {})
                  .ok());
  ASSERT_TRUE(store
                  ->RecordOutcome("ns", Outcome("a1", EpisodeState::kAborted,
                                                kT0 + absl::Seconds(1)))
                  .ok());
  ASSERT_TRUE(store
                  ->RecordOutcome("ns", Outcome("x2", EpisodeState::kExpired,
                                                kT0 + absl::Seconds(2)))
                  .ok());

  using V = std::vector<std::string>;
  EXPECT_EQ(EpisodesSince(*store, "ns", absl::InfinitePast()),
            (V{"c0", "a1", "x2"}));
  EXPECT_EQ(EpisodesSince(*store, "ns", kT0 + absl::Seconds(1)),
            (V{"a1", "x2"}));  // "at or after"
  EXPECT_EQ(EpisodesSince(*store, "ns", kT0 + absl::Milliseconds(1001)),
            (V{"x2"}));
  EXPECT_TRUE(EpisodesSince(*store, "ns", kT0 + absl::Seconds(3)).empty());
}

TEST(SqliteStoreTest, PruneOutcomesForgetsOlderOutcomesInEveryNamespace) {
  std::unique_ptr<Store> store = OpenStore(":memory:");
  ASSERT_NE(store, nullptr);
  for (const char* ns : {"a", "b"}) {
    ASSERT_TRUE(store->CreateNamespace(MakeInfo(ns)).ok());
    for (int i = 0; i < 3; ++i) {
      ASSERT_TRUE(store
                      ->RecordOutcome(ns, Outcome(absl::StrCat("e", i),
                                                  EpisodeState::kAborted,
                                                  kT0 + absl::Seconds(i)))
                      .ok());
    }
  }
  ASSERT_TRUE(store->PruneOutcomes(kT0 + absl::Seconds(1)).ok());
  using V = std::vector<std::string>;
  EXPECT_EQ(EpisodesSince(*store, "a", absl::InfinitePast()), (V{"e1", "e2"}));
  EXPECT_EQ(EpisodesSince(*store, "b", absl::InfinitePast()), (V{"e1", "e2"}));
  // Pruning forgets records, not counts.
  EXPECT_EQ(Find(*store, "a").counters.aborts, 3);
}

// ---- Evictions and checkpoints
// -------------------------------------------------

TEST(SqliteStoreTest, EvictEntriesCountsOnlyEntriesThatExisted) {
  std::unique_ptr<Store> store = OpenStore(":memory:");
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->CreateNamespace(MakeInfo("ns")).ok());
  ASSERT_TRUE(store
                  ->ApplyCommit("ns",
                                Outcome("a", EpisodeState::kCommitted, kT0),
                                {MakeEntry(1, "a", 0), MakeEntry(2, "a", 1),
                                 MakeEntry(3, "a", 2)},
                                {})
                  .ok());
  ASSERT_TRUE(store->EvictEntries("ns", {1, 3, 99}).ok());
  EXPECT_EQ(IdsOf(EntriesOf(*store, "ns")), (std::vector<EntryId>{2}));
  EXPECT_EQ(Find(*store, "ns").counters.evictions, 2);
  ASSERT_TRUE(store->EvictEntries("ns", {1}).ok());  // already gone
  EXPECT_EQ(Find(*store, "ns").counters.evictions, 2);
}

TEST(SqliteStoreTest, CheckpointSaveReplaceLoadSurvivesReopen) {
  TempDb db;
  const std::string binary("\x00\x01\xff policy\x00state", 16);
  {
    std::unique_ptr<Store> store = OpenStore(db.path());
    ASSERT_NE(store, nullptr);
    ASSERT_TRUE(store->CreateNamespace(MakeInfo("ns")).ok());
    EXPECT_TRUE(absl::IsNotFound(store->LoadCheckpoint("ns").status()));
    ASSERT_TRUE(store->SaveCheckpoint("ns", "first").ok());
    ASSERT_TRUE(store->SaveCheckpoint("ns", binary).ok());
    absl::StatusOr<std::string> got = store->LoadCheckpoint("ns");
    ASSERT_TRUE(got.ok()) << got.status();
    EXPECT_EQ(*got, binary);
  }
  std::unique_ptr<Store> store = OpenStore(db.path());
  ASSERT_NE(store, nullptr);
  absl::StatusOr<std::string> got = store->LoadCheckpoint("ns");
  ASSERT_TRUE(got.ok()) << got.status();
  EXPECT_EQ(*got, binary);
  // An empty checkpoint is a checkpoint, not "none".
  ASSERT_TRUE(store->SaveCheckpoint("ns", "").ok());
  got = store->LoadCheckpoint("ns");
  ASSERT_TRUE(got.ok()) << got.status();
  EXPECT_EQ(*got, "");
}

TEST(SqliteStoreTest, MethodsOnUnknownNamespaceAreNotFound) {
  std::unique_ptr<Store> store = OpenStore(":memory:");
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->CreateNamespace(MakeInfo("known")).ok());
  const std::string ns = "unknown";
  EXPECT_TRUE(absl::IsNotFound(
      store->ApplyCommit(ns, Outcome("a", EpisodeState::kCommitted, kT0),
                         {MakeEntry(1, "a", 0)}, {})));
  EXPECT_TRUE(absl::IsNotFound(
      store->RecordOutcome(ns, Outcome("a", EpisodeState::kAborted, kT0))));
  EXPECT_TRUE(absl::IsNotFound(store->EvictEntries(ns, {1})));
  EXPECT_TRUE(
      absl::IsNotFound(store->ForEachEntry(ns, [](StoredEntry&&) { FAIL(); })));
  EXPECT_TRUE(absl::IsNotFound(store->LoadOutcomes(ns, kT0).status()));
  EXPECT_TRUE(absl::IsNotFound(store->SaveCheckpoint(ns, "x")));
  EXPECT_TRUE(absl::IsNotFound(store->LoadCheckpoint(ns).status()));
  absl::StatusOr<std::vector<StoredNamespace>> all = store->LoadNamespaces();
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->size(), 1u);
}

// ---- File format and durability settings -----------------------------------

TEST(SqliteStoreTest, FileIsInWalModeWithSchemaVersion) {
  TempDb db;
  std::unique_ptr<Store> store = OpenStore(db.path());
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(QueryRaw(db.path(), "PRAGMA journal_mode"), "wal");
  EXPECT_EQ(QueryRaw(db.path(), "PRAGMA user_version"), "3");
  EXPECT_EQ(QueryRaw(db.path(),
                     "SELECT count(*) FROM sqlite_master WHERE type = 'table' "
                     "AND name IN ('namespaces', 'entries', 'episodes', "
                     "'robots', 'checkpoints')"),
            "5");
}

TEST(SqliteStoreTest, RefusesFileWithOtherSchemaVersion) {
  TempDb db;
  {
    std::unique_ptr<Store> store = OpenStore(db.path());
    ASSERT_NE(store, nullptr);
    ASSERT_TRUE(store->CreateNamespace(MakeInfo("ns")).ok());
  }
  ExecRaw(OpenRaw(db.path()).get(), "PRAGMA user_version = 4");
  SqliteStoreOptions options;
  options.path = db.path();
  absl::StatusOr<std::unique_ptr<Store>> store = OpenSqliteStore(options);
  EXPECT_TRUE(absl::IsFailedPrecondition(store.status())) << store.status();
  EXPECT_EQ(QueryRaw(db.path(), "PRAGMA user_version"), "4");  // untouched
}

TEST(SqliteStoreTest, RefusesForeignDatabaseWithoutSchemaVersion) {
  TempDb db;
  ExecRaw(OpenRaw(db.path()).get(), "CREATE TABLE unrelated (x INTEGER)");
  SqliteStoreOptions options;
  options.path = db.path();
  absl::StatusOr<std::unique_ptr<Store>> store = OpenSqliteStore(options);
  EXPECT_TRUE(absl::IsFailedPrecondition(store.status())) << store.status();
  EXPECT_EQ(QueryRaw(db.path(), "SELECT count(*) FROM sqlite_master"), "1");
}

TEST(SqliteStoreTest, CorruptBlobsAreDataLoss) {
  TempDb db;
  {
    std::unique_ptr<Store> store = OpenStore(db.path());
    ASSERT_NE(store, nullptr);
    ASSERT_TRUE(store->CreateNamespace(MakeInfo("ns")).ok());
    ASSERT_TRUE(store
                    ->ApplyCommit(
                        "ns", Outcome("a", EpisodeState::kCommitted, kT0, {1}),
                        {MakeEntry(1, "a", 0)}, {})
                    .ok());
  }
  {
    RawDb raw = OpenRaw(db.path());
    ExecRaw(raw.get(), "UPDATE entries SET key = x'0102030405'");
    ExecRaw(raw.get(), "UPDATE episodes SET entry_ids = x'01020304050607'");
    ExecRaw(raw.get(), "UPDATE namespaces SET tau_levels = x'010203'");
  }
  std::unique_ptr<Store> store = OpenStore(db.path());
  ASSERT_NE(store, nullptr);
  EXPECT_TRUE(
      absl::IsDataLoss(store->ForEachEntry("ns", [](StoredEntry&&) {})));
  EXPECT_TRUE(absl::IsDataLoss(
      store->LoadOutcomes("ns", absl::InfinitePast()).status()));
  EXPECT_TRUE(absl::IsDataLoss(store->LoadNamespaces().status()));
}

// Wraps the default VFS to count xSync calls (fsyncs) of the files SQLite
// opens while it is installed.
class SyncCountingVfs {
 public:
  SyncCountingVfs() {
    real_ = sqlite3_vfs_find(nullptr);
    vfs_.iVersion = 1;
    vfs_.szOsFile = static_cast<int>(sizeof(File)) + real_->szOsFile;
    vfs_.mxPathname = real_->mxPathname;
    vfs_.zName = "sync-counting";
    vfs_.pAppData = this;
    InstallForwarders();
    sqlite3_vfs_register(&vfs_, /*makeDflt=*/1);
  }
  ~SyncCountingVfs() {
    sqlite3_vfs_unregister(&vfs_);
    sqlite3_vfs_register(real_, /*makeDflt=*/1);
  }
  int syncs() const { return syncs_.load(); }
  void Reset() { syncs_ = 0; }

 private:
  struct File {
    sqlite3_file base;
    SyncCountingVfs* owner;
    sqlite3_file* real() { return reinterpret_cast<sqlite3_file*>(this + 1); }
  };
  static SyncCountingVfs* Self(sqlite3_vfs* v) {
    return static_cast<SyncCountingVfs*>(v->pAppData);
  }
  static sqlite3_vfs* Real(sqlite3_vfs* v) { return Self(v)->real_; }
  static sqlite3_file* Real(sqlite3_file* f) {
    return reinterpret_cast<File*>(f)->real();
  }
  static const sqlite3_io_methods* M(sqlite3_file* f) {
    return Real(f)->pMethods;
  }
  static int Open(sqlite3_vfs* v, const char* name, sqlite3_file* file,
                  int flags, int* out_flags) {
    File* f = reinterpret_cast<File*>(file);
    f->base.pMethods = nullptr;
    f->owner = Self(v);
    const int rc = Real(v)->xOpen(Real(v), name, f->real(), flags, out_flags);
    if (f->real()->pMethods != nullptr) f->base.pMethods = &kIo;
    return rc;
  }
  void InstallForwarders();

  static const sqlite3_io_methods kIo;
  sqlite3_vfs* real_ = nullptr;
  sqlite3_vfs vfs_{};
  std::atomic<int> syncs_{0};
};

// iVersion 2: the shared-memory methods WAL needs; no memory mapping.
const sqlite3_io_methods SyncCountingVfs::kIo = {
    2,
    [](sqlite3_file* f) { return M(f)->xClose(Real(f)); },
    [](sqlite3_file* f, void* b, int n, sqlite3_int64 o) {
      return M(f)->xRead(Real(f), b, n, o);
    },
    [](sqlite3_file* f, const void* b, int n, sqlite3_int64 o) {
      return M(f)->xWrite(Real(f), b, n, o);
    },
    [](sqlite3_file* f, sqlite3_int64 n) {
      return M(f)->xTruncate(Real(f), n);
    },
    [](sqlite3_file* f, int flags) {
      ++reinterpret_cast<File*>(f)->owner->syncs_;
      return M(f)->xSync(Real(f), flags);
    },
    [](sqlite3_file* f, sqlite3_int64* n) {
      return M(f)->xFileSize(Real(f), n);
    },
    [](sqlite3_file* f, int l) { return M(f)->xLock(Real(f), l); },
    [](sqlite3_file* f, int l) { return M(f)->xUnlock(Real(f), l); },
    [](sqlite3_file* f, int* r) {
      return M(f)->xCheckReservedLock(Real(f), r);
    },
    [](sqlite3_file* f, int op, void* a) {
      return M(f)->xFileControl(Real(f), op, a);
    },
    [](sqlite3_file* f) { return M(f)->xSectorSize(Real(f)); },
    [](sqlite3_file* f) { return M(f)->xDeviceCharacteristics(Real(f)); },
    [](sqlite3_file* f, int pg, int sz, int ext, void volatile** p) {
      return M(f)->xShmMap(Real(f), pg, sz, ext, p);
    },
    [](sqlite3_file* f, int off, int n, int flags) {
      return M(f)->xShmLock(Real(f), off, n, flags);
    },
    [](sqlite3_file* f) { M(f)->xShmBarrier(Real(f)); },
    [](sqlite3_file* f, int del) { return M(f)->xShmUnmap(Real(f), del); },
    nullptr,
    nullptr,
};

void SyncCountingVfs::InstallForwarders() {
  vfs_.xOpen = &Open;
  vfs_.xDelete = [](sqlite3_vfs* v, const char* n, int sync) {
    return Real(v)->xDelete(Real(v), n, sync);
  };
  vfs_.xAccess = [](sqlite3_vfs* v, const char* n, int flags, int* out) {
    return Real(v)->xAccess(Real(v), n, flags, out);
  };
  vfs_.xFullPathname = [](sqlite3_vfs* v, const char* n, int size, char* out) {
    return Real(v)->xFullPathname(Real(v), n, size, out);
  };
  vfs_.xDlOpen = [](sqlite3_vfs* v, const char* n) {
    return Real(v)->xDlOpen(Real(v), n);
  };
  vfs_.xDlError = [](sqlite3_vfs* v, int n, char* msg) {
    Real(v)->xDlError(Real(v), n, msg);
  };
  vfs_.xDlSym = [](sqlite3_vfs* v, void* h, const char* s) {
    return Real(v)->xDlSym(Real(v), h, s);
  };
  vfs_.xDlClose = [](sqlite3_vfs* v, void* h) {
    Real(v)->xDlClose(Real(v), h);
  };
  vfs_.xRandomness = [](sqlite3_vfs* v, int n, char* out) {
    return Real(v)->xRandomness(Real(v), n, out);
  };
  vfs_.xSleep = [](sqlite3_vfs* v, int us) {
    return Real(v)->xSleep(Real(v), us);
  };
  vfs_.xCurrentTime = [](sqlite3_vfs* v, double* t) {
    return Real(v)->xCurrentTime(Real(v), t);
  };
  vfs_.xGetLastError = [](sqlite3_vfs* v, int n, char* msg) {
    return Real(v)->xGetLastError(Real(v), n, msg);
  };
}

// Syncs caused by one ApplyCommit of 100 entries with d = 500 keys, after
// a warm-up commit (the first frame of a new WAL also syncs its header).
int SyncsOfLargeCommit(const std::string& path, bool sync_full) {
  SyncCountingVfs vfs;
  std::unique_ptr<Store> store = OpenStore(path, sync_full);
  if (store == nullptr) return -1;
  EXPECT_TRUE(store->CreateNamespace(MakeInfo("ns")).ok());
  EXPECT_TRUE(store
                  ->ApplyCommit("ns",
                                Outcome("w", EpisodeState::kCommitted, kT0),
                                {MakeEntry(1, "w", 0, 500, 300)}, {})
                  .ok());
  std::vector<StoredEntry> added;
  std::vector<EntryId> ids;
  for (EntryId id = 2; id < 102; ++id) {
    added.push_back(MakeEntry(id, "big", static_cast<int64_t>(id), 500, 300));
    ids.push_back(id);
  }
  vfs.Reset();
  EXPECT_TRUE(store
                  ->ApplyCommit(
                      "ns", Outcome("big", EpisodeState::kCommitted, kT0, ids),
                      added, {1})
                  .ok());
  const int syncs = vfs.syncs();
  EXPECT_EQ(EntriesOf(*store, "ns").size(), 100u);
  store.reset();  // closes the connection while the VFS is still installed
  return syncs;
}

TEST(SqliteStoreTest, CommitOfHundredEntriesCostsOneFsync) {
  TempDb db;
  EXPECT_EQ(SyncsOfLargeCommit(db.path(), /*sync_full=*/true), 1);
}

TEST(SqliteStoreTest, NormalSyncCommitDoesNotFsync) {
  TempDb db;
  // synchronous=NORMAL in WAL mode syncs only at checkpoints.
  EXPECT_EQ(SyncsOfLargeCommit(db.path(), /*sync_full=*/false), 0);
}

// Another connection holds the write lock: a write waits for it up to
// the busy timeout, and succeeds once the lock is let go in that time, or
// fails INTERNAL if it is not. Asserted by order and outcome, not time.
absl::StatusOr<std::unique_ptr<Store>> OpenWithBusyTimeout(
    const std::string& path, absl::Duration busy_timeout) {
  SqliteStoreOptions options;
  options.path = path;
  options.busy_timeout = busy_timeout;
  return OpenSqliteStore(options);
}

TEST(SqliteStoreTest, AWriteWaitsForAnotherWritersLock) {
  TempDb db;
  auto opened = OpenWithBusyTimeout(db.path(), absl::Hours(1));
  ASSERT_TRUE(opened.ok()) << opened.status();
  Store& store = **opened;
  ASSERT_TRUE(store.CreateNamespace(MakeInfo("ns")).ok());
  RawDb other = OpenRaw(db.path());
  ExecRaw(other.get(), "BEGIN IMMEDIATE");  // holds the write lock
  absl::Notification writing, written;
  absl::Status status;
  std::thread writer([&] {
    writing.Notify();
    status = store.SaveCheckpoint("ns", "x");
    written.Notify();
  });
  writing.WaitForNotification();
  // Time for the write to reach the lock (a write that did not wait for
  // it would fail INTERNAL below); nothing here measures how long.
  absl::SleepFor(absl::Milliseconds(100));
  EXPECT_FALSE(written.HasBeenNotified());
  ExecRaw(other.get(), "ROLLBACK");  // the waiting write goes ahead
  writer.join();
  EXPECT_TRUE(written.HasBeenNotified());
  EXPECT_TRUE(status.ok()) << status;
  EXPECT_EQ(*store.LoadCheckpoint("ns"), "x");
}

TEST(SqliteStoreTest, BusyDatabaseFailsAfterBusyTimeoutAndRecovers) {
  TempDb db;
  auto opened = OpenWithBusyTimeout(db.path(), absl::Milliseconds(1));
  ASSERT_TRUE(opened.ok()) << opened.status();
  Store& store = **opened;
  ASSERT_TRUE(store.CreateNamespace(MakeInfo("ns")).ok());

  RawDb other = OpenRaw(db.path());
  ExecRaw(other.get(), "BEGIN IMMEDIATE");  // holds the write lock
  absl::Status status = store.SaveCheckpoint("ns", "x");
  EXPECT_TRUE(absl::IsInternal(status)) << status;
  // WAL readers are not blocked by the other writer.
  EXPECT_TRUE(store.LoadNamespaces().ok());

  ExecRaw(other.get(), "ROLLBACK");
  EXPECT_TRUE(store.SaveCheckpoint("ns", "x").ok());
  absl::StatusOr<std::string> got = store.LoadCheckpoint("ns");
  ASSERT_TRUE(got.ok()) << got.status();
  EXPECT_EQ(*got, "x");
}

TEST(SqliteStoreTest, ConcurrentCommitsFromManyThreadsAllLand) {
  TempDb db;
  std::unique_ptr<Store> store = OpenStore(db.path(), /*sync_full=*/false);
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->CreateNamespace(MakeInfo("ns")).ok());
  constexpr int kThreads = 8;
  constexpr int kPerThread = 10;
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < kPerThread; ++i) {
        const EntryId id = static_cast<EntryId>(t * kPerThread + i + 1);
        const std::string ep = absl::StrCat("t", t, "-", i);
        if (!store
                 ->ApplyCommit("ns",
                               Outcome(ep, EpisodeState::kCommitted, kT0, {id}),
                               {MakeEntry(id, ep, 0)}, {})
                 .ok()) {
          ++failures;
        }
      }
    });
  }
  for (std::thread& th : threads) th.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(EntriesOf(*store, "ns").size(),
            static_cast<size_t>(kThreads * kPerThread));
  const DurableCounters c = Find(*store, "ns").counters;
  EXPECT_EQ(c.commits, kThreads * kPerThread);
  EXPECT_EQ(c.next_entry_id, static_cast<EntryId>(kThreads * kPerThread + 1));
}

TEST(SqliteStoreTest, OpenFailsForUnreachablePath) {
  SqliteStoreOptions options;
  options.path = ::testing::TempDir() + "no/such/dir/store.db";
  EXPECT_FALSE(OpenSqliteStore(options).ok());
}

}  // namespace
}  // namespace actioncache::cache
