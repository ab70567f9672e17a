// Prompt templates: the instruction and the arm's state as pi0.5 writes
// them into its prompt (bins as numpy.digitize on linspace(-1, 1, 257)
// gives them: the expected values were computed with numpy).
#include "actioncache/engine/prompt_template.h"

#include <gtest/gtest.h>

#include <cstring>

namespace actioncache::engine {
namespace {

ModelInfo Info() {
  ModelInfo info;
  info.observation_spec = {{"observation.state", DType::kFloat32, {8}},
                           {"camera", DType::kUInt8, {4, 4, 3}}};
  return info;
}

Observation Obs(std::vector<float> state, std::string instruction) {
  Observation o;
  HostTensor t{DType::kFloat32, {static_cast<int64_t>(state.size())}, {}};
  t.data.assign(reinterpret_cast<const char*>(state.data()), state.size() * 4);
  o.tensors["observation.state"] = std::move(t);
  o.instruction = std::move(instruction);
  return o;
}

PromptTemplate Pi05() {
  PromptTemplate t;
  t.text = "Task: {instruction}, State: {state};\nAction: ";
  t.state_input = "observation.state";
  return t;
}

TEST(PromptTemplateTest, TheDefaultIsTheInstruction) {
  PromptTemplate t;
  ASSERT_TRUE(ValidatePromptTemplate(t, Info()).ok());
  EXPECT_EQ(FormatPrompt(t, Obs({}, "open the drawer")), "open the drawer");
}

TEST(PromptTemplateTest, StateBinsAsNumpyDigitizes) {
  const PromptTemplate t = Pi05();
  ASSERT_TRUE(ValidatePromptTemplate(t, Info()).ok());
  const Observation o = Obs(
      {-1, -0.5f, 0, 0.999f, 1, 0.3f, -0.99999f, 0.0078125f}, "press {state}");
  // numpy: [0 64 128 255 255 166 0 129]; an instruction's own braces stay.
  EXPECT_EQ(FormatPrompt(t, o),
            "Task: press {state}, State: 0 64 128 255 255 166 0 129;\n"
            "Action: ");
}

TEST(PromptTemplateTest, StateIsNormalizedThenClipped) {
  PromptTemplate t = Pi05();
  t.state_scale.assign(8, 0.1f);
  t.state_offset.assign(8, -1.0f);
  ASSERT_TRUE(ValidatePromptTemplate(t, Info()).ok());
  // 0.1 * x - 1: 10 -> 0 (bin 128), 0 -> -1 (bin 0), 100 -> 9 (clipped: 255).
  EXPECT_EQ(FormatPrompt(t, Obs({10, 0, 100, 10, 10, 10, 10, 10}, "go")),
            "Task: go, State: 128 0 255 128 128 128 128 128;\nAction: ");
}

TEST(PromptTemplateTest, BadTemplatesAreRefused) {
  const ModelInfo info = Info();
  PromptTemplate t = Pi05();
  t.text = "State: {state}";  // no {instruction}
  EXPECT_FALSE(ValidatePromptTemplate(t, info).ok());
  t = Pi05();
  t.state_input = "camera";  // not a float32 [n] input
  EXPECT_FALSE(ValidatePromptTemplate(t, info).ok());
  t = Pi05();
  t.state_input = "";  // {state} without an input
  EXPECT_FALSE(ValidatePromptTemplate(t, info).ok());
  t = Pi05();
  t.state_scale = {1, 2};  // not 8 values
  t.state_offset = {0, 0};
  EXPECT_FALSE(ValidatePromptTemplate(t, info).ok());
  t = Pi05();
  t.state_bins = 1;
  EXPECT_FALSE(ValidatePromptTemplate(t, info).ok());
}

}  // namespace
}  // namespace actioncache::engine
