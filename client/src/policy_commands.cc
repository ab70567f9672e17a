#include "policy_commands.h"

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "actioncache/common/splitmix64.h"
#include "actioncache/common/status_macros.h"

namespace actioncache::client {
namespace {

absl::Status Need(const std::vector<std::string>& args, size_t n,
                  const char* usage) {
  if (args.size() < n) {
    return absl::InvalidArgumentError(absl::StrCat("usage: ", usage));
  }
  return absl::OkStatus();
}

size_t ElementSize(v1::DType d) {
  switch (d) {
    case v1::DTYPE_FLOAT64:
    case v1::DTYPE_INT64: return 8;
    case v1::DTYPE_FLOAT32:
    case v1::DTYPE_INT32: return 4;
    case v1::DTYPE_FLOAT16:
    case v1::DTYPE_BFLOAT16: return 2;
    default: return 1;
  }
}

// An observation matching the server's spec: uint8 inputs get random
// bytes, float32 inputs random values in [0, 1), others zeros.
v1::Observation SyntheticObservation(const v1::PolicyInfo& info,
                                     uint64_t seed) {
  SplitMix64 rng(seed);
  v1::Observation o;
  o.set_instruction("synthetic observation");
  for (const v1::TensorSpec& spec : info.observation_spec()) {
    v1::Tensor& t = (*o.mutable_tensors())[spec.name()];
    t.set_dtype(spec.dtype());
    *t.mutable_shape() = spec.shape();
    size_t n = 1;
    for (int64_t dim : spec.shape()) n *= dim;
    std::string data(n * ElementSize(spec.dtype()), '\0');
    for (size_t i = 0; i < n; ++i) {
      if (spec.dtype() == v1::DTYPE_UINT8) {
        data[i] = static_cast<char>(rng.Next() >> 56);
      } else if (spec.dtype() == v1::DTYPE_FLOAT32) {
        const float v = static_cast<float>(rng.Next() >> 40) / (1 << 24);
        std::memcpy(&data[i * 4], &v, 4);
      }
    }
    t.set_data(data);
  }
  return o;
}

absl::StatusOr<v1::EpisodeOutcome> ParseOutcome(const std::string& s) {
  if (s == "success") return v1::EPISODE_OUTCOME_SUCCESS;
  if (s == "failure") return v1::EPISODE_OUTCOME_FAILURE;
  if (s == "aborted") return v1::EPISODE_OUTCOME_ABORTED;
  return absl::InvalidArgumentError("outcome is success, failure or aborted");
}

void PrintInfo(const v1::PolicyInfo& p, std::ostream& out) {
  out << absl::StrFormat(
      "model %s on %s: H=%d A=%d N=%d %s, D=%d d=%d p=%g, namespace '%s' "
      "(key space %s), T_hit %.3f, N_hit %d, max batch %d\n",
      p.model_name(), p.device(), p.action_horizon(), p.action_dim(),
      p.num_steps(), p.time_convention(), p.key_source_dim(), p.key_dim(),
      p.projection_density(), p.cache_namespace(), p.key_space_fingerprint(),
      p.default_t_hit(), p.default_n_hit(), p.max_batch_size());
  for (const v1::TensorSpec& s : p.observation_spec()) {
    out << "  input " << s.name() << ": " << v1::DType_Name(s.dtype()) << " ["
        << absl::StrJoin(s.shape(), ", ") << "]" << (s.is_image() ? " image" : "")
        << "\n";
  }
}

void PrintPrediction(const v1::PredictResponse& r, std::ostream& out) {
  const v1::CacheDecision& c = r.cache();
  const v1::Timing& t = r.timing();
  out << absl::StrFormat(
      "actions [%s]; cache: %s similarity %.4f entry %d, NFE %d%s%s\n"
      "timing us: encode %d, projection %d, lookup %d, action head %d, "
      "queue %d, total %d (batch %d)\n",
      absl::StrJoin(r.actions().shape(), ", "), c.hit() ? "hit" : "miss",
      c.similarity(), c.entry_id(), c.nfe(), c.staged() ? ", staged" : "",
      c.fallback() ? ", FALLBACK (cache unreachable)" : "", t.encode_us(),
      t.key_projection_us(), t.lookup_us(), t.action_head_us(), t.queue_us(),
      t.total_us(), t.batch_size());
}

}  // namespace

bool IsPolicyCommand(const std::string& verb) {
  return verb == "policy-info" || verb == "start-episode" ||
         verb == "predict" || verb == "end-episode";
}

absl::Status RunPolicyCommand(const std::string& verb,
                              const std::vector<std::string>& args,
                              PolicyClient& client, uint64_t seed,
                              const std::string& robot, std::ostream& out) {
  if (verb == "policy-info") {
    ASSIGN_OR_RETURN(v1::PolicyInfo info, client.GetPolicyInfo());
    PrintInfo(info, out);
    return absl::OkStatus();
  }
  if (verb == "start-episode") {
    RETURN_IF_ERROR(Need(args, 1, "start-episode EPISODE [ROBOT] [TASK]"));
    ASSIGN_OR_RETURN(auto r, client.StartEpisode(
                                 args[0], args.size() > 1 ? args[1] : "",
                                 args.size() > 2 ? args[2] : ""));
    out << "started " << args[0] << " on " << r.model_name() << "\n";
    return absl::OkStatus();
  }
  if (verb == "predict") {
    RETURN_IF_ERROR(Need(args, 2, "predict EPISODE STEP"));
    int64_t step;
    if (!absl::SimpleAtoi(args[1], &step)) {
      return absl::InvalidArgumentError("STEP must be an integer");
    }
    ASSIGN_OR_RETURN(v1::PolicyInfo info, client.GetPolicyInfo());
    v1::PredictRequest req;
    req.set_episode_id(args[0]);
    req.set_robot_id(robot);
    req.set_step(step);
    *req.mutable_observation() = SyntheticObservation(info, seed);
    ASSIGN_OR_RETURN(auto r, client.Predict(req));
    PrintPrediction(r, out);
    return absl::OkStatus();
  }
  RETURN_IF_ERROR(Need(args, 3,
                       "end-episode EPISODE ROBOT success|failure|aborted "
                       "[STAGED_STEPS]"));
  v1::EndEpisodeRequest req;
  req.set_episode_id(args[0]);
  req.set_robot_id(args[1]);
  ASSIGN_OR_RETURN(v1::EpisodeOutcome outcome, ParseOutcome(args[2]));
  req.set_outcome(outcome);
  req.set_request_id(PolicyClient::NewRequestId(args[0]));
  if (args.size() > 3) {
    for (absl::string_view part : absl::StrSplit(args[3], ',', absl::SkipEmpty())) {
      int64_t step;
      if (!absl::SimpleAtoi(part, &step)) {
        return absl::InvalidArgumentError("STAGED_STEPS: comma-separated steps");
      }
      req.add_staged_steps(step);
    }
  }
  ASSIGN_OR_RETURN(auto r, client.EndEpisode(req));
  out << absl::StrFormat("ended %s: %d steps, %d hits, %d cache entries%s\n",
                         args[0], r.steps(), r.hits(), r.cache_entries(),
                         r.cache_unavailable() ? " (cache unreachable)" : "");
  return absl::OkStatus();
}

const char* PolicyCommandsUsage() {
  return "  policy-info        model, observation spec and cache settings\n"
         "  start-episode ID [ROBOT] [TASK]\n"
         "  predict ID STEP    Predict on a synthetic observation (--seed, --robot)\n"
         "  end-episode ID ROBOT success|failure|aborted [STAGED_STEPS]\n"
         "                     STAGED_STEPS: the steps predict said were staged,\n"
         "                     comma-separated; exactly these commit\n";
}

}  // namespace actioncache::client
