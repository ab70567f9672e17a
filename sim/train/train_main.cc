// train_policy: collects expert demonstrations in the simulator and trains
// the demo flow policy, writing a TorchScript file policy_server serves.
//   build/sim/train/train_policy --out=demo_policy.pt --layouts=200 --epochs=20
#include <iostream>

#include "absl/flags/flag.h"
#include "absl/status/status.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "actioncache/common/program_flags.h"
#include "actioncache/engine/torchscript_backend.h"
#include "actioncache/sim/demos.h"
#include "actioncache/train/corrections.h"
#include "actioncache/train/flow_policy.h"

ABSL_FLAG(std::string, out, "demo_policy.pt", "TorchScript file to write");
ABSL_FLAG(std::string, tasks, "press_button,pick_place,drawer",
          "tasks to demonstrate");
ABSL_FLAG(int32_t, layouts, 200, "training layouts per task (seeds from --first_seed)");
ABSL_FLAG(uint64_t, first_seed, 0, "first layout seed");
ABSL_FLAG(int32_t, every, 1, "keep one demo step in this many");
ABSL_FLAG(double, perturb_probability, 0.04,
          "chance per demo step of pushing the expert off its plan (0: none)");
ABSL_FLAG(double, perturb_scale, 0.04, "size of a push, rad per joint");
ABSL_FLAG(double, perturb_roll_scale, 0.04, "size of a push of the wrist roll, rad");
ABSL_FLAG(double, arrival_push_probability, 0,
          "chance of a push as the expert reaches each waypoint");
ABSL_FLAG(double, arrival_push_scale, 0.08,
          "size of a push on arrival, rad per joint");
ABSL_FLAG(bool, hold_jaws_in_pushes, false,
          "push the expert only while its jaws are still, holding them");
ABSL_FLAG(double, hesitate_probability, 0,
          "chance per demo episode that the expert first follows its "
          "modes' average where they part, then recovers in its own mode");
ABSL_FLAG(int32_t, hesitate_steps, 8, "longest such hesitation, steps");
ABSL_FLAG(std::string, hesitate_tasks, "",
          "the tasks whose demos hesitate (comma-separated; empty: all)");
ABSL_FLAG(int32_t, epochs, 20, "training epochs");
ABSL_FLAG(int32_t, batch, 64, "batch size");
ABSL_FLAG(double, lr, 1e-3, "Adam learning rate");
ABSL_FLAG(uint64_t, seed, 0, "training seed");
ABSL_FLAG(int32_t, threads, 2, "LibTorch threads");
ABSL_FLAG(double, ema_decay, 0.999, "decay of the saved weight average");
ABSL_FLAG(int32_t, noise_samples, 2, "noise draws per observation and step");
ABSL_FLAG(double, hit_shift, 0,
          "train the last steps also on chunks shifted as a cache hit's "
          "are: offset and drift per arm joint, rad (0: off)");
ABSL_FLAG(double, hit_shift_roll, 0, "the same for the wrist roll, rad");
ABSL_FLAG(double, hit_shift_below, 0.2, "shift only draws below this tau");
ABSL_FLAG(double, hit_shift_share, 1, "share of those draws shifted");
ABSL_FLAG(std::string, rekey_from, "",
          "no training: write --inputs_key_out from this trained policy");
ABSL_FLAG(std::string, center_keys_from, "",
          "no training: write --center_keys_out from this trained policy, "
          "its keys centred on the mean key of the demonstrations");
ABSL_FLAG(std::string, center_keys_out, "", "where --center_keys_from writes");
ABSL_FLAG(bool, standardize_keys, false,
          "with --center_keys_from: also scale each key dimension to unit "
          "spread");
ABSL_FLAG(bool, save_every_epoch, true,
          "rewrite --out after every epoch (a usable policy while training)");
ABSL_FLAG(std::string, inputs_key_out, "",
          "also save the weights with keys from the encoder's inputs here");
ABSL_FLAG(std::string, init_from, "",
          "start from this trained policy's weights (fine-tuning)");
ABSL_FLAG(std::string, correct_with, "",
          "also train on corrections: run these policies (comma-separated) "
          "on the training layouts and label the states they visit with "
          "the expert (DAgger)");
ABSL_FLAG(int32_t, correction_layouts, 200,
          "layouts per task the --correct_with policy runs (seeds from "
          "--first_seed)");
ABSL_FLAG(int32_t, correction_every, 2, "label one visited step in this many");
ABSL_FLAG(bool, correct_skip_missed_grasps, false,
          "leave out the states whose jaws are shut on anything but the "
          "named object");
ABSL_FLAG(bool, correct_draw_undecided_modes, false,
          "where the policy's chunk has not taken a mode, label with one "
          "drawn at random instead of the nearest");
ABSL_FLAG(bool, corrections_only, false,
          "stop after the corrections, training nothing: with --layouts=0 "
          "and --first_seed on held-out layouts, an in-process success "
          "rate of each --correct_with policy per task");
ABSL_FLAG(uint64_t, correction_noise_seed, 0,
          "noise seed of the first --correct_with policy's samples (the "
          "next ones take the seeds after it)");
ABSL_FLAG(int32_t, conv_channels, 32, "encoder conv channels");
ABSL_FLAG(int32_t, cond_dim, 256, "condition size");
ABSL_FLAG(int32_t, head_hidden, 1024, "action head width");
ABSL_FLAG(int32_t, head_layers, 3, "action head hidden layers");
ABSL_FLAG(bool, edge_orientation, false,
          "encoder reads the orientation of the edges under each keypoint");
ABSL_FLAG(bool, tip_pose, false,
          "condition sees the tip's pose by forward kinematics");

namespace {

// Runs each --correct_with policy on the demonstrations' layouts and adds
// the states it visits, labelled by the expert, to `samples`.
absl::Status AddCorrections(const actioncache::sim::DemoOptions& d,
                            std::vector<actioncache::sim::DemoSample>& samples) {
  namespace engine = actioncache::engine;
  namespace train = actioncache::train;
  uint64_t round = 0;
  for (absl::string_view path :
       absl::StrSplit(absl::GetFlag(FLAGS_correct_with), ',')) {
    const absl::Time start = absl::Now();
    auto policy = engine::LoadTorchScriptModel(
        {std::string(path), "cpu", absl::GetFlag(FLAGS_threads)});
    if (!policy.ok()) return policy.status();
    train::CorrectionOptions o;
    o.tasks = d.tasks;
    o.first_seed = d.first_seed;
    o.layouts = absl::GetFlag(FLAGS_correction_layouts);
    o.every = absl::GetFlag(FLAGS_correction_every);
    o.skip_missed_grasps = absl::GetFlag(FLAGS_correct_skip_missed_grasps);
    o.draw_undecided_modes = absl::GetFlag(FLAGS_correct_draw_undecided_modes);
    o.noise_seed = absl::GetFlag(FLAGS_correction_noise_seed) + round++;
    auto n = train::CollectCorrections(**policy, o);
    if (!n.ok()) return n.status();
    std::cout << "corrections: " << path << " succeeded in " << n->successes
              << "/" << n->episodes << " episodes (";
    for (const auto& [task, successes] : n->successes_by_task) {
      std::cout << task << " " << successes << ", ";
    }
    std::cout << "of " << o.layouts << " each), " << n->samples.size()
              << " states labelled ("
              << absl::FormatDuration(absl::Now() - start) << ")" << std::endl;
    for (const auto& [task, g] : n->first_grasps_by_task) {
      std::cout << "  " << task << ": the jaws first shut holding the target "
                << g.held << ", within 2 cm of it not holding " << g.near
                << ", further " << g.off << ", never " << g.never << std::endl;
    }
    samples.insert(samples.end(), std::make_move_iterator(n->samples.begin()),
                   std::make_move_iterator(n->samples.end()));
  }
  return absl::OkStatus();
}

}  // namespace

int main(int argc, char** argv) {
  actioncache::ParseProgramFlags(
      argc, argv,
      "Trains the demo flow policy on the simulator's expert "
      "demonstrations.\nUsage: train_policy --out=demo_policy.pt");
  namespace sim = actioncache::sim;
  namespace train = actioncache::train;
  if (!absl::GetFlag(FLAGS_rekey_from).empty()) {
    const absl::Status s = train::SaveWithInputKeys(
        absl::GetFlag(FLAGS_rekey_from), absl::GetFlag(FLAGS_inputs_key_out));
    if (!s.ok()) std::cerr << s << "\n";
    return s.ok() ? 0 : 1;
  }
  sim::DemoOptions d;
  d.tasks = absl::StrSplit(absl::GetFlag(FLAGS_tasks), ',');
  d.layouts = absl::GetFlag(FLAGS_layouts);
  d.first_seed = absl::GetFlag(FLAGS_first_seed);
  d.every = absl::GetFlag(FLAGS_every);
  d.perturb_probability = absl::GetFlag(FLAGS_perturb_probability);
  d.perturb_scale = absl::GetFlag(FLAGS_perturb_scale);
  d.perturb_roll_scale = absl::GetFlag(FLAGS_perturb_roll_scale);
  d.arrival_push_probability = absl::GetFlag(FLAGS_arrival_push_probability);
  d.arrival_push_scale = absl::GetFlag(FLAGS_arrival_push_scale);
  d.hold_jaws_in_pushes = absl::GetFlag(FLAGS_hold_jaws_in_pushes);
  d.hesitate_probability = absl::GetFlag(FLAGS_hesitate_probability);
  d.hesitate_steps = absl::GetFlag(FLAGS_hesitate_steps);
  d.hesitate_tasks = absl::StrSplit(absl::GetFlag(FLAGS_hesitate_tasks), ',',
                                    absl::SkipEmpty());
  const absl::Time start = absl::Now();
  sim::DemoSet demos = sim::CollectDemos(d);
  std::cout << "demonstrations: " << demos.successes << "/" << demos.episodes
            << " expert episodes succeeded, " << demos.samples.size()
            << " samples, " << demos.perturbations << " pushes, "
            << demos.hesitations << " hesitations ("
            << absl::FormatDuration(absl::Now() - start) << ")" << std::endl;
  if (!absl::GetFlag(FLAGS_center_keys_from).empty()) {
    const absl::Status s = train::SaveWithCenteredKeys(
        absl::GetFlag(FLAGS_center_keys_from), demos.samples,
        absl::GetFlag(FLAGS_standardize_keys),
        absl::GetFlag(FLAGS_center_keys_out));
    if (!s.ok()) std::cerr << s << "\n";
    return s.ok() ? 0 : 1;
  }
  if (!absl::GetFlag(FLAGS_correct_with).empty()) {
    const absl::Status s = AddCorrections(d, demos.samples);
    if (!s.ok()) {
      std::cerr << s << "\n";
      return 1;
    }
    if (absl::GetFlag(FLAGS_corrections_only)) return 0;
  }
  train::FlowPolicyConfig c;
  c.conv_channels = absl::GetFlag(FLAGS_conv_channels);
  c.cond_dim = absl::GetFlag(FLAGS_cond_dim);
  c.head_hidden = absl::GetFlag(FLAGS_head_hidden);
  c.head_layers = absl::GetFlag(FLAGS_head_layers);
  c.edge_orientation = absl::GetFlag(FLAGS_edge_orientation);
  c.tip_pose = absl::GetFlag(FLAGS_tip_pose);
  train::TrainOptions o;
  o.epochs = absl::GetFlag(FLAGS_epochs);
  o.batch_size = absl::GetFlag(FLAGS_batch);
  o.learning_rate = absl::GetFlag(FLAGS_lr);
  o.seed = absl::GetFlag(FLAGS_seed);
  o.threads = absl::GetFlag(FLAGS_threads);
  o.ema_decay = absl::GetFlag(FLAGS_ema_decay);
  o.noise_samples = absl::GetFlag(FLAGS_noise_samples);
  o.hit_shift = absl::GetFlag(FLAGS_hit_shift);
  o.hit_shift_roll = absl::GetFlag(FLAGS_hit_shift_roll);
  o.hit_shift_below = absl::GetFlag(FLAGS_hit_shift_below);
  o.hit_shift_share = absl::GetFlag(FLAGS_hit_shift_share);
  o.save_every_epoch = absl::GetFlag(FLAGS_save_every_epoch);
  o.inputs_key_out = absl::GetFlag(FLAGS_inputs_key_out);
  o.init_from = absl::GetFlag(FLAGS_init_from);
  auto report = train::TrainFlowPolicy(c, demos.samples, o,
                                       absl::GetFlag(FLAGS_out), std::cout);
  if (!report.ok()) {
    std::cerr << report.status() << "\n";
    return 1;
  }
  std::cout << "wrote " << absl::GetFlag(FLAGS_out) << ": "
            << report->parameters << " parameters, loss "
            << report->first_epoch_loss << " -> " << report->last_epoch_loss
            << " (" << absl::FormatDuration(absl::Now() - start) << ")\n";
  return 0;
}
