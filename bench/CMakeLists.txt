# Benchmarks (Google Benchmark), each side by side with a peer where one exists. Run them with `make bench`.
find_package(benchmark REQUIRED)
sieve_find_pcl(common io sample_consensus segmentation filters search kdtree)

add_executable(bench_io bench_io.cpp)
target_link_libraries(bench_io PRIVATE sieve_lib benchmark::benchmark)
if(PCL_FOUND)
  # The peer: PCL's own PCD reader/writer on the same cloud.
  target_compile_definitions(bench_io PRIVATE SIEVE_WITH_PCL)
  target_include_directories(bench_io SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(bench_io PRIVATE ${PCL_COMMON_LIBRARIES} ${PCL_IO_LIBRARIES})
endif()
target_compile_definitions(bench_io PRIVATE SIEVE_DEFAULT_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

add_executable(bench_sim bench_sim.cpp)
target_link_libraries(bench_sim PRIVATE sieve_lib benchmark::benchmark)

add_executable(bench_ground bench_ground.cpp)
target_link_libraries(bench_ground PRIVATE sieve_lib benchmark::benchmark)
target_compile_definitions(bench_ground PRIVATE SIEVE_DEFAULT_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
                                               SIEVE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(PCL_FOUND)
  target_compile_definitions(bench_ground PRIVATE SIEVE_WITH_PCL)
  target_include_directories(bench_ground SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(bench_ground PRIVATE ${PCL_LIBRARIES})
endif()

add_executable(bench_velodyne bench_velodyne.cpp)
target_link_libraries(bench_velodyne PRIVATE sieve_lib benchmark::benchmark PkgConfig::PCAP)
target_compile_definitions(bench_velodyne PRIVATE SIEVE_DEFAULT_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

add_executable(bench_segment bench_segment.cpp)
target_link_libraries(bench_segment PRIVATE sieve_lib sieve_peers benchmark::benchmark)
target_compile_definitions(bench_segment PRIVATE SIEVE_DEFAULT_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
if(PCL_FOUND)
  target_compile_definitions(bench_segment PRIVATE SIEVE_WITH_PCL)
  target_include_directories(bench_segment SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(bench_segment PRIVATE ${PCL_LIBRARIES})
endif()

add_executable(bench_registration bench_registration.cpp)
target_link_libraries(bench_registration PRIVATE sieve_lib benchmark::benchmark)
target_compile_definitions(bench_registration PRIVATE SIEVE_DEFAULT_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
sieve_find_pcl(common io search kdtree filters registration)
if(PCL_FOUND)
  # The peers: PCL's ICP and GICP on the same frames.
  target_compile_definitions(bench_registration PRIVATE SIEVE_WITH_PCL)
  target_include_directories(bench_registration SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(bench_registration PRIVATE ${PCL_LIBRARIES})
endif()

add_executable(bench_classify bench_classify.cpp)
target_link_libraries(bench_classify PRIVATE sieve_lib benchmark::benchmark)
sieve_find_pcl(common search kdtree features)
if(PCL_FOUND)
  # The peer: PCL's SpinImageEstimation on the same segment.
  target_compile_definitions(bench_classify PRIVATE SIEVE_WITH_PCL EIGEN_MALLOC_ALREADY_ALIGNED=1)
  target_include_directories(bench_classify SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_link_libraries(bench_classify PRIVATE ${PCL_LIBRARIES})
endif()
