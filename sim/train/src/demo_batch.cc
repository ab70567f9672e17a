// Demonstrations as tensors, and the instructions' vocabulary.
#include "demo_batch.h"

#include <torch/script.h>
#include <torch/torch.h>

#include <algorithm>
#include <cstring>
#include <set>

#include "absl/strings/str_split.h"
#include "actioncache/sim/so101.h"
#include "actioncache/train/flow_policy.h"

namespace actioncache::train {
namespace {

constexpr int kJoints = sim::kNumJoints;

// Bag of instruction words, as the model's words() computes it.
std::vector<float> Words(const std::string& instruction,
                         const std::vector<std::string>& vocab) {
  std::vector<float> v(vocab.size(), 0.0f);
  for (absl::string_view w : absl::StrSplit(instruction, ' ')) {
    auto it = std::find(vocab.begin(), vocab.end(), w);
    if (it != vocab.end()) v[it - vocab.begin()] = 1.0f;
  }
  return v;
}

}  // namespace

std::vector<c10::IValue> FeatureInputs(
    const std::vector<sim::DemoSample>& demos, const std::vector<size_t>& idx,
    const std::vector<std::string>& vocab, int image_size) {
  const int64_t b = static_cast<int64_t>(idx.size()), s = image_size;
  at::Tensor overhead = torch::empty({b, s, s, 3}, torch::kByte);
  at::Tensor wrist = torch::empty({b, s, s, 3}, torch::kByte);
  at::Tensor state = torch::empty({b, kJoints});
  at::Tensor words = torch::empty({b, static_cast<int64_t>(vocab.size())});
  for (int64_t i = 0; i < b; ++i) {
    const sim::SimObservation& o = demos[idx[i]].observation;
    std::memcpy(overhead[i].data_ptr(), o.overhead.rgb.data(), s * s * 3);
    std::memcpy(wrist[i].data_ptr(), o.wrist.rgb.data(), s * s * 3);
    std::memcpy(state[i].data_ptr(), o.state.data(), kJoints * sizeof(float));
    const std::vector<float> w = Words(o.instruction, vocab);
    std::memcpy(words[i].data_ptr(), w.data(), w.size() * sizeof(float));
  }
  return {overhead, wrist, state, words};
}

at::Tensor Chunks(const std::vector<sim::DemoSample>& demos,
                  const std::vector<size_t>& idx, int horizon) {
  const int64_t b = static_cast<int64_t>(idx.size());
  at::Tensor chunks = torch::empty({b, horizon, kJoints});
  for (int64_t i = 0; i < b; ++i) {
    const std::vector<float>& chunk = demos[idx[i]].chunk;
    std::memcpy(chunks[i].data_ptr(), chunk.data(), chunk.size() * sizeof(float));
  }
  return chunks;
}

std::vector<std::string> InstructionVocabulary(
    const std::vector<sim::DemoSample>& demos) {
  std::set<std::string> words;
  for (const sim::DemoSample& d : demos) {
    for (absl::string_view w : absl::StrSplit(d.observation.instruction, ' ')) {
      if (!w.empty()) words.insert(std::string(w));
    }
  }
  return {words.begin(), words.end()};
}

}  // namespace actioncache::train
