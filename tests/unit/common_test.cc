// Tests of ac_common: SplitMix64, input validation, ManualClock and the
// status macros.
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/match.h"
#include "absl/time/time.h"
#include "actioncache/common/clock.h"
#include "actioncache/common/splitmix64.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/common/validation.h"
#include "gtest/gtest.h"

namespace actioncache {
namespace {

// ------------------------------------------------------------ SplitMix64

TEST(SplitMix64Test, GoldenValuesSeedZero) {
  // Reference outputs of SplitMix64 (Steele, Lea, Flood; Vigna's
  // splitmix64.c) for seed 0.
  SplitMix64 rng(0);
  EXPECT_EQ(rng.Next(), 0xE220A8397B1DCDAFULL);
  EXPECT_EQ(rng.Next(), 0x6E789E6AA1B965F4ULL);
  EXPECT_EQ(rng.Next(), 0x06C45D188009454FULL);
}

TEST(SplitMix64Test, StateAdvancesByGoldenGamma) {
  SplitMix64 rng(0);
  EXPECT_EQ(rng.state(), 0u);
  rng.Next();
  EXPECT_EQ(rng.state(), 0x9E3779B97F4A7C15ULL);
  rng.Next();
  EXPECT_EQ(rng.state(), 0x9E3779B97F4A7C15ULL * 2);
  SplitMix64 other(12345);
  EXPECT_EQ(other.state(), 12345u);
}

TEST(SplitMix64Test, SameSeedSameStreamDifferentSeedDifferentStream) {
  SplitMix64 a(42), b(42), c(43);
  bool any_diff = false;
  for (int i = 0; i < 100; ++i) {
    const uint64_t x = a.Next();
    EXPECT_EQ(x, b.Next());
    if (x != c.Next()) any_diff = true;
  }
  EXPECT_TRUE(any_diff);
}

TEST(SplitMix64Test, SeedingAtStateContinuesStream) {
  // The generator is its state: a copy seeded with state() continues the
  // same stream.
  SplitMix64 a(7);
  for (int i = 0; i < 5; ++i) a.Next();
  SplitMix64 b(a.state());
  for (int i = 0; i < 10; ++i) EXPECT_EQ(a.Next(), b.Next());
}

TEST(SplitMix64Test, UniformOfOneIsZero) {
  SplitMix64 rng(99);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(rng.Uniform(1), 0u);
}

TEST(SplitMix64Test, UniformStaysInRange) {
  SplitMix64 rng(1);
  const uint64_t bounds[] = {1,
                             2,
                             3,
                             7,
                             10,
                             1000,
                             (1ull << 32) + 1,
                             (1ull << 63) + 1,
                             std::numeric_limits<uint64_t>::max() - 1,
                             std::numeric_limits<uint64_t>::max()};
  for (uint64_t bound : bounds) {
    for (int i = 0; i < 2000; ++i) {
      EXPECT_LT(rng.Uniform(bound), bound) << bound;
    }
  }
}

TEST(SplitMix64Test, UniformHitsEveryValueRoughlyEvenly) {
  SplitMix64 rng(2024);
  constexpr int kDraws = 100000;
  for (uint64_t bound : {2ull, 3ull, 10ull}) {
    std::vector<int> count(bound, 0);
    for (int i = 0; i < kDraws; ++i) ++count[rng.Uniform(bound)];
    const double expected = static_cast<double>(kDraws) / bound;
    for (uint64_t v = 0; v < bound; ++v) {
      // >10 standard deviations of slack: only a broken mapping fails.
      EXPECT_NEAR(count[v], expected, 0.05 * expected)
          << "bound " << bound << " value " << v;
    }
  }
}

TEST(SplitMix64Test, UniformPowerOfTwoIsHighBits) {
  // For bound = 2^k there is no rejection and the multiply-shift takes the
  // top k bits of Next(): specified to the bit.
  SplitMix64 rng(0);
  EXPECT_EQ(rng.Uniform(1ull << 32), 0xE220A839ULL);
  EXPECT_EQ(rng.Uniform(1ull << 16), 0x6E78ULL);
  EXPECT_EQ(rng.Uniform(2), 0u);  // top bit of 0x06C4...
  SplitMix64 ref(5), got(5);
  for (int i = 0; i < 50; ++i) EXPECT_EQ(got.Uniform(8), ref.Next() >> 61);
}

TEST(SplitMix64Test, UniformMatchesLemireMultiplyShift) {
  // Non-power-of-two bound with the documented mapping: high 64 bits of
  // Next() * bound, rejecting low halves below (2^64 - bound) % bound.
  for (uint64_t bound : {3ull, 10ull, 1000003ull, (1ull << 63) + 12345}) {
    SplitMix64 ref(77), got(77);
    const uint64_t threshold = (0 - bound) % bound;
    for (int i = 0; i < 200; ++i) {
      uint64_t want;
      for (;;) {
        const unsigned __int128 m =
            static_cast<unsigned __int128>(ref.Next()) * bound;
        if (static_cast<uint64_t>(m) >= threshold) {
          want = static_cast<uint64_t>(m >> 64);
          break;
        }
      }
      ASSERT_EQ(got.Uniform(bound), want) << bound;
    }
    EXPECT_EQ(got.state(), ref.state());
  }
}

// ------------------------------------------------------------ Validation

void ExpectInvalid(const absl::Status& s, absl::string_view field) {
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
  EXPECT_TRUE(absl::StrContains(s.message(), field)) << s;
}

TEST(ValidateNameTest, AcceptsAllowedNames) {
  for (const char* name : {"a", "Z", "0", "ns", "robot-arm_1.v2", "...",
                           "-_-", "ABCxyz0189"}) {
    EXPECT_TRUE(ValidateName("namespace", name).ok()) << name;
  }
  EXPECT_TRUE(ValidateName("namespace", std::string(64, 'x')).ok());
  EXPECT_TRUE(ValidateName("namespace", std::string(63, 'a') + "9").ok());
}

TEST(ValidateNameTest, RejectsEmptyAndTooLong) {
  ExpectInvalid(ValidateName("namespace", ""), "namespace");
  ExpectInvalid(ValidateName("namespace", std::string(65, 'x')), "namespace");
  ExpectInvalid(ValidateName("name", std::string(1000, 'a')), "name");
}

TEST(ValidateNameTest, RejectsBadCharacters) {
  for (const char* name :
       {"a b", " a", "a ", "a/b", "a:b", "a\\b", "a@b", "a+b", "a*", "ns#1",
        "tab\there", "new\nline", "caf\xc3\xa9", "\x7f", "a,b", "(x)"}) {
    ExpectInvalid(ValidateName("ns_field", name), "ns_field");
  }
  // An embedded NUL is not a name character either.
  ExpectInvalid(ValidateName("ns_field", absl::string_view("a\0b", 3)),
                "ns_field");
  // Length 64 but with one bad character.
  std::string s(64, 'a');
  s[40] = ' ';
  ExpectInvalid(ValidateName("ns_field", s), "ns_field");
}

TEST(ValidateIdTest, AcceptsPrintableAscii) {
  for (const char* id : {"x", "episode-1", "robot/7:arm#2", "~!@#$%^&*()",
                         "{json}", "a\"b'c", "\x21", "\x7e"}) {
    EXPECT_TRUE(ValidateId("episode_id", id).ok()) << id;
  }
  EXPECT_TRUE(ValidateId("episode_id", std::string(128, 'z')).ok());
  // Every printable non-space ASCII character.
  std::string all;
  for (char c = 0x21; c <= 0x7e; ++c) all.push_back(c);
  ASSERT_LE(all.size(), 128u);
  EXPECT_TRUE(ValidateId("episode_id", all).ok());
}

TEST(ValidateIdTest, RejectsEmptyTooLongAndBadCharacters) {
  ExpectInvalid(ValidateId("episode_id", ""), "episode_id");
  ExpectInvalid(ValidateId("episode_id", std::string(129, 'z')), "episode_id");
  for (const char* id : {"a b", " ", "a\tb", "line\n", "\x7f", "\x01",
                         "caf\xc3\xa9", "\x80", "\xff"}) {
    ExpectInvalid(ValidateId("episode_id", id), "episode_id");
  }
  ExpectInvalid(ValidateId("robot_id", absl::string_view("a\0b", 3)),
                "robot_id");
}

TEST(ValidateOptionalIdTest, AcceptsEmptyAndValidIds) {
  EXPECT_TRUE(ValidateOptionalId("request_id", "").ok());
  EXPECT_TRUE(ValidateOptionalId("request_id", "req-1").ok());
  EXPECT_TRUE(ValidateOptionalId("request_id", std::string(128, 'q')).ok());
}

TEST(ValidateOptionalIdTest, RejectsTooLongAndBadCharacters) {
  ExpectInvalid(ValidateOptionalId("request_id", std::string(129, 'q')),
                "request_id");
  ExpectInvalid(ValidateOptionalId("request_id", "has space"), "request_id");
  ExpectInvalid(ValidateOptionalId("request_id", " "), "request_id");
  ExpectInvalid(ValidateOptionalId("request_id", "\x80"), "request_id");
  ExpectInvalid(ValidateOptionalId("request_id", "\x7f"), "request_id");
}

TEST(ValidateFiniteTest, AcceptsFiniteValues) {
  const float ok[] = {0.0f,
                      -0.0f,
                      1.0f,
                      -3.5f,
                      std::numeric_limits<float>::max(),
                      std::numeric_limits<float>::lowest(),
                      std::numeric_limits<float>::min(),
                      std::numeric_limits<float>::denorm_min()};
  EXPECT_TRUE(ValidateFinite("key", ok, sizeof(ok) / sizeof(ok[0])).ok());
  EXPECT_TRUE(ValidateFinite("key", nullptr, 0).ok());
}

TEST(ValidateFiniteTest, RejectsNanAndInfAtAnyPosition) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float snan = std::numeric_limits<float>::signaling_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (float bad : {nan, snan, inf, -inf}) {
    for (size_t pos = 0; pos < 5; ++pos) {
      std::vector<float> v(5, 1.0f);
      v[pos] = bad;
      const absl::Status s = ValidateFinite("value", v.data(), v.size());
      ExpectInvalid(s, "value");
      // The message names the offending index.
      EXPECT_TRUE(
          absl::StrContains(s.message(), "[" + std::to_string(pos) + "]"))
          << s;
    }
  }
}

TEST(ValidateFiniteTest, OnlyLooksAtTheFirstNValues) {
  const float v[] = {1.0f, 2.0f, std::numeric_limits<float>::infinity()};
  EXPECT_TRUE(ValidateFinite("key", v, 2).ok());
  EXPECT_FALSE(ValidateFinite("key", v, 3).ok());
}

// ----------------------------------------------------------------- Clock

TEST(ManualClockTest, StartsAtUnixEpochByDefault) {
  ManualClock clock;
  EXPECT_EQ(clock.Now(), absl::UnixEpoch());
}

TEST(ManualClockTest, StartsAtGivenTimeAndOnlyMovesWhenAdvanced) {
  const absl::Time start = absl::FromUnixSeconds(1700000000);
  ManualClock clock(start);
  EXPECT_EQ(clock.Now(), start);
  EXPECT_EQ(clock.Now(), start);
  clock.Advance(absl::Seconds(5));
  EXPECT_EQ(clock.Now(), start + absl::Seconds(5));
  clock.Advance(absl::Milliseconds(250));
  EXPECT_EQ(clock.Now(), start + absl::Milliseconds(5250));
  clock.Advance(absl::ZeroDuration());
  EXPECT_EQ(clock.Now(), start + absl::Milliseconds(5250));
  clock.Advance(absl::Hours(24));
  EXPECT_EQ(clock.Now() - start, absl::Hours(24) + absl::Milliseconds(5250));
}

TEST(ManualClockTest, UsableThroughClockInterface) {
  auto manual = std::make_unique<ManualClock>(absl::FromUnixSeconds(10));
  ManualClock* raw = manual.get();
  std::unique_ptr<Clock> clock = std::move(manual);
  EXPECT_EQ(clock->Now(), absl::FromUnixSeconds(10));
  raw->Advance(absl::Minutes(1));
  EXPECT_EQ(clock->Now(), absl::FromUnixSeconds(70));
}

TEST(RealClockTest, IsCloseToAbslNow) {
  RealClock clock;
  const absl::Time before = absl::Now();
  const absl::Time t = clock.Now();
  const absl::Time after = absl::Now();
  EXPECT_LE(before, t);
  EXPECT_LE(t, after);
}

// ---------------------------------------------------------- Status macros

int g_calls = 0;

absl::Status CountedStatus(absl::Status s) {
  ++g_calls;
  return s;
}

absl::StatusOr<int> CountedValue(absl::StatusOr<int> v) {
  ++g_calls;
  return v;
}

absl::Status TwoSteps(absl::Status first, absl::Status second, int* reached) {
  *reached = 0;
  RETURN_IF_ERROR(CountedStatus(first));
  *reached = 1;
  RETURN_IF_ERROR(CountedStatus(second));
  *reached = 2;
  return absl::OkStatus();
}

TEST(StatusMacrosTest, ReturnIfErrorPropagatesFirstError) {
  int reached = -1;
  g_calls = 0;
  EXPECT_TRUE(TwoSteps(absl::OkStatus(), absl::OkStatus(), &reached).ok());
  EXPECT_EQ(reached, 2);
  EXPECT_EQ(g_calls, 2);

  g_calls = 0;
  absl::Status s =
      TwoSteps(absl::NotFoundError("first"), absl::OkStatus(), &reached);
  EXPECT_EQ(s.code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(s.message(), "first");
  EXPECT_EQ(reached, 0);
  EXPECT_EQ(g_calls, 1);  // evaluated once, second step not run

  g_calls = 0;
  s = TwoSteps(absl::OkStatus(), absl::InternalError("second"), &reached);
  EXPECT_EQ(s.code(), absl::StatusCode::kInternal);
  EXPECT_EQ(s.message(), "second");
  EXPECT_EQ(reached, 1);
  EXPECT_EQ(g_calls, 2);
}

absl::StatusOr<std::string> ReturnIfErrorInStatusOr(absl::Status s) {
  RETURN_IF_ERROR(s);
  return std::string("ok");
}

TEST(StatusMacrosTest, ReturnIfErrorWorksInStatusOrFunction) {
  auto ok = ReturnIfErrorInStatusOr(absl::OkStatus());
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(*ok, "ok");
  auto bad = ReturnIfErrorInStatusOr(absl::UnavailableError("down"));
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(bad.status().message(), "down");
}

absl::Status DanglingElse(bool check, absl::Status s, int* branch) {
  if (check)
    RETURN_IF_ERROR(s);
  else
    *branch = 2;
  if (*branch == 0) *branch = 1;
  return absl::OkStatus();
}

TEST(StatusMacrosTest, ReturnIfErrorIsASingleStatement) {
  int branch = 0;
  EXPECT_TRUE(DanglingElse(true, absl::OkStatus(), &branch).ok());
  EXPECT_EQ(branch, 1);
  branch = 0;
  EXPECT_FALSE(DanglingElse(true, absl::AbortedError("x"), &branch).ok());
  EXPECT_EQ(branch, 0);
  branch = 0;
  EXPECT_TRUE(DanglingElse(false, absl::AbortedError("x"), &branch).ok());
  EXPECT_EQ(branch, 2);
}

absl::StatusOr<int> SumOfTwo(absl::StatusOr<int> a, absl::StatusOr<int> b,
                             int* reached) {
  *reached = 0;
  ASSIGN_OR_RETURN(int x, CountedValue(std::move(a)));
  *reached = 1;
  ASSIGN_OR_RETURN(auto y, CountedValue(std::move(b)));
  *reached = 2;
  return x + y;
}

TEST(StatusMacrosTest, AssignOrReturnPropagatesValuesAndErrors) {
  int reached = -1;
  g_calls = 0;
  absl::StatusOr<int> r = SumOfTwo(3, 4, &reached);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(*r, 7);
  EXPECT_EQ(reached, 2);
  EXPECT_EQ(g_calls, 2);

  g_calls = 0;
  r = SumOfTwo(absl::InvalidArgumentError("bad a"), 4, &reached);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(r.status().message(), "bad a");
  EXPECT_EQ(reached, 0);
  EXPECT_EQ(g_calls, 1);

  g_calls = 0;
  r = SumOfTwo(3, absl::OutOfRangeError("bad b"), &reached);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kOutOfRange);
  EXPECT_EQ(r.status().message(), "bad b");
  EXPECT_EQ(reached, 1);
  EXPECT_EQ(g_calls, 2);
}

absl::Status AssignToExisting(absl::StatusOr<std::string> in,
                              std::string* out) {
  std::string local = "unchanged";
  ASSIGN_OR_RETURN(local, std::move(in));
  *out = local;
  return absl::OkStatus();
}

TEST(StatusMacrosTest, AssignOrReturnIntoExistingVariable) {
  std::string out = "none";
  EXPECT_TRUE(AssignToExisting(std::string("hello"), &out).ok());
  EXPECT_EQ(out, "hello");
  out = "none";
  absl::Status s = AssignToExisting(absl::DataLossError("gone"), &out);
  EXPECT_EQ(s.code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(out, "none");
}

absl::StatusOr<std::unique_ptr<int>> MakeBox(bool ok, int v) {
  if (!ok) return absl::ResourceExhaustedError("no box");
  return std::make_unique<int>(v);
}

absl::StatusOr<int> Unbox(bool ok) {
  ASSIGN_OR_RETURN(std::unique_ptr<int> box, MakeBox(ok, 41));
  return *box + 1;
}

TEST(StatusMacrosTest, AssignOrReturnMovesMoveOnlyValues) {
  auto r = Unbox(true);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(*r, 42);
  auto bad = Unbox(false);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kResourceExhausted);
}

}  // namespace
}  // namespace actioncache
