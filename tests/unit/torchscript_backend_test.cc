// The TorchScript backend on two analytic models: one written in Python
// and saved with torch.jit.save, one built in C++. Both must load and
// serve unchanged; their outputs are checked against closed forms. And
// the C++ model's Python twin: both contract helpers write the same.
#include "actioncache/engine/torchscript_backend.h"

#include <dlfcn.h>
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <thread>

#include "absl/strings/numbers.h"
#include "absl/strings/str_split.h"
#include "actioncache/cache/local_cache.h"
#include "actioncache/engine/flow_sampler.h"
#include "actioncache/engine/policy_engine.h"

namespace actioncache::engine {
namespace {

HostTensor Floats(std::vector<float> v, std::vector<int64_t> shape) {
  HostTensor t{DType::kFloat32, std::move(shape), {}};
  t.data.assign(reinterpret_cast<const char*>(v.data()), v.size() * 4);
  return t;
}

Observation PythonObs(std::vector<float> state, uint8_t pixel,
                      std::string instruction) {
  Observation o;
  o.tensors["state"] = Floats(std::move(state), {4});
  o.tensors["camera"] = HostTensor{DType::kUInt8, {8, 8, 3},
                                   std::string(8 * 8 * 3, char(pixel))};
  o.instruction = std::move(instruction);
  return o;
}

std::unique_ptr<ModelBackend> Load(const std::string& path) {
  auto m = LoadTorchScriptModel({path, "cpu", 1});
  EXPECT_TRUE(m.ok()) << m.status();
  return m.ok() ? std::move(*m) : nullptr;
}

TEST(TorchScriptBackendTest, PythonModelMetadataAndSpec) {
  auto m = Load(AC_PYTHON_POLICY);
  ASSERT_TRUE(m);
  const ModelInfo& info = m->info();
  EXPECT_EQ(info.model_name, "python-test-policy");
  EXPECT_EQ(info.action_horizon, 4);
  EXPECT_EQ(info.action_dim, 2);
  EXPECT_EQ(info.num_steps, 10);
  EXPECT_EQ(info.time_convention, TimeConvention::kNoiseAt1);
  EXPECT_EQ(info.key_source_dim, 64);
  ASSERT_EQ(info.observation_spec.size(), 2u);
  EXPECT_EQ(info.observation_spec[1].name, "camera");
  EXPECT_TRUE(info.observation_spec[1].is_image());
}

TEST(TorchScriptBackendTest, PythonModelEncodesVelocityAndKeys) {
  auto m = Load(AC_PYTHON_POLICY);
  ASSERT_TRUE(m);
  // Rows with different instructions are encoded in separate groups and
  // must come back in request order.
  Observation a = PythonObs({1, 2, 3, 4}, 255, "press red");  // bias 10 + 9
  Observation b = PythonObs({0, 0, 0, 1}, 0, "go");           // bias 1 + 2
  Observation c = PythonObs({1, 1, 1, 1}, 51, "press red");   // bias 4 + 9
  const Observation* batch[] = {&a, &b, &c};
  auto enc = m->Encode(batch);
  ASSERT_TRUE(enc.ok()) << enc.status();
  EXPECT_EQ((*enc)->batch_size(), 3);
  const int rows[] = {2, 0};
  std::vector<float> x(2 * 8, 1.0f), v(x.size());
  const float tau[] = {0.5f, 0.25f};
  ASSERT_TRUE(m->Velocity(**enc, rows, x, tau, absl::MakeSpan(v)).ok());
  EXPECT_FLOAT_EQ(v[0], -1 + 13 + 0.5f);   // row 2
  EXPECT_FLOAT_EQ(v[8], -1 + 19 + 0.25f);  // row 0

  auto proj = KeyProjection::Create({64, 16, 0.25, 3});
  ASSERT_TRUE(proj.ok());
  auto keys = m->ProjectKeys(**enc, **proj);
  ASSERT_TRUE(keys.ok()) << keys.status();
  ASSERT_EQ(keys->size(), 3u * 16);
  std::vector<float> h(64, 1.0f), want(16);  // row a: state, then 255/255
  for (int i = 0; i < 4; ++i) h[i] = static_cast<float>(i + 1);
  (*proj)->Project(h.data(), want.data());
  for (int r = 0; r < 16; ++r) EXPECT_NEAR((*keys)[r], want[r], 1e-5);
}

// The sampler over the real backend: dx/dt = -x + b + t from x0 under
// the noise_at_1 grid, against the same Euler recurrence computed here.
TEST(TorchScriptBackendTest, SamplerOverBackendMatchesEulerRecurrence) {
  auto m = Load(AC_PYTHON_POLICY);
  ASSERT_TRUE(m);
  Observation a = PythonObs({0.5f, 0, 0, 0}, 0, "");  // bias 0.5
  const Observation* batch[] = {&a};
  auto enc = m->Encode(batch);
  ASSERT_TRUE(enc.ok());
  struct Fn : VelocityFn {
    ModelBackend* m;
    const EncodedBatch* e;
    absl::Status Velocity(absl::Span<const int> rows, absl::Span<const float> x,
                          absl::Span<const float> tau,
                          absl::Span<float> v) override {
      return m->Velocity(*e, rows, x, tau, v);
    }
  } fn;
  fn.m = m.get();
  fn.e = enc->get();
  std::vector<float> x0(8, 2.0f);
  auto r = SampleBatch(fn, TimeConvention::kNoiseAt1, 10, 8,
                       {SampleRequest{0, x0, {9}}});
  ASSERT_TRUE(r.ok()) << r.status();
  float x = 2.0f;
  float x9 = 0;
  for (int k = 0; k < 10; ++k) {
    const float t = 1.0f - k / 10.0f;
    x += -0.1f * (-x + 0.5f + t);
    if (k == 8) x9 = x;
  }
  EXPECT_NEAR((*r)[0].actions[3], x, 1e-5);
  EXPECT_NEAR((*r)[0].captured[0][3], x9, 1e-5);
}

TEST(TorchScriptBackendTest, CppBuiltModelServes) {
  auto m = Load(AC_CPP_POLICY);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->info().model_name, "cpp-test-policy");
  EXPECT_EQ(m->info().time_convention, TimeConvention::kNoiseAt0);
  EXPECT_EQ(m->info().key_source_dim, 3);
  Observation o;
  o.tensors["state"] = Floats({3, 0, 0}, {3});
  const Observation* batch[] = {&o};
  auto enc = m->Encode(batch);
  ASSERT_TRUE(enc.ok());
  const int rows[] = {0};
  std::vector<float> x = {1, 2, 3}, v(3);
  const float tau[] = {0.5f};
  ASSERT_TRUE(m->Velocity(**enc, rows, x, tau, absl::MakeSpan(v)).ok());
  EXPECT_FLOAT_EQ(v[0], 2 * (3 - 1) * 0.5f);
  EXPECT_FLOAT_EQ(v[2], 0.0f);
}

// The C++ test policy and its twin written in Python set one contract,
// each through its language's helper (model_contract.h,
// actioncache/contract.py): the backend reads the same metadata from
// both, and the same weights and answers.
TEST(TorchScriptBackendTest, BothContractHelpersWriteWhatTheBackendReads) {
  auto cpp = Load(AC_CPP_POLICY);
  auto twin = Load(AC_CONTRACT_TWIN);
  ASSERT_TRUE(cpp && twin);
  const ModelInfo& a = cpp->info();
  const ModelInfo& b = twin->info();
  EXPECT_EQ(a.model_name, b.model_name);
  EXPECT_EQ(a.action_horizon, b.action_horizon);
  EXPECT_EQ(a.action_dim, b.action_dim);
  EXPECT_EQ(a.num_steps, b.num_steps);
  EXPECT_EQ(a.time_convention, b.time_convention);
  EXPECT_EQ(a.key_source_dim, b.key_source_dim);
  EXPECT_EQ(a.weights_digest, b.weights_digest);
  ASSERT_EQ(a.observation_spec.size(), b.observation_spec.size());
  for (size_t i = 0; i < a.observation_spec.size(); ++i) {
    EXPECT_EQ(a.observation_spec[i].name, b.observation_spec[i].name);
    EXPECT_EQ(a.observation_spec[i].dtype, b.observation_spec[i].dtype);
    EXPECT_EQ(a.observation_spec[i].shape, b.observation_spec[i].shape);
  }
  Observation o;
  o.tensors["state"] = Floats({3, 1, 0}, {3});
  const Observation* batch[] = {&o};
  const int rows[] = {0};
  const std::vector<float> x = {1, 2, 3};
  const float tau[] = {0.25f};
  std::vector<float> va(3), vb(3);
  for (auto [model, v] : {std::pair{cpp.get(), &va}, std::pair{twin.get(), &vb}}) {
    auto enc = model->Encode(batch);
    ASSERT_TRUE(enc.ok()) << enc.status();
    ASSERT_TRUE(model->Velocity(**enc, rows, x, tau, absl::MakeSpan(*v)).ok());
  }
  EXPECT_EQ(va, vb);
}

// Where LibTorch runs on OpenBLAS, blas_threads sets OpenBLAS's pool, which
// LibTorch's own thread count does not reach.
TEST(TorchScriptBackendTest, BlasThreadsReachOpenBlas) {
  using GetThreads = int (*)();
  auto get = reinterpret_cast<GetThreads>(
      dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  if (get == nullptr) GTEST_SKIP() << "LibTorch does not run on OpenBLAS here";
  ModelFileOptions o{AC_CPP_POLICY, "cpu", 1};
  o.blas_threads = 1;
  ASSERT_TRUE(LoadTorchScriptModel(o).ok());
  EXPECT_EQ(get(), 1);
}

TEST(TorchScriptBackendTest, PrefetchHeadReturnsOnceTheLookupIsDone) {
  auto m = Load(AC_CPP_POLICY);
  ASSERT_TRUE(m);
  absl::Notification already;
  already.Notify();
  m->PrefetchHead(already);
  absl::Notification later;
  std::thread lookup([&] {
    absl::SleepFor(absl::Milliseconds(20));
    later.Notify();
  });
  m->PrefetchHead(later);  // returns only once notified
  EXPECT_TRUE(later.HasBeenNotified());
  lookup.join();
}

TEST(TorchScriptBackendTest, OneChangedWeightIsAnotherKeySpace) {
  auto model = Load(AC_CPP_POLICY);
  auto again = Load(AC_CPP_POLICY);
  auto retrained = Load(AC_CPP_POLICY_RETRAINED);  // scale 2.001, not 2
  ASSERT_TRUE(model && again && retrained);
  EXPECT_EQ(model->info().weights_digest.size(), 64u);
  EXPECT_EQ(model->info().weights_digest, again->info().weights_digest);
  EXPECT_NE(model->info().weights_digest, retrained->info().weights_digest);
  EXPECT_EQ(model->info().model_name, retrained->info().model_name);

  cache::CacheOptions co;
  co.db_path = ":memory:";
  auto cache = cache::OpenLocalCache(co);
  ASSERT_TRUE(cache.ok());
  EngineOptions o;
  o.key_dim = 2;
  o.density = 0.7;
  o.n_hit_levels = {1};
  auto first = PolicyEngine::Create(o, model.get(), cache->get());
  auto second = PolicyEngine::Create(o, retrained.get(), cache->get());
  ASSERT_TRUE(first.ok() && second.ok());
  EXPECT_NE((*first)->fingerprint(), (*second)->fingerprint());
  // The namespace the first model made refuses the retrained one's calls.
  PredictInput in;
  in.episode_id = "ep";
  in.observation.tensors["state"] = Floats({1, 2, 3}, {3});
  ASSERT_TRUE((*first)->PredictSync(in).ok());
  EXPECT_EQ((*second)->PredictSync(in).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

// token_policy.pt's velocity returns the ids encode() was given.
TEST(TorchScriptBackendTest, TheServerTokenizesAsSentencePieceDoes) {
  const std::string dir = AC_TEST_MODELS;
  std::ifstream expected(dir + "/token_policy_expected.tsv");
  if (!expected) GTEST_SKIP() << "built without SentencePiece";
  auto m = Load(dir + "/token_policy.pt");
  ASSERT_TRUE(m);
  EXPECT_EQ(m->info().prompt_length, 12);
  std::vector<Observation> obs;
  std::vector<std::vector<float>> want;
  for (std::string line; std::getline(expected, line);) {
    const size_t tab = line.find('\t');
    Observation o;
    o.tensors["state"] = Floats({1, 2, 3, 4}, {4});
    o.instruction = line.substr(0, tab);
    obs.push_back(std::move(o));
    std::istringstream ids(line.substr(tab + 1));
    want.emplace_back(std::istream_iterator<float>(ids),
                      std::istream_iterator<float>());
  }
  ASSERT_EQ(want.size(), 5u);
  std::vector<const Observation*> batch;  // five instructions, one call
  for (const Observation& o : obs) batch.push_back(&o);
  auto encoded = m->Encode(batch);
  ASSERT_TRUE(encoded.ok()) << encoded.status();
  const int n = static_cast<int>(batch.size());
  std::vector<int> rows(n);
  for (int i = 0; i < n; ++i) rows[i] = i;
  std::vector<float> x(n * 12, 0.0f), tau(n, 0.0f), v(n * 12);
  ASSERT_TRUE(m->Velocity(**encoded, rows, x, tau, absl::MakeSpan(v)).ok());
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(std::vector<float>(v.begin() + 12 * i, v.begin() + 12 * (i + 1)),
              want[i])
        << "instruction '" << obs[i].instruction << "'";
  }
}

// template_policy.pt's prompt is pi0.5's, the state binned into it: the
// ids match Python's sentencepiece on the prompt numpy's bins make.
TEST(TorchScriptBackendTest, APromptTemplateWritesTheStateIntoThePrompt) {
  const std::string dir = AC_TEST_MODELS;
  std::ifstream expected(dir + "/template_policy_expected.tsv");
  if (!expected) GTEST_SKIP() << "built without SentencePiece";
  auto m = Load(dir + "/template_policy.pt");
  ASSERT_TRUE(m);
  int rows_seen = 0;
  for (std::string line; std::getline(expected, line); ++rows_seen) {
    const std::vector<std::string> f = absl::StrSplit(line, '\t');
    ASSERT_EQ(f.size(), 3u);
    std::vector<float> state;
    for (absl::string_view v : absl::StrSplit(f[1], ',')) {
      float x = 0;
      ASSERT_TRUE(absl::SimpleAtof(v, &x));
      state.push_back(x);
    }
    Observation o;
    o.tensors["state"] = Floats(state, {4});
    o.instruction = f[0];
    std::istringstream ids(f[2]);
    const std::vector<float> want{std::istream_iterator<float>(ids),
                                  std::istream_iterator<float>()};
    const Observation* batch[] = {&o};
    auto encoded = m->Encode(batch);
    ASSERT_TRUE(encoded.ok()) << encoded.status();
    const int rows[] = {0};
    std::vector<float> x(40, 0.0f), tau(1, 0.0f), v(40);
    ASSERT_TRUE(m->Velocity(**encoded, rows, x, tau, absl::MakeSpan(v)).ok());
    EXPECT_EQ(v, want) << f[0];
  }
  EXPECT_EQ(rows_seen, 2);
}

TEST(TorchScriptBackendTest, BadFilesAreErrorsNotCrashes) {
  EXPECT_FALSE(LoadTorchScriptModel({"/nonexistent/model.pt", "cpu", 1}).ok());
  const std::string junk = ::testing::TempDir() + "/junk.pt";
  std::ofstream(junk) << "not a model";
  auto r = LoadTorchScriptModel({junk, "cpu", 1});
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInternal);
}

TEST(ObservationTest, ValidationRejectsWhatTheSpecForbids) {
  ModelInfo info;
  info.observation_spec = {{"state", DType::kFloat32, {4}},
                           {"camera", DType::kUInt8, {8, 8, 3}}};
  EXPECT_TRUE(ValidateObservation(info, PythonObs({1, 2, 3, 4}, 0, "x")).ok());
  Observation missing = PythonObs({1, 2, 3, 4}, 0, "");
  missing.tensors.erase("camera");
  EXPECT_EQ(ValidateObservation(info, missing).code(),
            absl::StatusCode::kInvalidArgument);
  Observation extra = PythonObs({1, 2, 3, 4}, 0, "");
  extra.tensors["depth"] = Floats({1}, {1});
  EXPECT_FALSE(ValidateObservation(info, extra).ok());
  Observation shape = PythonObs({1, 2, 3, 4}, 0, "");
  shape.tensors["state"] = Floats({1, 2, 3, 4}, {2, 2});
  EXPECT_FALSE(ValidateObservation(info, shape).ok());
  Observation dtype = PythonObs({1, 2, 3, 4}, 0, "");
  dtype.tensors["state"].dtype = DType::kInt32;
  EXPECT_FALSE(ValidateObservation(info, dtype).ok());
  Observation nan = PythonObs({1, std::nanf(""), 3, 4}, 0, "");
  EXPECT_FALSE(ValidateObservation(info, nan).ok());
  Observation bytes = PythonObs({1, 2, 3, 4}, 0, "");
  bytes.tensors["camera"].data.pop_back();
  EXPECT_FALSE(ValidateObservation(info, bytes).ok());
  Observation longtext = PythonObs({1, 2, 3, 4}, 0, std::string(5000, 'a'));
  EXPECT_FALSE(ValidateObservation(info, longtext).ok());
}

}  // namespace
}  // namespace actioncache::engine
