cmake_minimum_required(VERSION 3.25)
project(edac VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# EDAC_NATIVE=ON compiles our own loops for this machine's vector units (AVX-512 here).
# OFF gives a portable x86-64-v3 (AVX2) build. GEMMs go through oneDNN, which picks its
# kernels at run time either way.
option(EDAC_NATIVE "Optimise for the build machine's CPU" ON)
option(EDAC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(EDAC_WERROR "Treat warnings as errors" OFF)

find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED)        # oneDNN's threading runtime; we pin it to 1 thread per worker
find_package(GTest REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(mujoco 2.2 REQUIRED)   # Debian's libmujoco-dev 2.2.2
find_package(HDF5 REQUIRED COMPONENTS C)
find_library(DNNL_LIBRARY NAMES dnnl REQUIRED)
find_path(DNNL_INCLUDE_DIR NAMES oneapi/dnnl/dnnl.h REQUIRED)

set(EDAC_WARNINGS -Wall -Wextra -Wshadow -Wnon-virtual-dtor -Wcast-align -Woverloaded-virtual -Wnull-dereference)
if(EDAC_WERROR)
  list(APPEND EDAC_WARNINGS -Werror)
endif()

if(EDAC_NATIVE)
  set(EDAC_ARCH_FLAGS -march=native)
else()
  set(EDAC_ARCH_FLAGS -march=x86-64-v3)
endif()
# Nothing reads errno after maths calls; without this, sqrt's errno branch blocks vectorisation
# of the optimiser loops.
list(APPEND EDAC_ARCH_FLAGS -fno-math-errno)

if(EDAC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# The three MJCF models, built into the binary (no files to find at run time).
set(EDAC_MODEL_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src/env/models)
file(READ ${EDAC_MODEL_DIR}/half_cheetah.xml HALF_CHEETAH_XML)
file(READ ${EDAC_MODEL_DIR}/hopper.xml HOPPER_XML)
file(READ ${EDAC_MODEL_DIR}/walker2d.xml WALKER2D_XML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  ${EDAC_MODEL_DIR}/half_cheetah.xml ${EDAC_MODEL_DIR}/hopper.xml ${EDAC_MODEL_DIR}/walker2d.xml)
configure_file(${EDAC_MODEL_DIR}/models.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/env_models.cpp @ONLY)

# The presets of `edac train --preset <algorithm>/<task>`, built into the binary.
file(GLOB EDAC_PRESET_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/configs/*/*.yaml)
set(EDAC_PRESET_ENTRIES "")
foreach(preset_file ${EDAC_PRESET_FILES})
  file(RELATIVE_PATH preset_rel ${CMAKE_CURRENT_SOURCE_DIR}/configs ${preset_file})
  string(REGEX REPLACE "\\.yaml$" "" preset_name ${preset_rel})
  file(READ ${preset_file} preset_text)
  string(APPEND EDAC_PRESET_ENTRIES "  {\"${preset_name}\", R\"edacpreset(${preset_text})edacpreset\"},\n")
endforeach()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${EDAC_PRESET_FILES})
configure_file(src/train/presets.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/presets.cpp @ONLY)

find_package(yaml-cpp REQUIRED)    # Debian's libyaml-cpp-dev 0.7
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)   # Debian's libcpp-httplib-dev 0.11: the dashboard
find_package(OpenGL REQUIRED COMPONENTS EGL)   # libegl-dev: edac render's headless context

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# edac/version.h: the version macros of the public headers.
configure_file(include/edac/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/include/edac/version.h @ONLY)

# The policy library (edac::policy, include/edac/policy.h): load an actor file and act. A
# self-contained static archive (position-independent, so it can also go into a shared
# object) whose only link dependencies are oneDNN and OpenMP, through nn/gemm: no MuJoCo,
# HDF5 or yaml-cpp. The engine links it rather than compiling these sources again.
add_library(edac_policy STATIC
  src/core/error.cpp
  src/core/rng.cpp
  src/core/temporary_files.cpp
  src/nn/gemm.cpp
  src/nn/mlp.cpp
  src/nn/actor.cpp
  src/io/safetensors.cpp
  src/policy/actor_file.cpp
  src/policy/policy.cpp
)
add_library(edac::policy ALIAS edac_policy)
set_target_properties(edac_policy PROPERTIES EXPORT_NAME policy POSITION_INDEPENDENT_CODE ON)
# The public header needs C++20 (std::span): an outside project linking edac::policy gets it.
target_compile_features(edac_policy PUBLIC cxx_std_20)
target_include_directories(edac_policy PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(edac_policy PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${DNNL_INCLUDE_DIR})
target_compile_options(edac_policy PRIVATE ${EDAC_WARNINGS} ${EDAC_ARCH_FLAGS})
# oneDNN is a plain find_library here; installed, edacConfig.cmake finds it again as edac::dnnl.
# nlohmann_json is header-only and used inside safetensors.cpp only.
target_link_libraries(edac_policy PRIVATE
  $<BUILD_INTERFACE:${DNNL_LIBRARY}> $<INSTALL_INTERFACE:edac::dnnl>
  OpenMP::OpenMP_CXX Threads::Threads $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)

# The engine: every layer below the command line (the policy library's sources included, via edac_policy).
add_library(edac_engine STATIC
  src/core/thread_pool.cpp
  src/core/data_file.cpp
  src/core/memory_limit.cpp
  src/nn/critic_ensemble.cpp
  src/nn/adam.cpp
  src/algo/reduction.cpp
  src/algo/learner_settings.cpp
  src/algo/registry.cpp
  src/algo/sac_n.cpp
  src/algo/sac_n_learner.cpp
  src/algo/bc.cpp
  src/algo/cql.cpp
  src/data/d4rl.cpp
  src/data/hdf5_support.cpp
  src/data/hdf5_reader.cpp
  src/data/hdf5_storage_checks.cpp
  src/data/transitions.cpp
  src/data/minari.cpp
  src/data/dataset.cpp
  src/data/published.cpp
  src/data/published_scores.cpp
  src/env/environment.cpp
  src/env/half_cheetah.cpp
  src/env/hopper.cpp
  src/env/walker2d.cpp
  src/env/registry.cpp
  src/env/rollout.cpp
  src/env/public_env.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/generated/env_models.cpp
  src/io/run_lock.cpp
  src/io/state_file.cpp
  src/train/config.cpp
  src/train/corl_keys.cpp
  src/train/value_parse.cpp
  src/train/presets.cpp
  src/train/dataset.cpp
  src/train/checkpoint.cpp
  src/train/progress.cpp
  src/train/train.cpp
  src/train/resolve.cpp
  src/train/run_status.cpp
  src/io/tensorboard.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/generated/presets.cpp
  src/collect/rows.cpp
  src/collect/online_sac.cpp
  src/collect/d4rl_policy.cpp
  src/collect/datasets.cpp
  src/collect/select.cpp
  src/eval/actor_policy.cpp
  src/policy/act_server.cpp
  src/dashboard/run_index.cpp
  src/dashboard/curves.cpp
  src/dashboard/run_files.cpp
  src/dashboard/api.cpp
  src/dashboard/figure.cpp
  src/dashboard/pose.cpp
  src/dashboard/rollout_view.cpp
  src/dashboard/checkpoint_critics.cpp
  src/dashboard/critics_panel.cpp
  src/dashboard/reports.cpp
  src/bench/update_bench.cpp
  src/bench/env_bench.cpp
  src/bench/data_bench.cpp
  src/bench/gemm_bench.cpp
  src/sweep/spec.cpp
  src/sweep/cell_filter.cpp
  src/sweep/sweep_dir.cpp
  src/sweep/local.cpp
  src/sweep/slurm.cpp
  src/sweep/status.cpp
  src/sweep/report.cpp
  src/sweep/figure_data.cpp
  src/sweep/report_cells.cpp
)
target_include_directories(edac_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_include_directories(edac_engine SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
target_compile_options(edac_engine PRIVATE ${EDAC_WARNINGS} ${EDAC_ARCH_FLAGS})
target_link_libraries(edac_engine PUBLIC edac_policy ${HDF5_C_LIBRARIES} mujoco::mujoco OpenMP::OpenMP_CXX Threads::Threads nlohmann_json::nlohmann_json yaml-cpp)
target_compile_definitions(edac_engine PUBLIC EDAC_VERSION="${PROJECT_VERSION}")
# Where edac::data_file looks for the shipped files: the install's share dir relative to the
# executable, then this source tree (for the build tree).
file(RELATIVE_PATH EDAC_BIN_TO_DATA ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR} ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/edac)
set_property(SOURCE src/core/data_file.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  EDAC_BIN_TO_DATA="${EDAC_BIN_TO_DATA}" EDAC_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

add_executable(edac src/cli/main.cpp src/cli/common.cpp src/cli/stop_signals.cpp src/cli/bench_commands.cpp
  src/cli/env_commands.cpp src/cli/dataset_commands.cpp src/cli/collect_commands.cpp src/cli/train_commands.cpp
  src/cli/policy_commands.cpp src/cli/dashboard_commands.cpp src/dashboard/server.cpp src/dashboard/rollout_video.cpp
  src/render/video_writer.cpp src/render/episode_video.cpp src/cli/sweep_commands.cpp)
target_compile_options(edac PRIVATE ${EDAC_WARNINGS} ${EDAC_ARCH_FLAGS})
target_link_libraries(edac PRIVATE edac_engine CLI11::CLI11 PkgConfig::HTTPLIB OpenGL::EGL)

# One frame of an env's state from MuJoCo's renderer on a headless EGL context: edac render's
# videos and the Python env's render() (python/), which links it too.
add_library(edac_render STATIC src/render/gl_context.cpp src/render/frame_renderer.cpp)
set_target_properties(edac_render PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(edac_render PRIVATE ${EDAC_WARNINGS} ${EDAC_ARCH_FLAGS})
target_link_libraries(edac_render PUBLIC edac_engine OpenGL::EGL)
target_link_libraries(edac PRIVATE edac_render)

# An application embedding a trained policy through the public API (edac/policy.h, edac/env.h).
add_executable(run_policy examples/run_policy.cpp)
target_compile_options(run_policy PRIVATE ${EDAC_WARNINGS} ${EDAC_ARCH_FLAGS})
target_link_libraries(run_policy PRIVATE edac_engine)

# cmake --install: the edac binary, edac::policy with its headers and CMake package, the
# shipped behaviour policies (found by edac::data_file from <prefix>/share/edac).
install(TARGETS edac RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS edac_policy EXPORT edacTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES include/edac/policy.h ${CMAKE_CURRENT_BINARY_DIR}/generated/include/edac/version.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/edac)
install(DIRECTORY policies/ DESTINATION ${CMAKE_INSTALL_DATADIR}/edac/policies)
install(DIRECTORY data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/edac/data)
# The dashboard's page and edac plot's renderer (found by edac::data_file as web/...).
install(DIRECTORY web/public/ DESTINATION ${CMAKE_INSTALL_DATADIR}/edac/web/public)
install(DIRECTORY web/dist/ DESTINATION ${CMAKE_INSTALL_DATADIR}/edac/web/dist)
set(EDAC_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/edac)
install(EXPORT edacTargets NAMESPACE edac:: DESTINATION ${EDAC_CMAKE_DIR})
configure_package_config_file(cmake/edacConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/edacConfig.cmake
  INSTALL_DESTINATION ${EDAC_CMAKE_DIR} PATH_VARS CMAKE_INSTALL_DATADIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/edacConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/edacConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/edacConfigVersion.cmake
  DESTINATION ${EDAC_CMAKE_DIR})

enable_testing()
add_executable(edac_tests
  tests/test_main.cpp
  tests/test_rng.cpp
  tests/test_kernels.cpp
  tests/test_gradients.cpp
  tests/test_reduction.cpp
  tests/test_learning.cpp
  tests/test_determinism.cpp
  tests/test_bad_input.cpp
  tests/test_env.cpp
  tests/test_data.cpp
  tests/test_data_hardening.cpp
  tests/test_collect.cpp
  tests/test_policy_api.cpp
  tests/test_train.cpp
  tests/test_run_status.cpp
  tests/test_bf16.cpp
  tests/test_registry.cpp
  tests/test_act_process.cpp
  tests/test_act_hardening.cpp
  tests/test_safetensors_hardening.cpp
  tests/test_sweep.cpp
  tests/test_report.cpp
  tests/test_thread_pool.cpp
)
target_compile_options(edac_tests PRIVATE ${EDAC_WARNINGS} ${EDAC_ARCH_FLAGS})
target_link_libraries(edac_tests PRIVATE edac_engine GTest::gtest)
# tests/test_act_process.cpp runs the edac command itself.
target_compile_definitions(edac_tests PRIVATE EDAC_BINARY="$<TARGET_FILE:edac>")
add_dependencies(edac_tests edac)
include(GoogleTest)
gtest_discover_tests(edac_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# Heap allocations per update, counted by a malloc replaced in the test program itself; AddressSanitizer
# replaces malloc too, so the sanitizer build leaves this one test out (docs/testing.md).
if(NOT EDAC_SANITIZE)
  add_executable(edac_allocation_tests tests/test_allocations.cpp tests/test_main.cpp)
  target_compile_options(edac_allocation_tests PRIVATE ${EDAC_WARNINGS} ${EDAC_ARCH_FLAGS})
  target_link_libraries(edac_allocation_tests PRIVATE edac_engine GTest::gtest)
  gtest_discover_tests(edac_allocation_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
else()
  message(STATUS "EDAC_SANITIZE: the allocation-counting test (tests/test_allocations.cpp) is not built")
endif()

# The command line itself, exercised as a user would run it.
add_test(NAME cli_bench_update_json COMMAND ${CMAKE_COMMAND}
  -DEDAC=$<TARGET_FILE:edac> -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli_bench_update.cmake)
add_test(NAME cli_env COMMAND ${CMAKE_COMMAND}
  -DEDAC=$<TARGET_FILE:edac> -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli_env.cmake)
add_test(NAME cli_dataset COMMAND ${CMAKE_COMMAND}
  -DEDAC=$<TARGET_FILE:edac> -DEDAC_TESTS=$<TARGET_FILE:edac_tests> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_dataset
  -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli_dataset.cmake)
add_test(NAME cli_bad_flag COMMAND ${CMAKE_COMMAND}
  -DEDAC=$<TARGET_FILE:edac> -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli_bad_flag.cmake)
add_test(NAME cli_train COMMAND ${CMAKE_COMMAND}
  -DEDAC=$<TARGET_FILE:edac> -DREPO=${CMAKE_CURRENT_SOURCE_DIR} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_train
  -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/cli_train.cmake)
# Stopped by SIGKILL / SIGINT / SIGTERM at random moments and resumed: bit-identical to an
# uninterrupted run, for every learner.
foreach(algorithm edac sac-n cql bc)
  add_test(NAME train_resume_${algorithm} COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/train_resume_test.py
    $<TARGET_FILE:edac> ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/train_resume ${algorithm})
endforeach()
add_test(NAME train_signals COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/train_signal_test.py
  $<TARGET_FILE:edac> ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/train_signals)
# cmake --install into a temporary prefix: an outside CMake project built on find_package(edac)
# runs a shipped policy without MuJoCo, HDF5 or yaml-cpp; the installed edac runs the main
# job's steps (collect with the default policy, train, eval) from an empty directory.
add_test(NAME install_and_use COMMAND /bin/bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/install_test.sh
  ${CMAKE_COMMAND} ${CMAKE_CURRENT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CXX_COMPILER} ${CMAKE_GENERATOR}
  $<BOOL:${EDAC_SANITIZE}>)
set_tests_properties(install_and_use PROPERTIES TIMEOUT 300)
# Every byte of checkpoints and collect states checked: edits refused with nothing changed,
# older formats resuming exactly, unrecordable paths refused, --overwrite by name.
add_test(NAME state_integrity COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/state_integrity_test.py
  $<TARGET_FILE:edac> ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/state_integrity)
# Structured fuzzing of every input kind through the edac command (tests/fuzz/fuzz.py): a few
# hundred seeded cases per kind, the seed printed, the corpus of past crashers replayed first.
foreach(kind hdf5 yaml checkpoint actor act sweep)
  add_test(NAME fuzz_${kind} COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz/fuzz.py
    $<TARGET_FILE:edac> ${CMAKE_CURRENT_BINARY_DIR}/fuzz_${kind} --kinds ${kind} --cases 300)
  set_tests_properties(fuzz_${kind} PROPERTIES TIMEOUT 1200)
endforeach()
# edac collect train stopped at random moments and resumed, or extended: the same bytes.
add_test(NAME collect_resume COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/collect_resume_test.py
  $<TARGET_FILE:edac> ${CMAKE_CURRENT_BINARY_DIR}/collect_resume)
# The dashboard (tests/dashboard/): its server as browsers meet it (traversal, 50 clients for
# 10 s, half-written lines, 400s, a port in use, nothing written), edac plot's files, the page in
# Debian's Chromium through Playwright (screenshots in build/dashboard-screenshots/), and the
# committed bundle (web/dist/) being what web/package-lock.json builds.
add_test(NAME dashboard_server COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/dashboard/server_test.py
  $<TARGET_FILE:edac> ${CMAKE_CURRENT_BINARY_DIR}/dashboard_server)
add_test(NAME dashboard_plot COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/dashboard/plot_test.py
  $<TARGET_FILE:edac> ${CMAKE_CURRENT_BINARY_DIR}/dashboard_plot)
add_test(NAME dashboard_browser COMMAND node ${CMAKE_CURRENT_SOURCE_DIR}/tests/dashboard/browser_test.mjs
  $<TARGET_FILE:edac> ${CMAKE_CURRENT_BINARY_DIR}/dashboard_browser ${CMAKE_CURRENT_BINARY_DIR}/dashboard-screenshots)
add_test(NAME dashboard_bundle_current COMMAND /bin/sh -c
  "node build.mjs '${CMAKE_CURRENT_BINARY_DIR}/web-dist' && cmp dist/dashboard.js '${CMAKE_CURRENT_BINARY_DIR}/web-dist/dashboard.js' && cmp dist/plot.mjs '${CMAKE_CURRENT_BINARY_DIR}/web-dist/plot.mjs'"
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/web)
# edac render: MuJoCo's renderer on Mesa's surfaceless EGL, ffmpeg; ffprobe counts the frames.
add_test(NAME dashboard_video COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/dashboard/video_test.py
  $<TARGET_FILE:edac> ${CMAKE_CURRENT_BINARY_DIR}/dashboard_video)
add_test(NAME render_video COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/dashboard/render_test.py
  $<TARGET_FILE:edac> ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/render_video)
set_tests_properties(dashboard_server dashboard_plot dashboard_browser dashboard_bundle_current dashboard_video render_video PROPERTIES TIMEOUT 120)

# The Python module `edac` (python/, docs/python.md): built when pybind11 and NumPy are found.
option(EDAC_PYTHON "Build the Python module edac (pybind11-dev, python3-dev, python3-numpy)" ON)
if(EDAC_PYTHON)
  add_subdirectory(python)
endif()
# edac sweep on a one-node Slurm cluster (scripts/slurm_cluster.sh, started and stopped by the
# test; Slurm's packages installed by scripts/setup.sh --slurm when missing): a job array of 4
# runs, one requeued mid-run, bit-identical to the local backend; re-submission submits nothing.
add_test(NAME sweep_slurm COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/sweep_slurm_test.py
  $<TARGET_FILE:edac> ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/sweep_slurm)
set_tests_properties(sweep_slurm PROPERTIES TIMEOUT 400)
# edac sweep --backend local: bad sweep files refused before writing, Ctrl-C / cancel and resume
# bit-identical, edac report's numbers; and every shipped sweep file under sweeps/ validates.
add_test(NAME sweep_local COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/sweep_local_test.py
  $<TARGET_FILE:edac> ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/sweep_local)
add_test(NAME sweep_files COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/sweep_files_test.py
  $<TARGET_FILE:edac> ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/sweep_files)
# The Slurm backend against stand-in sinfo / squeue / sbatch / scontrol: limits and sbatch
# failures refused before writing, the batch script's lines, TERM near the time limit requeues.
add_test(NAME sweep_slurm_task COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/sweep_task_test.py
  $<TARGET_FILE:edac> ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/sweep_slurm_task)
