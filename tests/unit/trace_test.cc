// Query traces: the writer / reader round trip, torn and corrupt files,
// the tracing decorator over an embedded cache, and LoadTrace.
#include "actioncache/cache/trace.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include "actioncache/common/clock.h"
#include "actioncache/eval/trace_file.h"
#include "../support/cache_episodes.h"

namespace actioncache::cache {
namespace {

using ::actioncache::testing::AbortAs;
using ::actioncache::testing::CommitAs;
using ::actioncache::testing::StageAs;

constexpr char kNs[] = "pi05";
constexpr char kFp[] = "fp-1";
constexpr int kDim = 8;

std::vector<float> AxisKey(int i, float scale = 1.0f) {
  std::vector<float> k(kDim, 0.0f);
  k[i % kDim] = scale;
  return k;
}

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/trace_test_" + name + "_" +
         std::to_string(std::random_device{}()) + ".trace";
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

std::unique_ptr<TraceWriter> OpenWriter(const std::string& path,
                                        const Clock* clock = nullptr) {
  TraceWriterOptions o;
  o.path = path;
  o.clock = clock;
  auto w = TraceWriter::Open(o);
  EXPECT_TRUE(w.ok()) << w.status();
  return w.ok() ? *std::move(w) : nullptr;
}

LookupResult Result(bool hit, float similarity, EntryId id) {
  LookupResult r;
  r.hit = hit;
  r.similarity = similarity;
  r.t_hit = 0.9f;
  r.entry_id = id;
  return r;
}

// Three records: lookup, commit (two keys), abort.
void WriteThree(const std::string& path, const Clock* clock = nullptr) {
  std::unique_ptr<TraceWriter> w = OpenWriter(path, clock);
  LookupOptions ro;
  ro.read_only = true;
  ASSERT_TRUE(w->AppendLookup(kNs, ro, AxisKey(1, 2.0f),
                              Result(true, 0.95f, 7)).ok());
  ASSERT_TRUE(w->AppendCommit(kNs, "ep-1", {AxisKey(2), AxisKey(3)}).ok());
  ASSERT_TRUE(w->AppendAbort("other", "ep-2").ok());
  EXPECT_EQ(w->records_written(), 3u);
}

TEST(TraceFileTest, RecordsRoundTrip) {
  const std::string path = TempPath("roundtrip");
  ManualClock clock(absl::FromUnixMicros(1'000'000));
  WriteThree(path, &clock);
  auto records = ReadTrace(path);
  ASSERT_TRUE(records.ok()) << records.status();
  ASSERT_EQ(records->size(), 3u);
  const TraceRecord& look = (*records)[0];
  EXPECT_EQ(look.kind, TraceRecordKind::kLookup);
  EXPECT_EQ(look.sequence, 1u);
  EXPECT_EQ(look.time_unix_micros, 1'000'000);
  EXPECT_EQ(look.ns, kNs);
  EXPECT_TRUE(look.read_only);
  EXPECT_FALSE(look.prefill);
  EXPECT_TRUE(look.hit);
  EXPECT_FLOAT_EQ(look.similarity, 0.95f);
  EXPECT_FLOAT_EQ(look.t_hit, 0.9f);
  EXPECT_EQ(look.entry_id, 7u);
  EXPECT_EQ(look.key, AxisKey(1, 2.0f));  // as given, not normalised
  const TraceRecord& commit = (*records)[1];
  EXPECT_EQ(commit.kind, TraceRecordKind::kCommit);
  EXPECT_EQ(commit.sequence, 2u);
  EXPECT_EQ(commit.episode_id, "ep-1");
  EXPECT_EQ(commit.keys, (std::vector<std::vector<float>>{AxisKey(2), AxisKey(3)}));
  const TraceRecord& abort = (*records)[2];
  EXPECT_EQ(abort.kind, TraceRecordKind::kAbort);
  EXPECT_EQ(abort.sequence, 3u);
  EXPECT_EQ(abort.ns, "other");
  EXPECT_EQ(abort.episode_id, "ep-2");
  std::remove(path.c_str());
}

TEST(TraceFileTest, TruncatedLastRecordIsDropped) {
  const std::string path = TempPath("full");
  WriteThree(path);
  const std::string bytes = ReadBytes(path);
  // Where the abort record starts: the file minus its length.
  std::unique_ptr<TraceWriter> probe = OpenWriter(path);
  ASSERT_TRUE(probe->AppendAbort("other", "ep-2").ok());
  probe.reset();
  const size_t abort_size = ReadBytes(path).size() - 8;
  const size_t two_records = bytes.size() - abort_size;
  const std::string cut = TempPath("cut");
  for (size_t size = two_records; size < bytes.size(); ++size) {
    WriteBytes(cut, bytes.substr(0, size));
    auto records = ReadTrace(cut);
    ASSERT_TRUE(records.ok()) << size << ": " << records.status();
    EXPECT_EQ(records->size(), 2u) << size;
  }
  WriteBytes(cut, bytes.substr(0, 8));
  EXPECT_TRUE(ReadTrace(cut)->empty());
  std::remove(cut.c_str());
  std::remove(path.c_str());
}

TEST(TraceFileTest, BadFilesAreErrors) {
  const std::string path = TempPath("bad");
  WriteThree(path);
  const std::string bytes = ReadBytes(path);
  const std::string bad = TempPath("corrupt");
  EXPECT_EQ(ReadTrace(bad).status().code(), absl::StatusCode::kNotFound);
  WriteBytes(bad, "ACT");
  EXPECT_EQ(ReadTrace(bad).status().code(), absl::StatusCode::kDataLoss);
  std::string newer = bytes;
  newer[4] = 2;
  WriteBytes(bad, newer);
  EXPECT_EQ(ReadTrace(bad).status().code(), absl::StatusCode::kUnimplemented);
  std::string unknown_kind = bytes;
  unknown_kind[8 + 4] = 9;  // first record's kind byte
  WriteBytes(bad, unknown_kind);
  EXPECT_EQ(ReadTrace(bad).status().code(), absl::StatusCode::kDataLoss);
  std::string long_string = bytes;
  long_string[8 + 4 + 1 + 16] = 100;  // namespace length past the record
  WriteBytes(bad, long_string);
  EXPECT_EQ(ReadTrace(bad).status().code(), absl::StatusCode::kDataLoss);
  std::remove(bad.c_str());
  std::remove(path.c_str());
}

TEST(TraceFileTest, UnwritablePathFailsToOpen) {
  TraceWriterOptions o;
  o.path = "/nonexistent-dir/x.trace";
  EXPECT_FALSE(TraceWriter::Open(o).ok());
  o.path = "";
  EXPECT_EQ(TraceWriter::Open(o).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(TraceFileTest, ConcurrentAppendsGetDistinctSequences) {
  const std::string path = TempPath("threads");
  constexpr int kThreads = 4, kEach = 200;
  {
    std::shared_ptr<TraceWriter> w = OpenWriter(path);
    std::vector<std::thread> threads;
    for (int t = 0; t < kThreads; ++t) {
      threads.emplace_back([&w, t] {
        for (int i = 0; i < kEach; ++i) {
          EXPECT_TRUE(w->AppendLookup(kNs, {}, AxisKey(t),
                                      Result(false, 0, 0)).ok());
        }
      });
    }
    for (auto& t : threads) t.join();
  }
  auto records = ReadTrace(path);
  ASSERT_TRUE(records.ok()) << records.status();
  ASSERT_EQ(records->size(), size_t{kThreads * kEach});
  for (size_t i = 0; i < records->size(); ++i) {
    EXPECT_EQ((*records)[i].sequence, i + 1);
  }
  std::remove(path.c_str());
}

NamespaceConfig SmallConfig() {
  NamespaceConfig c;
  c.key_space_fingerprint = kFp;
  c.key_dim = kDim;
  c.value_shape = {2, 3};
  c.tau_levels = {0.9f};
  c.capacity = 100;
  c.default_t_hit = 0.9f;
  c.pending_ttl = absl::Seconds(60);
  return c;
}

StagedEntry Entry(int64_t step, int axis) {
  return StagedEntry{step, AxisKey(axis, 3.0f), std::vector<float>(6, 1.0f)};
}

class TracingCacheTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = TempPath("decorator");
    CacheOptions options;
    options.db_path = ":memory:";
    options.clock = &clock_;
    auto inner = OpenLocalCache(options);
    ASSERT_TRUE(inner.ok()) << inner.status();
    cache_ = NewTracingCache(*std::move(inner), OpenWriter(path_));
    ASSERT_TRUE(cache_->CreateNamespace(kNs, SmallConfig()).ok());
  }
  void TearDown() override { std::remove(path_.c_str()); }
  std::vector<TraceRecord> Records() {
    cache_.reset();  // closes the writer
    auto records = ReadTrace(path_);
    EXPECT_TRUE(records.ok()) << records.status();
    return records.ok() ? *records : std::vector<TraceRecord>{};
  }

  ManualClock clock_;
  std::string path_;
  std::unique_ptr<LocalCache> cache_;
};

TEST_F(TracingCacheTest, RecordsLookupsAndOnlyCommittedKeys) {
  ASSERT_FALSE(cache_->Lookup(kNs, kFp, AxisKey(0), {})->hit);
  // Staged out of step order, one step restaged: commits in step order.
  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "ep-1", {Entry(1, 1), Entry(0, 5)}).ok());
  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "ep-1", {Entry(0, 0)}).ok());
  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "ep-2", {Entry(0, 2)}).ok());
  ASSERT_TRUE(CommitAs(*cache_, kNs, "ep-1", "r1").ok());
  ASSERT_TRUE(CommitAs(*cache_, kNs, "ep-1", "r1")->replayed);
  ASSERT_TRUE(AbortAs(*cache_, kNs, "ep-2", "").ok());
  std::vector<float> keys = AxisKey(1, 0.5f);
  const std::vector<float> miss = AxisKey(2);
  keys.insert(keys.end(), miss.begin(), miss.end());
  LookupOptions prefill;
  prefill.prefill = true;
  ASSERT_EQ(cache_->LookupBatch(kNs, kFp, keys, prefill)->size(), 2u);
  ASSERT_TRUE(cache_->LookupBatch(kNs, kFp, keys, {}).ok());
  // Refused calls leave no record.
  EXPECT_FALSE(cache_->Lookup(kNs, "other-fp", AxisKey(0), {}).ok());
  EXPECT_FALSE(CommitAs(*cache_, kNs, "ep-2", "").ok());

  const std::vector<TraceRecord> r = Records();
  ASSERT_EQ(r.size(), 7u);
  EXPECT_EQ(r[0].kind, TraceRecordKind::kLookup);
  EXPECT_FALSE(r[0].hit);
  EXPECT_EQ(r[1].kind, TraceRecordKind::kCommit);
  EXPECT_EQ(r[1].episode_id, "ep-1");
  EXPECT_EQ(r[1].keys, (std::vector<std::vector<float>>{AxisKey(0, 3.0f),
                                                        AxisKey(1, 3.0f)}));
  EXPECT_EQ(r[2].kind, TraceRecordKind::kAbort);
  EXPECT_EQ(r[2].episode_id, "ep-2");
  EXPECT_TRUE(r[3].prefill && r[4].prefill);
  EXPECT_FALSE(r[3].hit);
  EXPECT_TRUE(r[5].hit);
  EXPECT_NEAR(r[5].similarity, 1.0f, 1e-5);
  EXPECT_EQ(r[5].key, AxisKey(1, 0.5f));  // as given
  EXPECT_FALSE(r[6].hit);
  EXPECT_EQ(r[6].key, miss);
  for (size_t i = 0; i < r.size(); ++i) EXPECT_EQ(r[i].sequence, i + 1);
}

TEST_F(TracingCacheTest, ExpiredEpisodeLeavesNoCommit) {
  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "ep-old", {Entry(0, 3)}).ok());
  clock_.Advance(absl::Seconds(61));
  ASSERT_EQ(*cache_->ExpirePending(), 1);
  EXPECT_FALSE(CommitAs(*cache_, kNs, "ep-old", "").ok());
  ASSERT_TRUE(StageAs(*cache_, kNs, kFp, "ep-new", {Entry(0, 4)}).ok());
  ASSERT_TRUE(CommitAs(*cache_, kNs, "ep-new", "").ok());
  ASSERT_TRUE(cache_->Checkpoint().ok());
  const std::vector<TraceRecord> r = Records();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].episode_id, "ep-new");
  EXPECT_EQ(r[0].keys, (std::vector<std::vector<float>>{AxisKey(4, 3.0f)}));
}

TEST(LoadTraceTest, KeepsOneNamespaceWithoutPrefill) {
  const std::string path = TempPath("load");
  {
    std::unique_ptr<TraceWriter> w = OpenWriter(path);
    LookupOptions prefill;
    prefill.prefill = true;
    ASSERT_TRUE(w->AppendLookup(kNs, prefill, AxisKey(0), {}).ok());
    ASSERT_TRUE(w->AppendCommit(kNs, "e", {AxisKey(0), AxisKey(1)}).ok());
    ASSERT_TRUE(w->AppendLookup("other", {}, AxisKey(2), {}).ok());
    ASSERT_TRUE(w->AppendAbort(kNs, "f").ok());
    ASSERT_TRUE(w->AppendLookup(kNs, {}, AxisKey(1), {}).ok());
    ASSERT_TRUE(w->AppendLookup("odd", {}, {1.0f, 2.0f}, {}).ok());
  }
  auto events = eval::LoadTrace(path, kNs);
  ASSERT_TRUE(events.ok()) << events.status();
  ASSERT_EQ(events->size(), 2u);
  EXPECT_EQ((*events)[0].kind, eval::TraceEvent::kCommit);
  EXPECT_EQ((*events)[0].keys.size(), 2u);
  EXPECT_EQ((*events)[1].kind, eval::TraceEvent::kLookup);
  EXPECT_EQ((*events)[1].keys[0], AxisKey(1));
  EXPECT_TRUE(eval::LoadTrace(path, "missing")->empty());
  std::remove(path.c_str());
}

}  // namespace
}  // namespace actioncache::cache
