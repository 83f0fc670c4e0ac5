find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(sieve_tests
  core/point_cloud_test.cpp
)
target_link_libraries(sieve_tests PRIVATE sieve_lib GTest::gtest GTest::gtest_main)
sieve_warnings(sieve_tests)
gtest_discover_tests(sieve_tests DISCOVERY_MODE PRE_TEST)
