# `cmake --install` gives the library, its public headers (under include/sieve/), the CLI, the presets and a
# package config so that find_package(sieve) works for a consumer project.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

install(TARGETS sieve_lib EXPORT sieveTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS sieve RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The public headers: what apps/ (the library's own user) reaches, and angles.h. The helpers behind them stay
# out: the bounds-checked byte reader, LZF, text parsing, the packet layout, the picture and page writers,
# the OctoMap bridge, the voxel grid, union-find, the station registration's stages and the range ground's
# workspace
# (tests/consumer compiles every installed header on its own and checks these are absent).
set(SIEVE_INTERNAL_HEADERS
  core/csv.h core/format.h core/union_find.h export/octomap_tree.h io/binary.h io/lzf.h io/text.h
  registration/station_registration.h report/alignment_picture.h report/class_colours.h report/html_page.h
  report/map_picture.h report/png.h velodyne/packet_layout.h voxel/voxel_grid.h ground/tree_stems.h
  ground/range_ground_workspace.h)
set(internal_excludes)
foreach(header ${SIEVE_INTERNAL_HEADERS})
  string(REPLACE "." "\\." pattern "${header}")
  list(APPEND internal_excludes REGEX "/${pattern}$" EXCLUDE)
endforeach()
install(DIRECTORY src/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/sieve FILES_MATCHING PATTERN "*.h"
  ${internal_excludes})
install(DIRECTORY configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/sieve/configs FILES_MATCHING PATTERN "*.toml")
install(DIRECTORY templates/default/ DESTINATION ${CMAKE_INSTALL_DATADIR}/sieve/templates/default OPTIONAL)
install(EXPORT sieveTargets NAMESPACE sieve:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sieve)
configure_package_config_file(cmake/sieveConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/sieveConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sieve)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/sieveConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/sieveConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/sieveConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sieve)
