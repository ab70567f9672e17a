# ac_add_test(NAME SOURCES... LIBS ...): one GoogleTest binary, linked
# against the libraries it tests (never recompiling their sources).
function(ac_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  if(NOT T_LABELS)
    set(T_LABELS unit)
  endif()
  gtest_discover_tests(${name} PROPERTIES LABELS "${T_LABELS}"
                       DISCOVERY_TIMEOUT 60)
endfunction()

if(ACTIONCACHE_WITH_TORCH)
  add_subdirectory(models)
  # pytest over the Python export path (tests/python), with Debian's
  # python3-torch and python3-pytest.
  # The client's tests start the real binaries (AC_BUILD_DIR); its
  # protobuf modules are generated into build/python.
  execute_process(COMMAND ${AC_SYSTEM_PYTHON} -c "import pytest, torch, grpc"
                  RESULT_VARIABLE AC_NO_PYTEST OUTPUT_QUIET ERROR_QUIET)
  if(AC_NO_PYTEST EQUAL 0)
    add_test(NAME python_test
             COMMAND ${AC_SYSTEM_PYTHON} -m pytest -q -p no:cacheprovider
                     ${CMAKE_CURRENT_SOURCE_DIR}/python)
    set_tests_properties(python_test PROPERTIES LABELS integration
      ENVIRONMENT "AC_BUILD_DIR=${PROJECT_BINARY_DIR};PYTHONPATH=${PROJECT_SOURCE_DIR}/client/python:${PROJECT_BINARY_DIR}/python")
  else()
    message(STATUS "pytest or torch missing for ${AC_SYSTEM_PYTHON}: "
                   "no Python tests")
  endif()
endif()
add_subdirectory(unit)
if(ACTIONCACHE_BUILD_SERVICES)
  add_subdirectory(support)
  add_subdirectory(integration)
endif()

# The compose files parse (Debian's docker-compose; no Docker engine runs).
find_program(AC_DOCKER_COMPOSE docker-compose)
if(AC_DOCKER_COMPOSE)
  add_test(NAME compose_config_test
           COMMAND ${AC_DOCKER_COMPOSE} -f docker-compose.yml
                   -f docker-compose.gpu.yml config -q
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(compose_config_test PROPERTIES LABELS unit)
  # The compose file's services run natively with its commands and ports
  # (scripts/compose_native.py): the fleet's two episodes end to end, and
  # Prometheus (Debian's) scraping both services. The compose ports are
  # fixed, so it runs alone.
  if(ACTIONCACHE_BUILD_SERVICES AND ACTIONCACHE_WITH_TORCH)
    add_test(NAME compose_native_test
             COMMAND ${AC_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/compose_native.py
                     --build_dir=${PROJECT_BINARY_DIR}
                     --work_dir=${CMAKE_CURRENT_BINARY_DIR}/compose_native
                     -- --robots=2 --episodes=2)
    set_tests_properties(compose_native_test PROPERTIES LABELS integration
                         RUN_SERIAL TRUE TIMEOUT 300)
  endif()
endif()

# Every flag the Kubernetes overlays (kubectl kustomize, offline) and the
# compose file pass to a binary exists in its --helpfull.
find_program(AC_KUBECTL kubectl)
if(AC_KUBECTL AND AC_DOCKER_COMPOSE AND ACTIONCACHE_BUILD_SERVICES AND
   ACTIONCACHE_WITH_TORCH)
  add_test(NAME deploy_flags_test
           COMMAND ${AC_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/check_flags.py
                   --build_dir=${PROJECT_BINARY_DIR})
  set_tests_properties(deploy_flags_test PROPERTIES LABELS unit)
endif()

# The one committed model file matches its note and recipe in
# models/README.md (scripts/check_models.py).
find_program(AC_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
add_test(NAME models_check_test
         COMMAND ${AC_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/check_models.py
                 --repo=${PROJECT_SOURCE_DIR})
set_tests_properties(models_check_test PROPERTIES LABELS unit)

# docs/CONFIGURATION.md lists every flag of every binary with the default
# and help its --helpfull gives (scripts/flag_docs.py --write regenerates).
if(ACTIONCACHE_BUILD_SERVICES AND ACTIONCACHE_WITH_TORCH)
  add_test(NAME configuration_doc_test
           COMMAND ${AC_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/flag_docs.py
                   --check --build_dir=${PROJECT_BINARY_DIR})
  set_tests_properties(configuration_doc_test PROPERTIES LABELS unit)
endif()
