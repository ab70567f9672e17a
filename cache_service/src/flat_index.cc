#include "actioncache/cache/flat_index.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "half_scan.h"
#include "int8_scan.h"
#include "scan_kernels.h"

namespace actioncache::cache {
namespace {

// The requested pre-scan, or the next one down that the CPU has. Int8 is
// the default: it reads a quarter of fp32's bytes and is faster than fp16
// at every C measured (docs/PERFORMANCE.md, "Cache lookup").
FlatIndex::PreScan Resolve(FlatIndex::PreScan want) {
  using P = FlatIndex::PreScan;
  if ((want == P::kAuto || want == P::kInt8) && Int8ScanSupported()) {
    return P::kInt8;
  }
  if (want != P::kNone && HalfScanSupported()) return P::kHalf;
  return P::kNone;
}

}  // namespace

FlatIndex::FlatIndex(int dim, int64_t value_size, PreScan prescan)
    : dim_(dim),
      value_size_(value_size),
      prescan_(Resolve(prescan)),
      use_half_(prescan_ == PreScan::kHalf),
      half_stride_(HalfStride(dim)),
      int8_stride_(Int8Stride(dim)) {}

void FlatIndex::Reserve(size_t slots) {
  keys_.reserve(slots * dim_);
  if (use_half_) {
    keys_half_.reserve(slots * half_stride_);
    half_error_.reserve(slots);
  }
  if (prescan_ == PreScan::kInt8) {
    keys_int8_.reserve(slots * int8_stride_);
    int8_scale_.reserve(slots);
    int8_error_.reserve(slots);
    int8_norm_.reserve(slots);
  }
  values_.reserve(slots * value_size_);
  ids_.reserve(slots);
  slot_of_.reserve(slots);
}

void FlatIndex::Add(EntryId id, const float* key, const float* value) {
  slot_of_[id] = ids_.size();
  ids_.push_back(id);
  keys_.insert(keys_.end(), key, key + dim_);
  values_.insert(values_.end(), value, value + value_size_);
  if (use_half_) {
    const size_t base = keys_half_.size();
    keys_half_.resize(base + half_stride_, 0);
    half_error_.push_back(ToHalf(key, dim_, &keys_half_[base]));
  }
  if (prescan_ == PreScan::kInt8) AddInt8(key);
}

bool FlatIndex::Remove(EntryId id) {
  auto it = slot_of_.find(id);
  if (it == slot_of_.end()) return false;
  const size_t hole = it->second;
  const size_t last = ids_.size() - 1;
  slot_of_.erase(it);
  if (hole != last) {
    std::memcpy(&keys_[hole * dim_], &keys_[last * dim_],
                sizeof(float) * dim_);
    std::memcpy(&values_[hole * value_size_], &values_[last * value_size_],
                sizeof(float) * value_size_);
    ids_[hole] = ids_[last];
    slot_of_[ids_[hole]] = hole;
    if (use_half_) {
      std::memcpy(&keys_half_[hole * half_stride_],
                  &keys_half_[last * half_stride_],
                  sizeof(uint16_t) * half_stride_);
      half_error_[hole] = half_error_[last];
    }
    if (prescan_ == PreScan::kInt8) MoveInt8(last, hole);
  }
  ids_.pop_back();
  if (use_half_) {
    keys_half_.resize(last * half_stride_);
    half_error_.pop_back();
  }
  if (prescan_ == PreScan::kInt8) PopInt8();
  keys_.resize(last * dim_);
  values_.resize(last * value_size_);
  return true;
}

std::optional<FlatIndex::Match> FlatIndex::TopOne(const float* query) const {
  if (ids_.empty()) return std::nullopt;
  switch (prescan_) {
    case PreScan::kInt8: {
      std::vector<std::optional<Match>> out(1);
      TopOneInt8(query, 1, out);
      return out[0];
    }
    case PreScan::kHalf: return TopOneHalf(query);
    default: return TopOneExact(query);
  }
}

std::optional<FlatIndex::Match> FlatIndex::TopOneExact(
    const float* query) const {
  const ScanBest best = ScanTopOne(keys_.data(), ids_.size(), dim_, query);
  return Match{ids_[best.row], best.score, best.row};
}

std::optional<FlatIndex::Match> FlatIndex::TopOneHalf(
    const float* query) const {
  std::vector<float> padded(half_stride_, 0.0f);
  std::copy(query, query + dim_, padded.begin());
  std::vector<float> approx(ids_.size());
  ScoreHalf(keys_half_.data(), ids_.size(), half_stride_, padded.data(),
            approx.data());
  return RescoreCandidates(approx.data(), query);
}

FlatIndex::Match FlatIndex::RescoreCandidates(const float* approx,
                                              const float* query) const {
  const size_t n = ids_.size();
  // gamma bounds the fp32 rounding of each approximate dot product.
  const float gamma = static_cast<float>(dim_) * 0x1.0p-23f;
  float lower = -3.0f;
  for (size_t r = 0; r < n; ++r) {
    lower = std::max(lower, approx[r] - half_error_[r]);
  }
  lower -= gamma;
  Match best;
  best.similarity = -3.0f;
  for (size_t r = 0; r < n; ++r) {
    if (approx[r] + half_error_[r] + gamma < lower) continue;
    const float s = ScanDot(&keys_[r * dim_], query, dim_);
    if (s > best.similarity) best = Match{ids_[r], s, r};
  }
  return best;
}

std::vector<std::optional<FlatIndex::Match>> FlatIndex::TopOneBatch(
    const float* queries, size_t n) const {
  std::vector<std::optional<Match>> out(n);
  if (ids_.empty() || n == 0) return out;
  if (prescan_ == PreScan::kInt8) {
    TopOneInt8(queries, n, out);
  } else if (use_half_) {
    TopOneBatchHalf(queries, n, out);
  } else {
    TopOneBatchExact(queries, n, out);
  }
  return out;
}

void FlatIndex::TopOneBatchExact(const float* queries, size_t n,
                                 std::vector<std::optional<Match>>& out) const {
  std::vector<ScanBest> best(n);
  ScanTopOneBatch(keys_.data(), ids_.size(), dim_, queries, n, best.data());
  for (size_t i = 0; i < n; ++i) {
    out[i] = Match{ids_[best[i].row], best[i].score, best[i].row};
  }
}

void FlatIndex::TopOneBatchHalf(const float* queries, size_t n,
                                std::vector<std::optional<Match>>& out) const {
  const size_t rows = ids_.size();
  std::vector<float> padded(n * half_stride_, 0.0f);
  for (size_t i = 0; i < n; ++i) {
    std::copy(queries + i * dim_, queries + (i + 1) * dim_,
              padded.begin() + i * half_stride_);
  }
  std::vector<float> approx(n * rows);
  ScoreHalfBatch(keys_half_.data(), rows, half_stride_, padded.data(), n,
                 approx.data());
  for (size_t i = 0; i < n; ++i) {
    out[i] = RescoreCandidates(&approx[i * rows], queries + i * dim_);
  }
}

const float* FlatIndex::KeyOf(EntryId id) const {
  return &keys_[slot_of_.at(id) * dim_];
}

const float* FlatIndex::ValueAt(size_t slot) const {
  return &values_[slot * value_size_];
}

size_t FlatIndex::BytesPerEntry() const {
  // The id, its slot-map entry (with the map's slack) and the fp32 rows.
  size_t bytes = 2 * sizeof(EntryId) + 2 * sizeof(size_t) +
                 sizeof(float) * (dim_ + value_size_);
  if (prescan_ == PreScan::kHalf) {
    bytes += sizeof(uint16_t) * half_stride_ + sizeof(float);
  } else if (prescan_ == PreScan::kInt8) {
    bytes += int8_stride_ + 3 * sizeof(float);
  }
  return bytes;
}

bool NormalizeL2(float* v, size_t n) {
  double sq = 0;
  for (size_t i = 0; i < n; ++i) sq += static_cast<double>(v[i]) * v[i];
  const double norm = std::sqrt(sq);
  if (!(norm > 0) || !std::isfinite(norm)) return false;
  // Divide in double: 1 / norm overflows float for subnormal vectors.
  for (size_t i = 0; i < n; ++i) v[i] = static_cast<float>(v[i] / norm);
  return true;
}

}  // namespace actioncache::cache
