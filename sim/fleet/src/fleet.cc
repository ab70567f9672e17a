#include "actioncache/fleet/fleet.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/synchronization/mutex.h"
#include "actioncache/client/policy_client.h"
#include "actioncache/common/splitmix64.h"
#include "actioncache/sim/observation.h"
#include "actioncache/sim/task.h"
#include "actioncache/v1/policy_service.pb.h"

namespace actioncache::fleet {
namespace {

void AddImage(const char* name, const sim::Image& image, v1::Observation* o) {
  v1::Tensor& t = (*o->mutable_tensors())[name];
  t.set_dtype(v1::DTYPE_UINT8);
  t.add_shape(image.height);
  t.add_shape(image.width);
  t.add_shape(3);
  t.set_data(image.rgb.data(), image.rgb.size());
}

v1::Observation ToProto(const sim::SimObservation& s) {
  v1::Observation o;
  o.set_instruction(s.instruction);
  AddImage("overhead", s.overhead, &o);
  AddImage("wrist", s.wrist, &o);
  v1::Tensor& state = (*o.mutable_tensors())["state"];
  state.set_dtype(v1::DTYPE_FLOAT32);
  state.add_shape(sim::kNumJoints);
  state.set_data(s.state.data(), s.state.size() * sizeof(float));
  return o;
}

v1::PredictOptions ToProto(const PredictSettings& s) {
  v1::PredictOptions p;
  p.set_bypass_cache(s.bypass_cache);
  p.set_read_only_cache(s.read_only_cache);
  if (s.t_hit) p.set_t_hit(*s.t_hit);
  if (s.n_hit) p.set_n_hit(*s.n_hit);
  return p;
}

std::vector<sim::Joints> Chunk(const v1::Tensor& actions) {
  std::vector<float> v(actions.data().size() / sizeof(float));
  std::memcpy(v.data(), actions.data().data(), actions.data().size());
  std::vector<sim::Joints> out(v.size() / sim::kNumJoints);
  for (size_t i = 0; i < out.size(); ++i) {
    for (int j = 0; j < sim::kNumJoints; ++j) out[i][j] = v[i * 6 + j];
  }
  return out;
}

void Account(const v1::PredictResponse& r, EpisodeResult& e) {
  ++e.predicts;
  e.hits += r.cache().hit();
  e.fallbacks += r.cache().fallback();
  e.nfe += r.cache().nfe();
  if (r.cache().hit()) e.hit_similarity_sum += r.cache().similarity();
  if (r.cache().similarity() > -1) {
    ++e.lookups;
    e.top1_similarity_sum += r.cache().similarity();
  }
  e.encode_us += r.timing().encode_us();
  e.projection_us += r.timing().key_projection_us();
  e.lookup_us += r.timing().lookup_us();
  e.head_us += r.timing().action_head_us();
  e.total_us += r.timing().total_us();
  if (r.cache().hit()) {
    e.hit_projection_us += r.timing().key_projection_us();
    e.hit_lookup_us += r.timing().lookup_us();
    e.hit_head_us += r.timing().action_head_us();
  }
}

absl::StatusOr<EpisodeResult> RunEpisode(client::PolicyClient& policy,
                                         const FleetOptions& o,
                                         const std::string& task_name,
                                         uint64_t seed, const std::string& id,
                                         const std::string& robot) {
  std::unique_ptr<sim::Task> task = sim::MakeTask(task_name);
  if (!task) return absl::InvalidArgumentError("unknown task " + task_name);
  task->Reset(seed);
  EpisodeResult e;
  e.task = task_name;
  e.seed = seed;
  if (auto s = policy.StartEpisode(id, robot, task_name); !s.ok()) {
    return s.status();
  }
  sim::StepResult step;
  v1::PredictOptions options = ToProto(o.predict);
  while (!step.done) {
    if (o.noise_seed) {  // a distinct, reproducible A^0 per layout and call
      options.set_noise_seed(SplitMix64::Mix(
          o.noise_seed ^ SplitMix64::Mix(seed * 1000003 + e.predicts)));
    }
    absl::StatusOr<v1::PredictResponse> r =
        policy.Predict(id, task->steps(), ToProto(sim::Observe(*task)), options);
    if (!r.ok()) return r.status();
    Account(*r, e);
    const std::vector<sim::Joints> chunk = Chunk(r->actions());
    for (int k = 0; k < o.execute_steps && k < (int)chunk.size() && !step.done;
         ++k) {
      step = task->Step(chunk[k]);
    }
  }
  e.success = step.success;
  e.reason = step.reason;
  e.steps = task->steps();
  auto end = policy.EndEpisode(id, robot, e.success
                                              ? v1::EPISODE_OUTCOME_SUCCESS
                                              : v1::EPISODE_OUTCOME_FAILURE);
  if (!end.ok()) return end.status();
  return e;
}

// Lowers the calling thread's CPU priority (Linux: nice is per thread).
// Raising it would need privileges, so values <= 0 are left alone.
void LowerThreadPriority(int nice) {
  if (nice <= 0) return;
  const auto tid = static_cast<id_t>(syscall(SYS_gettid));
  setpriority(PRIO_PROCESS, tid, nice);
}

}  // namespace

absl::StatusOr<std::vector<EpisodeResult>> RunFleet(const FleetOptions& o) {
  std::atomic<int> next{0};
  absl::Mutex mu;
  std::vector<EpisodeResult> results(o.episodes);
  absl::Status first_error;
  std::vector<std::thread> robots;
  for (int r = 0; r < o.robots; ++r) {
    robots.emplace_back([&, r] {
      LowerThreadPriority(o.robot_nice);
      client::PolicyClientOptions po;
      po.channel.target = o.policy_target;
      po.predict_timeout = absl::Seconds(30);
      client::PolicyClient policy(po);
      const std::string robot = absl::StrCat("robot-", r);
      for (int i = next++; i < o.episodes; i = next++) {
        const std::string& task = o.tasks[i % o.tasks.size()];
        const std::string id = absl::StrCat(o.run_id, "-", i);
        auto e = RunEpisode(policy, o, task, o.first_seed + i, id, robot);
        absl::MutexLock lock(&mu);
        if (e.ok()) {
          results[i] = std::move(*e);
        } else if (first_error.ok()) {
          first_error = e.status();
        }
      }
    });
  }
  for (auto& t : robots) t.join();
  if (!first_error.ok()) return first_error;
  return results;
}

FleetSummary Summarise(const std::vector<EpisodeResult>& episodes,
                       const std::string& task) {
  FleetSummary s;
  for (const EpisodeResult& e : episodes) {
    if (!task.empty() && e.task != task) continue;
    ++s.episodes;
    s.successes += e.success;
    s.predicts += e.predicts;
    s.hits += e.hits;
    s.fallbacks += e.fallbacks;
    s.nfe += e.nfe;
    s.hit_similarity_sum += e.hit_similarity_sum;
    s.lookups += e.lookups;
    s.top1_similarity_sum += e.top1_similarity_sum;
    s.encode_us += e.encode_us;
    s.projection_us += e.projection_us;
    s.lookup_us += e.lookup_us;
    s.head_us += e.head_us;
    s.total_us += e.total_us;
    s.hit_projection_us += e.hit_projection_us;
    s.hit_lookup_us += e.hit_lookup_us;
    s.hit_head_us += e.hit_head_us;
  }
  return s;
}

FleetSummary& FleetSummary::operator+=(const FleetSummary& o) {
  episodes += o.episodes;
  successes += o.successes;
  predicts += o.predicts;
  hits += o.hits;
  fallbacks += o.fallbacks;
  nfe += o.nfe;
  lookups += o.lookups;
  hit_similarity_sum += o.hit_similarity_sum;
  top1_similarity_sum += o.top1_similarity_sum;
  encode_us += o.encode_us;
  projection_us += o.projection_us;
  lookup_us += o.lookup_us;
  head_us += o.head_us;
  total_us += o.total_us;
  hit_projection_us += o.hit_projection_us;
  hit_lookup_us += o.hit_lookup_us;
  hit_head_us += o.hit_head_us;
  return *this;
}

double FleetSummary::success_rate() const {
  return episodes ? static_cast<double>(successes) / episodes : 0;
}
double FleetSummary::hit_rate() const {
  return predicts ? static_cast<double>(hits) / predicts : 0;
}
double FleetSummary::mean_hit_similarity() const {
  return hits ? hit_similarity_sum / hits : 0;
}
double FleetSummary::mean_hit_path_us() const {
  return hits ? static_cast<double>(hit_head_us + hit_projection_us +
                                    hit_lookup_us) / hits
              : 0;
}
double FleetSummary::mean_top1_similarity() const {
  return lookups ? top1_similarity_sum / lookups : 0;
}
double FleetSummary::mean_nfe() const {
  return predicts ? static_cast<double>(nfe) / predicts : 0;
}
double FleetSummary::mean_head_us() const {
  return predicts ? static_cast<double>(head_us) / predicts : 0;
}
double FleetSummary::mean_total_us() const {
  return predicts ? static_cast<double>(total_us) / predicts : 0;
}

}  // namespace actioncache::fleet
