ac_add_test(common_test SOURCES common_test.cc LIBS ac_common)
ac_add_test(replacement_policy_test SOURCES replacement_policy_test.cc LIBS ac_cache)
ac_add_test(flat_index_test SOURCES flat_index_test.cc LIBS ac_cache)
ac_add_test(int8_scan_test SOURCES int8_scan_test.cc LIBS ac_cache)
ac_add_test(int8_quantize_test SOURCES int8_quantize_test.cc LIBS ac_cache)
target_include_directories(int8_quantize_test PRIVATE
                           ${PROJECT_SOURCE_DIR}/cache_service/src)
ac_add_test(sqlite_store_test SOURCES sqlite_store_test.cc LIBS ac_cache)
ac_add_test(sqlite_provenance_test SOURCES sqlite_provenance_test.cc LIBS ac_cache)
ac_add_test(sqlite_checksum_test SOURCES sqlite_checksum_test.cc LIBS ac_cache)
ac_add_test(cache_test SOURCES cache_test.cc LIBS ac_cache)
ac_add_test(cache_episodes_test SOURCES cache_episodes_test.cc LIBS ac_cache)
ac_add_test(cache_replica_test SOURCES cache_replica_test.cc LIBS ac_cache)
ac_add_test(cache_provenance_test SOURCES cache_provenance_test.cc LIBS ac_cache)
ac_add_test(key_projection_test SOURCES key_projection_test.cc LIBS ac_engine)
ac_add_test(flow_sampler_test SOURCES flow_sampler_test.cc LIBS ac_engine)
ac_add_test(prompt_template_test SOURCES prompt_template_test.cc LIBS ac_engine)
if(ACTIONCACHE_WITH_TORCH)
  ac_add_test(torchscript_backend_test SOURCES torchscript_backend_test.cc
    LIBS ac_engine_torch ac_cache)
  add_dependencies(torchscript_backend_test test_models)
  target_compile_definitions(torchscript_backend_test PRIVATE
    AC_PYTHON_POLICY="${AC_TEST_MODELS}/python_policy.pt"
    AC_CPP_POLICY="${AC_TEST_MODELS}/cpp_policy.pt"
    AC_CPP_POLICY_RETRAINED="${AC_TEST_MODELS}/cpp_policy_retrained.pt"
    AC_CONTRACT_TWIN="${AC_TEST_MODELS}/contract_twin.pt"
    AC_TEST_MODELS="${AC_TEST_MODELS}")
  ac_add_test(reference_vla_test SOURCES reference_vla_test.cc
    LIBS ac_engine_torch absl::strings absl::str_format)
  add_dependencies(reference_vla_test test_models)
  target_compile_definitions(reference_vla_test PRIVATE
    AC_TEST_MODELS="${AC_TEST_MODELS}")
endif()
ac_add_test(policy_engine_test SOURCES policy_engine_test.cc LIBS ac_engine ac_cache)
if(ACTIONCACHE_BUILD_SERVICES)
  ac_add_test(observation_codec_test SOURCES observation_codec_test.cc
    LIBS ac_policy_grpc)
  ac_add_test(tensor_codec_test SOURCES tensor_codec_test.cc LIBS ac_rpc)
  ac_add_test(server_flags_test SOURCES server_flags_test.cc
    LIBS ac_rpc_flags absl::flags)
endif()
ac_add_test(sim_task_test SOURCES sim_task_test.cc LIBS ac_sim)
ac_add_test(expert_corrector_test SOURCES expert_corrector_test.cc LIBS ac_sim)
ac_add_test(render_test SOURCES render_test.cc LIBS ac_sim)
if(ACTIONCACHE_WITH_TORCH)
  ac_add_test(trainer_test SOURCES trainer_test.cc LIBS ac_trainer ac_corrections
    ac_engine_torch)
  ac_add_test(policy_variants_test SOURCES policy_variants_test.cc
    LIBS ac_trainer ac_corrections ac_engine_torch)
  ac_add_test(trainer_hits_test SOURCES trainer_hits_test.cc LIBS ac_trainer
    ac_corrections ac_engine_torch)
  target_compile_definitions(trainer_hits_test PRIVATE
    AC_DEMO_POLICY="${PROJECT_SOURCE_DIR}/models/demo_policy.pt")
  ac_add_test(corrections_test SOURCES corrections_test.cc LIBS ac_trainer
    ac_corrections ac_engine_torch)
  target_compile_definitions(corrections_test PRIVATE
    AC_DEMO_POLICY="${PROJECT_SOURCE_DIR}/models/demo_policy.pt")
endif()
ac_add_test(trace_replay_test SOURCES trace_replay_test.cc LIBS ac_eval)
ac_add_test(trace_test SOURCES trace_test.cc LIBS ac_eval)
ac_add_test(report_test SOURCES report_test.cc LIBS ac_report)
if(TARGET ac_experiment)
  ac_add_test(reports_test SOURCES reports_test.cc LIBS ac_sample_results)
endif()
