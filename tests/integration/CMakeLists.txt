# Integration tests: the real binaries on 127.0.0.1, driven over gRPC.
add_library(ac_cache_service_process cache_service_process.cc)
target_link_libraries(ac_cache_service_process PUBLIC ac_client ac_test_support)
target_compile_definitions(ac_cache_service_process PRIVATE
  AC_CACHE_SERVICE_BIN="$<TARGET_FILE:cache_service>")
add_dependencies(ac_cache_service_process cache_service)

ac_add_test(cache_service_integration_test
  SOURCES cache_service_integration_test.cc
  LIBS ac_cache_service_process ac_client LABELS integration)
ac_add_test(near_cache_integration_test
  SOURCES near_cache_integration_test.cc
  LIBS ac_cache_service_process ac_client LABELS integration)
ac_add_test(cache_service_crash_test
  SOURCES cache_service_crash_test.cc crash_history.cc
  LIBS ac_cache_service_process ac_client LABELS integration)
ac_add_test(cache_service_maintenance_crash_test
  SOURCES cache_service_maintenance_crash_test.cc crash_history.cc
  LIBS ac_cache_service_process ac_client LABELS integration)

# Test-only copy of the reflection protocol, in a binary that does not link
# gRPC's reflection library (whose descriptors would clash with it).
get_target_property(AC_GRPC_CPP_PLUGIN gRPC::grpc_cpp_plugin LOCATION)
set(AC_REFLECTION_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${AC_REFLECTION_OUT})
set(AC_REFLECTION_BASE ${AC_REFLECTION_OUT}/grpc/reflection/v1alpha/reflection)
add_custom_command(
  OUTPUT ${AC_REFLECTION_BASE}.pb.cc ${AC_REFLECTION_BASE}.pb.h
         ${AC_REFLECTION_BASE}.grpc.pb.cc ${AC_REFLECTION_BASE}.grpc.pb.h
  COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR}/proto
    --cpp_out=${AC_REFLECTION_OUT} --grpc_out=${AC_REFLECTION_OUT}
    --plugin=protoc-gen-grpc=${AC_GRPC_CPP_PLUGIN}
    grpc/reflection/v1alpha/reflection.proto
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/proto/grpc/reflection/v1alpha/reflection.proto)
add_library(ac_test_reflection_proto
  ${AC_REFLECTION_BASE}.pb.cc ${AC_REFLECTION_BASE}.grpc.pb.cc)
target_include_directories(ac_test_reflection_proto PUBLIC ${AC_REFLECTION_OUT})
target_link_libraries(ac_test_reflection_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
target_compile_options(ac_test_reflection_proto PRIVATE -w)

ac_add_test(server_surface_test SOURCES server_surface_test.cc
  LIBS ac_test_reflection_proto ac_proto ac_test_support LABELS integration)
target_compile_definitions(server_surface_test PRIVATE
  AC_CACHE_SERVICE_BIN="$<TARGET_FILE:cache_service>")
add_dependencies(server_surface_test cache_service)

ac_add_test(cache_service_impl_test SOURCES cache_service_impl_test.cc
  LIBS ac_cache_grpc ac_client ac_rpc LABELS integration)

# ac_add_policy_server_test(NAME): a test of policy_server replicas serving
# the Python test policy on a cache_service (NAME.cc).
function(ac_add_policy_server_test name)
  ac_add_test(${name} SOURCES ${name}.cc
    LIBS ac_cache_service_process ac_client ${ARGN} LABELS integration)
  add_dependencies(${name} policy_server cache_service test_models)
  target_compile_definitions(${name} PRIVATE
    AC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    AC_CACHE_SERVICE_BIN="$<TARGET_FILE:cache_service>"
    AC_POLICY_SERVER_BIN="$<TARGET_FILE:policy_server>"
    AC_PYTHON_POLICY="${AC_TEST_MODELS}/python_policy.pt"
    AC_TEST_MODELS="${AC_TEST_MODELS}")
endfunction()

if(ACTIONCACHE_WITH_TORCH)
  ac_add_policy_server_test(policy_server_integration_test ac_policy_grpc)
  ac_add_policy_server_test(replicas_integration_test)
  ac_add_policy_server_test(replica_crash_test)
  ac_add_policy_server_test(auth_integration_test ac_rpc)
  ac_add_policy_server_test(reference_vla_integration_test)
  ac_add_policy_server_test(metrics_integration_test)
  # cpp-httplib (libcpp-httplib-dev) as the scraper.
  target_link_libraries(metrics_integration_test PRIVATE PkgConfig::HTTPLIB)
endif()

if(ACTIONCACHE_WITH_TORCH)
  ac_add_test(fleet_integration_test SOURCES fleet_integration_test.cc
    LIBS ac_cache_service_process ac_fleet ac_trainer LABELS integration)
  add_dependencies(fleet_integration_test policy_server)
  target_compile_definitions(fleet_integration_test PRIVATE
    AC_POLICY_SERVER_BIN="$<TARGET_FILE:policy_server>")
endif()

if(TARGET evaluate)
  ac_add_test(experiment_integration_test SOURCES experiment_integration_test.cc
    LIBS ac_experiment ac_trainer ac_test_support LABELS integration)
  add_dependencies(experiment_integration_test cache_service policy_server)
  target_compile_definitions(experiment_integration_test PRIVATE
    AC_BUILD_DIR="${CMAKE_BINARY_DIR}")
endif()
