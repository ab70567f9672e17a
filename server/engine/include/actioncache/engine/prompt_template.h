// The text a token model's tokenizer gets for one observation. By default
// the instruction itself; a model may declare a template, as pi0.5 writes
// the arm's state into its prompt:
//
//   prompt_template     "Task: {instruction}, State: {state};\nAction: "
//   prompt_state_input  "observation.state"   (a float32 input [n])
//   prompt_state_bins   256
//   prompt_state_scale, prompt_state_offset   (n floats each, optional)
//
// {state} becomes the input's n values, each normalized to
// offset + scale * x, clipped to [-1, 1] and put in one of `bins` equal
// bins over [-1, 1] (numpy.digitize on linspace(-1, 1, bins + 1)[:-1],
// minus 1, as LeRobot's pi0.5 processor does), joined by spaces.
#ifndef ACTIONCACHE_ENGINE_PROMPT_TEMPLATE_H_
#define ACTIONCACHE_ENGINE_PROMPT_TEMPLATE_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "actioncache/engine/model.h"

namespace actioncache::engine {

struct PromptTemplate {
  std::string text = "{instruction}";
  std::string state_input;  // empty: the template has no {state}
  int state_bins = 256;
  std::vector<float> state_scale, state_offset;  // empty: identity
};

// INVALID_ARGUMENT unless the text names {instruction} once, and {state}
// (at most once) comes with a float32 1-D input of `info`, bins >= 2, and
// scale/offset of that input's size (or empty).
absl::Status ValidatePromptTemplate(const PromptTemplate& t,
                                    const ModelInfo& info);

// The template filled in for `obs` (validated against the same spec).
std::string FormatPrompt(const PromptTemplate& t, const Observation& obs);

}  // namespace actioncache::engine

#endif  // ACTIONCACHE_ENGINE_PROMPT_TEMPLATE_H_
