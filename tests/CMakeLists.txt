find_package(GTest REQUIRED)
include(GoogleTest)

# Real frames for integration tests (docs/dataset-format.md); tests skip visibly without them, and fail
# when CI=true (tests/common/test_data.h).
set(SEMFUSE_TEST_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Real test data")

add_library(semfuse_test_common STATIC common/test_data.cpp)
target_include_directories(semfuse_test_common PUBLIC ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(semfuse_test_common PUBLIC semfuse_core GTest::gtest)
target_compile_definitions(semfuse_test_common PUBLIC
  SEMFUSE_TEST_DATA_DIR="${SEMFUSE_TEST_DATA_DIR}"
  SEMFUSE_CLI_PATH="$<TARGET_FILE:semfuse>"
  SEMFUSE_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples"
  SEMFUSE_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")

# One test executable per module: tests/<module>/*_test.cpp.
function(semfuse_module_tests module)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp)
  if(NOT srcs)
    return()
  endif()
  add_executable(${module}_tests ${srcs})
  target_link_libraries(${module}_tests PRIVATE semfuse_test_common GTest::gtest_main ${ARGN})
  gtest_discover_tests(${module}_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

semfuse_module_tests(core semfuse_core)
semfuse_module_tests(io semfuse_io ${OpenCV_LIBS} ZLIB::ZLIB PkgConfig::LIBZIP)
# Writes an archive of small arrays; the io tests run it in many processes (tests/io/npz_test.cpp).
add_executable(npz_probe io/npz_probe_main.cpp)
target_include_directories(npz_probe PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(npz_probe PRIVATE semfuse_io)
add_dependencies(io_tests npz_probe)
target_compile_definitions(io_tests PRIVATE SEMFUSE_NPZ_PROBE_PATH="$<TARGET_FILE:npz_probe>")
semfuse_module_tests(fusion semfuse_fusion semfuse_io)
semfuse_module_tests(mesh semfuse_mesh semfuse_io)
semfuse_module_tests(viz semfuse_viz)
semfuse_module_tests(eval semfuse_eval)
semfuse_module_tests(sim semfuse_sim ${OpenCV_LIBS})
semfuse_module_tests(nn semfuse_nn ${TORCH_LIBRARIES})
semfuse_module_tests(pipeline semfuse_pipeline ${OpenCV_LIBS})
semfuse_module_tests(learned semfuse_learned ${OpenCV_LIBS})
# End-to-end tests drive the semfuse binary.
semfuse_module_tests(apps semfuse_io semfuse_mesh semfuse_eval semfuse_sim)
if(TARGET apps_tests)
  add_dependencies(apps_tests semfuse)
endif()

# Layering: LibTorch headers only in src/nn, tests/nn and bench_nn; src/nn includes no module
# but core; the verbs include no torch header (docs/architecture.md).
add_test(NAME layering COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layering_test.sh ${PROJECT_SOURCE_DIR})
add_test(NAME report_browser COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report_browser_test.sh $<TARGET_FILE:semfuse>)
set_tests_properties(report_browser PROPERTIES SKIP_RETURN_CODE 77)
# The quick profile of each experiment (experiments/): it runs and its table has every row.
add_test(NAME experiment_kinect_noisy_kinect_quick
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/experiment_quick_test.sh $<TARGET_FILE:semfuse>
                 ${PROJECT_SOURCE_DIR}/experiments/kinect_noisy_kinect.sh
                 input standard inverse-variance inverse-depth learned standard-kinect-only)
add_test(NAME experiment_kinect_stereo_sgbm_quick
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/experiment_quick_test.sh $<TARGET_FILE:semfuse>
                 ${PROJECT_SOURCE_DIR}/experiments/kinect_stereo_sgbm.sh
                 stereo-input stereo-standard stereo-inverse-variance stereo-learned stereo-learned-prior)
add_test(NAME experiment_view_density_quick
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/experiment_quick_test.sh $<TARGET_FILE:semfuse>
                 ${PROJECT_SOURCE_DIR}/experiments/view_density.sh
                 input standard learned standard-kinect-only stereo-input stereo-standard
                 stereo-inverse-variance stereo-learned)
add_test(NAME experiment_suncg_ablation_quick
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/experiment_quick_test.sh $<TARGET_FILE:semfuse>
                 ${PROJECT_SOURCE_DIR}/experiments/suncg_ablation.sh
                 stereo kinect half half-d half-dg full full-inverse-variance full-inverse-depth full-dg perfect)
add_test(NAME experiment_stereo_expert_quick
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/experiment_quick_test.sh $<TARGET_FILE:semfuse>
                 ${PROJECT_SOURCE_DIR}/experiments/stereo_expert.sh
                 sgbm bm stereo-net mono abc abc-inverse-variance abc-inverse-depth abc-d abc-dg abc-dgn abcd-dg)
add_test(NAME experiment_two_resolutions_quick
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/experiment_quick_test.sh $<TARGET_FILE:semfuse>
                 ${PROJECT_SOURCE_DIR}/experiments/two_resolutions.sh
                 input scanner camera standard inverse-variance inverse-depth learned)
add_test(NAME experiment_seven_scenes_noisy_quick
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/experiment_quick_test.sh $<TARGET_FILE:semfuse>
                 ${PROJECT_SOURCE_DIR}/experiments/seven_scenes_noisy.sh
                 input standard inverse-variance inverse-depth learned)
# One scene (the real frames); skipped without ../shared/data outside CI.
set_tests_properties(experiment_seven_scenes_noisy_quick PROPERTIES SKIP_RETURN_CODE 77
                     ENVIRONMENT "ROOMS=1;SEVEN_SCENES=${SEMFUSE_TEST_DATA_DIR}/7scenes-50")

# The reporting script behind every results table (scripts/summarize_metrics.py), on known values.
add_test(NAME summarize_metrics COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/summarize_metrics_test.py)

# The Python module's pytest suite (python/tests), against the build tree's module and CLI.
if(TARGET _semfuse)
  add_test(NAME python COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/python/tests)
  set_tests_properties(python PROPERTIES ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;SEMFUSE_CLI=$<TARGET_FILE:semfuse>;SEMFUSE_TEST_DATA_DIR=${SEMFUSE_TEST_DATA_DIR}")
endif()
# `cmake --install` into a clean prefix, and programs outside the tree built against it.
add_test(NAME package COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
