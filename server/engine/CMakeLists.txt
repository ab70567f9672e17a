# ac_engine: the inference engine (key projection, flow sampler, batching;
# the LibTorch model backend joins it). Builds without gRPC.
add_library(ac_engine
  src/key_projection.cc
  src/fingerprint.cc
  src/flow_sampler.cc
  src/model.cc
  src/cache_binding.cc
  src/episode_calls.cc
  src/policy_engine.cc
  src/weights_digest.cc)
target_include_directories(ac_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(OpenSSL REQUIRED)  # SHA-256 of the weights (libssl-dev)
target_link_libraries(ac_engine PUBLIC ac_common ac_cache absl::status absl::statusor
  absl::strings absl::str_format absl::span PRIVATE OpenSSL::Crypto)
set_source_files_properties(src/key_projection.cc PROPERTIES COMPILE_OPTIONS "-O3")

# ac_engine_torch: the TorchScript model backend. The only target that
# compiles against LibTorch headers.
if(ACTIONCACHE_WITH_TORCH)
  add_library(ac_engine_torch src/torchscript_backend.cc)
  target_link_libraries(ac_engine_torch PUBLIC ac_engine PRIVATE ${TORCH_LIBRARIES}
    ${CMAKE_DL_LIBS})
  target_include_directories(ac_engine_torch PRIVATE ${TORCH_INCLUDE_DIRS})
endif()
