// Writes the seed corpus of each fuzzer into DIR/<fuzzer>/: valid inputs
// the fuzzers mutate from (fuzz/corpus/ holds the committed output).
//
//   write_seeds fuzz/corpus
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "actioncache/cache/trace.h"
#include "actioncache/cache_proto/proto_convert.h"
#include "actioncache/policy_grpc/jpeg.h"
#include "actioncache/policy_grpc/observation_codec.h"
#include "actioncache/rpc/tensor_codec.h"
#include "checkpoint_codec.h"

namespace {

namespace fs = std::filesystem;
namespace v1 = actioncache::v1;

void Write(const fs::path& dir, const std::string& name, const std::string& bytes) {
  fs::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary) << bytes;
}

v1::Tensor FloatTensor(std::vector<float> values, std::vector<int64_t> shape) {
  v1::Tensor t;
  actioncache::rpc::EncodeFloat32(values, shape, &t);
  return t;
}

void TensorSeeds(const fs::path& out) {
  Write(out, "key4", FloatTensor({1, 0, 0, 0}, {4}).SerializeAsString());
  Write(out, "chunk", FloatTensor(std::vector<float>(12, 0.5f), {1, 2, 6})
                          .SerializeAsString());
  v1::Tensor u8;
  u8.add_shape(3);
  u8.set_dtype(v1::DTYPE_UINT8);
  u8.set_data("abc");
  Write(out, "uint8", u8.SerializeAsString());
}

void ObservationSeeds(const fs::path& out) {
  actioncache::engine::HostTensor camera{actioncache::engine::DType::kUInt8,
                                         {8, 8, 3}, std::string(192, '\x40')};
  v1::Observation raw;
  actioncache::rpc::EncodeFloat32({0.1f, 0.2f, 0.3f, 0.4f}, {4},
                                  &(*raw.mutable_tensors())["state"]);
  actioncache::engine::Observation obs;
  obs.tensors["camera"] = camera;
  v1::Observation cam;
  actioncache::policy_grpc::EncodeObservation(obs, &cam);
  (*raw.mutable_tensors())["camera"] = cam.tensors().at("camera");
  raw.set_instruction("press the red button");
  Write(out, "raw", raw.SerializeAsString());
  auto jpeg = actioncache::policy_grpc::EncodeJpeg(camera);
  if (jpeg.ok()) {
    raw.mutable_tensors()->erase("camera");
    (*raw.mutable_jpeg_images())["camera"] = *jpeg;
    Write(out, "jpeg", raw.SerializeAsString());
  }
}

void JpegSeeds(const fs::path& out) {
  for (int side : {1, 8, 33}) {
    actioncache::engine::HostTensor rgb{actioncache::engine::DType::kUInt8,
                                        {side, side, 3}, {}};
    for (int i = 0; i < side * side * 3; ++i) rgb.data.push_back(char(i * 7));
    auto jpeg = actioncache::policy_grpc::EncodeJpeg(rgb);
    if (jpeg.ok()) Write(out, "side" + std::to_string(side), *jpeg);
  }
}

void TraceSeeds(const fs::path& out) {
  fs::create_directories(out);
  actioncache::cache::TraceWriterOptions o;
  o.path = (out / "session").string();
  auto writer = actioncache::cache::TraceWriter::Open(o);
  if (!writer.ok()) return;
  actioncache::cache::LookupResult miss, hit;
  hit.hit = true;
  hit.entry_id = 1;
  hit.similarity = 0.97f;
  hit.t_hit = 0.9f;
  const std::vector<float> key = {1, 0, 0, 0};
  (void)(*writer)->AppendLookup("ns", {}, key, miss);
  (void)(*writer)->AppendCommit("ns", "ep-1", {key});
  (void)(*writer)->AppendLookup("ns", {}, key, hit);
  (void)(*writer)->AppendAbort("ns", "ep-2");
  (void)(*writer)->Flush();
}

void CheckpointSeeds(const fs::path& out) {
  actioncache::cache::PolicyCheckpoint c;
  c.hits = 3;
  c.misses = 5;
  c.hit_similarity_sum = 2.9;
  c.records = {{1, 2, 7, 1}, {2, 1, 3, 3}, {5, 4, 9, 4}};
  Write(out, "three", actioncache::cache::EncodeCheckpoint(c));
  Write(out, "empty", actioncache::cache::EncodeCheckpoint({}));
}

void ProtoConvertSeeds(const fs::path& out) {
  v1::NamespaceConfig config;
  config.set_key_space_fingerprint("fp");
  config.set_key_dim(4);
  config.add_value_shape(2);
  config.add_value_shape(3);
  config.add_tau_levels(0.9f);
  config.set_capacity(10);
  config.set_default_t_hit(0.9f);
  Write(out, "config", std::string(1, '\0') + config.SerializeAsString());
  v1::LookupResponse hit;
  hit.set_hit(true);
  hit.set_entry_id(1);
  hit.set_similarity(0.95f);
  *hit.mutable_value() = FloatTensor(std::vector<float>(6, 1), {1, 2, 3});
  Write(out, "lookup", std::string(1, '\2') + hit.SerializeAsString());
  v1::CommitRequest commit;
  commit.set_namespace_name("ns");
  commit.set_episode_id("ep-1");
  commit.mutable_expected_steps()->add_steps(0);
  Write(out, "commit", std::string(1, '\4') + commit.SerializeAsString());
  v1::PurgeRequest purge;
  purge.set_namespace_name("ns");
  purge.set_robot_id("arm-1");
  Write(out, "purge", std::string(1, '\5') + purge.SerializeAsString());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: write_seeds DIR\n";
    return 2;
  }
  const fs::path dir = argv[1];
  TensorSeeds(dir / "tensor_fuzzer");
  ObservationSeeds(dir / "observation_fuzzer");
  JpegSeeds(dir / "jpeg_fuzzer");
  TraceSeeds(dir / "trace_fuzzer");
  CheckpointSeeds(dir / "checkpoint_fuzzer");
  ProtoConvertSeeds(dir / "proto_convert_fuzzer");
  return 0;
}
