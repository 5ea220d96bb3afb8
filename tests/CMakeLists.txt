# One GoogleTest binary per module (conventions.md section 9); ctest names are module/test.
include(GoogleTest)

function(aquatof_add_test_module module)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(${module}_tests ${sources})
  target_link_libraries(${module}_tests PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  # Shared helpers: #include "common/test_util.h".
  target_include_directories(${module}_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${module}_tests PRIVATE
    AQUATOF_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    AQUATOF_BINARY="$<TARGET_FILE:aquatof>"
    AQUATOF_PROJECT_VERSION="${PROJECT_VERSION}")
  aquatof_target_warnings(${module}_tests)
  list(LENGTH sources n_sources)
  if(n_sources GREATER_EQUAL 4)
    aquatof_precompile_headers(${module}_tests TEST)
  endif()
  gtest_discover_tests(${module}_tests TEST_PREFIX "${module}/" DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 600 ${AQUATOF_TEST_PROPERTIES})
endfunction()

aquatof_add_test_module(core aquatof_core opencv_core opencv_calib3d yaml-cpp)
aquatof_add_test_module(sim aquatof_sim aquatof_core embree TBB::tbb nlohmann_json::nlohmann_json
                        opencv_core opencv_calib3d opencv_imgproc)
aquatof_add_test_module(recon aquatof_recon aquatof_calibration aquatof_sim aquatof_core TBB::tbb opencv_core opencv_imgproc
                        nlohmann_json::nlohmann_json)
if(TARGET aquatof_score)
  aquatof_add_test_module(score aquatof_score aquatof_core TBB::tbb nlohmann_json::nlohmann_json)
endif()
aquatof_add_test_module(calibration aquatof_calibration aquatof_sim aquatof_core TBB::tbb
                        opencv_core opencv_calib3d opencv_imgproc nlohmann_json::nlohmann_json)
if(TARGET aquatof_experiments)
  aquatof_add_test_module(experiments aquatof_experiments aquatof_core)
endif()
aquatof_add_test_module(cli aquatof_core nlohmann_json::nlohmann_json)
if(TARGET cli_tests)
  add_dependencies(cli_tests aquatof)
endif()
# The Slurm backend against a real single-node cluster (tests/slurm/start_cluster.sh): its
# daemons listen on fixed ports, so ctest runs these tests one at a time (and others beside them).
set(AQUATOF_TEST_PROPERTIES RESOURCE_LOCK slurm_cluster)
aquatof_add_test_module(slurm aquatof_core nlohmann_json::nlohmann_json)
unset(AQUATOF_TEST_PROPERTIES)
if(TARGET slurm_tests)
  add_dependencies(slurm_tests aquatof)
endif()

# The Python package's tests (pytest; tests/python/conftest.py), one ctest per file: python/NAME.
if(AQUATOF_PYTHON)
  file(GLOB python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
  foreach(test IN LISTS python_tests)
    get_filename_component(name ${test} NAME_WE)
    add_test(NAME python/${name}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -rs -p no:cacheprovider ${test})
    set_tests_properties(python/${name} PROPERTIES TIMEOUT 600 ENVIRONMENT
      "PYTHONDONTWRITEBYTECODE=1;PYTHONPATH=${CMAKE_BINARY_DIR}/python:${CMAKE_SOURCE_DIR}/python;AQUATOF_BINARY=$<TARGET_FILE:aquatof>;AQUATOF_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
    # A file that needs an optional package skips itself with "... is not installed" (printed by
    # -rs); ctest then reports the test as skipped, not passed.
    set_tests_properties(python/${name} PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED .* is not installed")
  endforeach()
endif()

# make install's result: a C++ consumer of the package config, and the installed Python package.
set(check_python "")
if(AQUATOF_PYTHON)
  set(check_python ${Python3_EXECUTABLE})
endif()
add_test(NAME install/PackageConfig
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
                 -DWORK_DIR=${CMAKE_BINARY_DIR}/install_check -DPYTHON=${check_python}
                 -DPYTHON_DIR=${AQUATOF_PYTHON_INSTALL_DIR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install/check_install.cmake)
set_tests_properties(install/PackageConfig PROPERTIES TIMEOUT 600)

# Not a test: the multiple-scattering study behind docs/physics.md section 5's table
# (tests/tools/backscatter_study.cpp says how to run it).
add_executable(backscatter_study EXCLUDE_FROM_ALL tools/backscatter_study.cpp)
target_link_libraries(backscatter_study PRIVATE aquatof_sim aquatof_core TBB::tbb)
target_include_directories(backscatter_study PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
aquatof_target_warnings(backscatter_study)
