find_package(GTest REQUIRED)
include(GoogleTest)

add_library(sieve_test_support STATIC support/test_support.cpp)
target_link_libraries(sieve_test_support PUBLIC sieve_lib GTest::gtest)
target_include_directories(sieve_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(sieve_test_support PUBLIC SIEVE_DEFAULT_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
sieve_warnings(sieve_test_support)

# Unit tests, mirroring src/.
add_executable(sieve_tests
  classify/classify_test.cpp
  core/core_test.cpp
  core/parameters_test.cpp
  eval/metrics_test.cpp
  ground/cloth_peer_test.cpp
  ground/column_ground_test.cpp
  ground/scan_links_test.cpp
  ground/tree_separation_test.cpp
  ground/ring_links_test.cpp
  ground/elevation_maps_test.cpp
  ground/range_ground_test.cpp
  io/bad_input_test.cpp
  io/format_details_test.cpp
  io/ptx_test.cpp
  io/real_data_test.cpp
  io/roundtrip_test.cpp
  mapping/map_pipeline_test.cpp
  planning/wavefront_planner_test.cpp
  range/scan_structure_test.cpp
  registration/icp_test.cpp
  sim/simulator_test.cpp
  velodyne/velodyne_test.cpp
  voxel/voxel_grid_test.cpp
)
target_link_libraries(sieve_tests PRIVATE sieve_test_support sieve_peers GTest::gtest_main ZLIB::ZLIB)
target_compile_definitions(sieve_tests PRIVATE SIEVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")  # the sample sets
if(SIEVE_SANITIZE)
  # The quality tests' sequences, shorter under the sanitizers (same floors, fewer scans).
  target_compile_definitions(sieve_tests PRIVATE SIEVE_SHORT_QUALITY_TESTS=1)
endif()
sieve_warnings(sieve_tests)
gtest_discover_tests(sieve_tests DISCOVERY_MODE PRE_TEST)

# Tests against PCL peers: its Velodyne grabbers (they replay captures in real time: short captures) and its
# Euclidean clustering.
sieve_find_pcl(common io search kdtree segmentation)
if(PCL_FOUND)
  add_executable(sieve_pcl_tests velodyne/pcl_grabber_test.cpp ground/pcl_cluster_test.cpp)
  target_link_libraries(sieve_pcl_tests PRIVATE sieve_test_support GTest::gtest_main ${PCL_LIBRARIES})
  target_include_directories(sieve_pcl_tests SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  # PCL's aligned frees under the sanitizers.
  target_compile_definitions(sieve_pcl_tests PRIVATE EIGEN_MALLOC_ALREADY_ALIGNED=1)
  sieve_warnings(sieve_pcl_tests)
  gtest_discover_tests(sieve_pcl_tests DISCOVERY_MODE PRE_TEST PROPERTIES LABELS pcl TIMEOUT 120
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/velodyne/pcl_leaks.supp")
endif()

# Per-frame allocations (its own binary: it replaces the global operator new).
add_executable(sieve_allocation_tests ground/frame_allocation_test.cpp)
target_link_libraries(sieve_allocation_tests PRIVATE sieve_test_support GTest::gtest_main)
target_compile_definitions(sieve_allocation_tests PRIVATE SIEVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
sieve_warnings(sieve_allocation_tests)
gtest_discover_tests(sieve_allocation_tests DISCOVERY_MODE PRE_TEST)

# End-to-end tests: the real binary on real files.
add_executable(sieve_e2e_tests e2e/cli_test.cpp e2e/ground_test.cpp e2e/simulate_evaluate_test.cpp
  e2e/velodyne_cli_test.cpp e2e/map_cli_test.cpp e2e/classify_cli_test.cpp e2e/export_cli_test.cpp e2e/bad_input_table_test.cpp
  e2e/degenerate_input_table_test.cpp)
target_link_libraries(sieve_e2e_tests PRIVATE sieve_test_support GTest::gtest_main octomap ZLIB::ZLIB)  # reads the exported trees and pictures
target_compile_definitions(sieve_e2e_tests PRIVATE SIEVE_BINARY="$<TARGET_FILE:sieve>" SIEVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SIEVE_TEST_CACHE="${CMAKE_BINARY_DIR}/test_cache")  # outputs shared by the test processes (run_sieve.h)
add_dependencies(sieve_e2e_tests sieve)
sieve_warnings(sieve_e2e_tests)
gtest_discover_tests(sieve_e2e_tests DISCOVERY_MODE PRE_TEST PROPERTIES LABELS e2e)

# The installed package works for a consumer: install to a scratch prefix, configure and build a tiny project.
add_test(NAME install_and_consume
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer-work -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
set_tests_properties(install_and_consume PROPERTIES LABELS "install;no-sanitizer" TIMEOUT 600)
