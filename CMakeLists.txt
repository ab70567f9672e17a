cmake_minimum_required(VERSION 3.18)
project(actioncache VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# The engine (model backend, projection, sampler) builds without gRPC so it
# can be compiled on its own against another LibTorch; the services need it.
option(ACTIONCACHE_BUILD_SERVICES "Build the gRPC services, client and CLI" ON)
option(ACTIONCACHE_BUILD_TESTS "Build the tests" ON)
option(ACTIONCACHE_BUILD_BENCH "Build the benchmarks" ON)
option(ACTIONCACHE_WITH_TORCH "Build the LibTorch model backend" ON)
option(ACTIONCACHE_BUILD_FUZZERS "Build the libFuzzer targets (clang)" OFF)
# The store's crash points (cache_service/src/crash_points.h): on in
# builds with tests, where the crash tests need them; off in the images.
option(ACTIONCACHE_CRASH_POINTS "Compile the store's crash points"
       ${ACTIONCACHE_BUILD_TESTS})

add_compile_options(-Wall -Wextra)

# The TSan job builds Abseil from its Debian source (scripts/sanitize.sh):
# Debian's libabsl is not instrumented, so TSan cannot see absl::Mutex
# order threads and would report every guarded access as a race.
set(ACTIONCACHE_ABSL_SOURCE "" CACHE PATH
    "Build Abseil from this source tree instead of the installed one")
if(ACTIONCACHE_ABSL_SOURCE)
  set(ABSL_PROPAGATE_CXX_STD ON)
  add_subdirectory(${ACTIONCACHE_ABSL_SOURCE} abseil EXCLUDE_FROM_ALL)
else()
  find_package(absl REQUIRED)
endif()
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
find_package(ZLIB REQUIRED)  # the store's entry checksums (crc32)
# Optional: instruction tokenizers for models that read token ids.
pkg_check_modules(SENTENCEPIECE IMPORTED_TARGET sentencepiece)
find_package(spdlog REQUIRED)
# The simulator's geometry (libeigen3-dev; headers only). An engine-only
# build (no services, no tests, e.g. on a GPU machine) may go without it,
# and then without the simulator.
if(ACTIONCACHE_BUILD_SERVICES OR ACTIONCACHE_BUILD_TESTS)
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)
else()
  find_package(Eigen3 3.4 QUIET NO_MODULE)
endif()
# The cache service's allocator: tcmalloc (libgoogle-perftools-dev), where
# installed; glibc's malloc is about 8% of its CPU under load. Off in the
# sanitizer and fuzz builds, which bring allocators of their own.
option(ACTIONCACHE_TCMALLOC "Link the cache service against tcmalloc" ON)
if(ACTIONCACHE_TCMALLOC)
  pkg_check_modules(TCMALLOC IMPORTED_TARGET libtcmalloc_minimal)
endif()

if(ACTIONCACHE_WITH_TORCH)
  # Point CMAKE_PREFIX_PATH (or Torch_DIR) at another LibTorch, e.g. the
  # CUDA one under a PyTorch install, to build against it (README,
  # "Building against another LibTorch").
  find_package(Torch REQUIRED)
  if(TORCH_CXX_FLAGS MATCHES "_GLIBCXX_USE_CXX11_ABI=0")
    message(FATAL_ERROR
      "LibTorch ${Torch_VERSION} at ${Torch_DIR} uses the pre-C++11 "
      "std::string ABI (_GLIBCXX_USE_CXX11_ABI=0, as PyTorch's Linux wheels "
      "before 2.7 and LibTorch's pre-cxx11 archives do). Debian's Abseil, "
      "spdlog, gRPC and protobuf use the C++11 ABI, so nothing here links "
      "against it. Use a LibTorch with the C++11 ABI: Debian's, a PyTorch "
      "2.7 or later wheel, or the cxx11-abi LibTorch archive.")
  endif()
endif()

if(ACTIONCACHE_BUILD_SERVICES)
  find_package(Protobuf REQUIRED)
  find_package(gRPC CONFIG REQUIRED)
  find_package(prometheus-cpp CONFIG REQUIRED)  # prometheus-cpp-dev
endif()

if(ACTIONCACHE_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  include(GoogleTest)
endif()

add_subdirectory(common)
add_subdirectory(cache_service)
if(ACTIONCACHE_BUILD_SERVICES)
  add_subdirectory(proto)
  add_subdirectory(client)
endif()
add_subdirectory(server)
if(Eigen3_FOUND)
  add_subdirectory(sim)
else()
  message(STATUS "Eigen not found: the simulator is not built")
endif()
if(ACTIONCACHE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(ACTIONCACHE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(ACTIONCACHE_BUILD_FUZZERS AND ACTIONCACHE_BUILD_SERVICES)
  add_subdirectory(fuzz)
endif()
