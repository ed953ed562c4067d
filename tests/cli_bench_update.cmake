include(${CMAKE_CURRENT_LIST_DIR}/cli_common.cmake)
# `edac bench update --json` prints one JSON object with the documented keys and sane values.
execute_process(COMMAND ${EDAC} bench update --num-critics 3 --eta 1 --batch 16 --hidden 32,32
                        --obs-dim 5 --act-dim 2 --threads 2 --seconds 0.3 --json
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "edac bench update failed (${rc}): ${err}")
endif()
expect_json_positive("${out}" updates_per_s gflops_per_s peak_rss_mb gflop_per_update)
expect_json_values("${out}" "threads=2")

# `edac bench gemm --json`: the GEMM rate of edac's kernels, with the documented keys.
execute_process(COMMAND ${EDAC} bench gemm --m 64 --n 32 --k 48 --trans-a --threads 2 --seconds 0.2 --json
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "edac bench gemm failed (${rc}): ${err}")
endif()
expect_json_positive("${out}" gflops_per_s per_thread_gflops_per_s gemms)
expect_json_values("${out}" "threads=2" "m=64" "k=48")

# `edac bench update --algorithm cql`: any learner, with its FLOP model.
execute_process(COMMAND ${EDAC} bench update --algorithm cql --batch 16 --hidden 32,32 --obs-dim 5 --act-dim 2
                        --threads 1 --seconds 0.3 --json
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "edac bench update --algorithm cql failed (${rc}): ${err}")
endif()
expect_json_positive("${out}" updates_per_s gflops_per_s gflop_per_update)
