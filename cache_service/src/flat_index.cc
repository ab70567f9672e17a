#include "actioncache/cache/flat_index.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "scan_kernels.h"

namespace actioncache::cache {

FlatIndex::FlatIndex(int dim, int64_t value_size)
    : dim_(dim), value_size_(value_size) {}

void FlatIndex::Reserve(size_t slots) {
  keys_.reserve(slots * dim_);
  values_.reserve(slots * value_size_);
  ids_.reserve(slots);
  slot_of_.reserve(slots);
}

void FlatIndex::Add(EntryId id, const float* key, const float* value) {
  slot_of_[id] = ids_.size();
  ids_.push_back(id);
  keys_.insert(keys_.end(), key, key + dim_);
  values_.insert(values_.end(), value, value + value_size_);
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
  }
  ids_.pop_back();
  keys_.resize(last * dim_);
  values_.resize(last * value_size_);
  return true;
}

std::optional<FlatIndex::Match> FlatIndex::TopOne(const float* query) const {
  if (ids_.empty()) return std::nullopt;
  const ScanBest best = ScanTopOne(keys_.data(), ids_.size(), dim_, query);
  return Match{ids_[best.row], best.score, best.row};
}

std::vector<std::optional<FlatIndex::Match>> FlatIndex::TopOneBatch(
    const float* queries, size_t n) const {
  std::vector<std::optional<Match>> out(n);
  if (ids_.empty()) return out;
  std::vector<ScanBest> best(n);
  ScanTopOneBatch(keys_.data(), ids_.size(), dim_, queries, n, best.data());
  for (size_t i = 0; i < n; ++i) {
    out[i] = Match{ids_[best[i].row], best[i].score, best[i].row};
  }
  return out;
}

const float* FlatIndex::KeyOf(EntryId id) const {
  return &keys_[slot_of_.at(id) * dim_];
}

const float* FlatIndex::ValueAt(size_t slot) const {
  return &values_[slot * value_size_];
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
