# ac_engine: the inference engine (key projection, flow sampler, batching;
# the LibTorch model backend joins it). Builds without gRPC.
add_library(ac_engine
  src/key_projection.cc
  src/key_projection_product.cc
  src/fingerprint.cc
  src/flow_sampler.cc
  src/model.cc
  src/model_checks.cc
  src/package_contract.cc
  src/prompt_template.cc
  src/cache_binding.cc
  src/episode_calls.cc
  src/policy_engine.cc
  src/weights_digest.cc)
target_include_directories(ac_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(OpenSSL REQUIRED)  # SHA-256 of the weights (libssl-dev)
target_link_libraries(ac_engine PUBLIC ac_common ac_cache_api absl::status absl::statusor
  absl::strings absl::str_format absl::span
  PRIVATE OpenSSL::Crypto absl::flat_hash_map)
set_source_files_properties(src/key_projection.cc src/key_projection_product.cc
  PROPERTIES COMPILE_OPTIONS "-O3")

# ac_tokenizer: instruction tokens with Debian's libsentencepiece-dev, for
# models that read token ids. Without the library (e.g. an engine-only
# build elsewhere), such models are refused at load with UNIMPLEMENTED.
if(SENTENCEPIECE_FOUND)
  # libsentencepiece exports its own copy of protobuf's internals, which
  # clash with libprotobuf's in one process: it lives in a plugin that the
  # tokenizer dlopens with its symbols kept private.
  add_library(ac_spm_shim MODULE src/sentencepiece_shim.cc)
  set_target_properties(ac_spm_shim PROPERTIES PREFIX "lib")
  target_link_libraries(ac_spm_shim PRIVATE PkgConfig::SENTENCEPIECE)
  add_library(ac_tokenizer src/tokenizer.cc src/sentencepiece_bridge.cc)
  target_link_libraries(ac_tokenizer PUBLIC ac_engine PRIVATE ${CMAKE_DL_LIBS})
  target_compile_definitions(ac_tokenizer PRIVATE
    AC_SPM_SHIM="$<TARGET_FILE:ac_spm_shim>")
  add_dependencies(ac_tokenizer ac_spm_shim)
else()
  message(STATUS "SentencePiece not found: models with a tokenizer will be refused")
  add_library(ac_tokenizer src/tokenizer_unavailable.cc)
  target_link_libraries(ac_tokenizer PUBLIC ac_engine)
endif()

# ac_engine_torch: the model backends, TorchScript and (LibTorch >= 2.6)
# AOTInductor, LoadModelFile, and SetContractAttributes for the models
# built in C++. With the trainer and those model writers, the only code
# that compiles against LibTorch headers.
if(ACTIONCACHE_WITH_TORCH)
  add_library(ac_engine_torch src/model_file.cc src/torch_support.cc
    src/torchscript_backend.cc src/torchscript_metadata.cc
    src/model_contract.cc)
  if(Torch_VERSION VERSION_GREATER_EQUAL 2.6)
    target_sources(ac_engine_torch PRIVATE src/aoti_backend.cc)
    target_compile_definitions(ac_engine_torch PRIVATE AC_WITH_AOTI)
    message(STATUS "LibTorch ${Torch_VERSION}: AOTInductor packages served")
  else()
    target_sources(ac_engine_torch PRIVATE src/aoti_unavailable.cc)
    message(STATUS "LibTorch ${Torch_VERSION}: no AOTInductor packages (2.6+)")
  endif()
  target_link_libraries(ac_engine_torch PUBLIC ac_engine PRIVATE ac_tokenizer
    ${TORCH_LIBRARIES} ${CMAKE_DL_LIBS})
  target_include_directories(ac_engine_torch PRIVATE ${TORCH_INCLUDE_DIRS})
endif()
