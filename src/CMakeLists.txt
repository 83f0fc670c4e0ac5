# libsieve: one library, one folder per stage (docs/architecture.md).
add_library(sieve_lib
  classify/batch_classification.cpp
  classify/classification_report.cpp
  classify/classifier.cpp
  classify/classify_parameters.cpp
  classify/object_cloud.cpp
  classify/segment_classification.cpp
  classify/spin_images.cpp
  classify/template_icp.cpp
  classify/template_library.cpp
  export/geotiff.cpp
  export/export_parameters.cpp
  export/map_export.cpp
  export/octomap_tree.cpp
  export/rasters.cpp
  planning/plan_files.cpp
  planning/plan_parameters.cpp
  planning/wavefront_planner.cpp
  core/atomic_file.cpp
  core/csv.cpp
  core/classes.cpp
  core/config.cpp
  core/parameters.cpp
  core/log.cpp
  core/memory_limit.cpp
  core/partial_folder.cpp
  core/plane_fit.cpp
  core/point_cloud.cpp
  core/rigid_transform.cpp
  core/timing.cpp
  eval/evaluate.cpp
  eval/metrics.cpp
  mapping/accumulated_map.cpp
  mapping/map_checkpoint.cpp
  mapping/map_folder.cpp
  mapping/map_parameters.cpp
  mapping/map_pipeline.cpp
  mapping/map_quality.cpp
  ground/break_points.cpp
  ground/column_ground.cpp
  ground/ground_parameters.cpp
  ground/scan_links.cpp
  ground/tree_separation.cpp
  ground/surface_densification.cpp
  ground/scan_segmenter.cpp
  ground/line_runs.cpp
  ground/ring_links.cpp
  ground/elevation_maps.cpp
  ground/gradient_field.cpp
  ground/mean_height.cpp
  ground/range_ground.cpp
  ground/range_segments.cpp
  ground/region_growing.cpp
  ground/steep_banks.cpp
  io/binary.cpp
  io/cloud_io.cpp
  io/io_parameters.cpp
  io/kitti_bin.cpp
  io/las.cpp
  io/lzf.cpp
  io/pcd.cpp
  io/ply.cpp
  io/poses.cpp
  io/ptx.cpp
  io/scan_source.cpp
  io/segment_set.cpp
  io/text.cpp
  io/xyz.cpp
  range/range_image.cpp
  report/alignment_picture.cpp
  report/html_page.cpp
  report/map_picture.cpp
  report/mission_report.cpp
  report/scan_summary.cpp
  report/png.cpp
  range/scan_structure.cpp
  registration/icp.cpp
  registration/local_map.cpp
  registration/registration_parameters.cpp
  registration/scan_registration.cpp
  registration/station_registration.cpp
  registration/surface_points.cpp
  sim/lidar_sim.cpp
  voxel/voxel_grid.cpp
  sim/ray_caster.cpp
  sim/scene.cpp
  sim/simulate.cpp
  sim/simulation_parameters.cpp
  velodyne/calibration.cpp
  velodyne/log_reader.cpp
  velodyne/pcap_writer.cpp
)
add_library(sieve::sieve ALIAS sieve_lib)
set_target_properties(sieve_lib PROPERTIES OUTPUT_NAME sieve EXPORT_NAME sieve)
target_include_directories(sieve_lib PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)  # consumers write <sieve/io/cloud_io.h>
target_link_libraries(sieve_lib PUBLIC Eigen3::Eigen PRIVATE PkgConfig::TOMLPLUSPLUS PkgConfig::PCAP PkgConfig::LZ4
                      ZLIB::ZLIB Threads::Threads octomap GDAL::GDAL)
target_include_directories(sieve_lib SYSTEM PRIVATE ${FLANN_INCLUDE_DIR})  # spin images' descriptor search
target_compile_definitions(sieve_lib PRIVATE
  SIEVE_SOURCE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs"
  SIEVE_INSTALL_CONFIG_DIR="${CMAKE_INSTALL_FULL_DATADIR}/sieve/configs"
  SIEVE_VERSION="${PROJECT_VERSION}"
  SIEVE_SOURCE_TEMPLATE_DIR="${PROJECT_SOURCE_DIR}/templates/default"
  SIEVE_INSTALL_TEMPLATE_DIR="${CMAKE_INSTALL_FULL_DATADIR}/sieve/templates/default")
sieve_warnings(sieve_lib)
# The scan links' angle loop vectorises only when sqrt need not set errno and a float comparison may be
# evaluated speculatively (it never reads floating-point exception flags); results are unchanged.
set_source_files_properties(ground/scan_links.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
# The columns' join sweep is a tight loop whose speed moved by 6 % with its placement alone (the same
# instructions 32 bytes apart after an unrelated change elsewhere): its loops start on a cache line, so
# the benchmarks measure the code rather than where the linker put it; results are unchanged.
set_source_files_properties(ground/column_ground.cpp PROPERTIES COMPILE_OPTIONS "-falign-loops=64")
