# `cmake --install` gives the library, its public headers (under include/sieve/), the CLI, the presets and a
# package config so that find_package(sieve) works for a consumer project.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

install(TARGETS sieve_lib EXPORT sieveTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS sieve RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY src/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/sieve FILES_MATCHING PATTERN "*.h")
install(DIRECTORY configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/sieve/configs FILES_MATCHING PATTERN "*.toml")
install(DIRECTORY templates/default/ DESTINATION ${CMAKE_INSTALL_DATADIR}/sieve/templates/default OPTIONAL)
install(EXPORT sieveTargets NAMESPACE sieve:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sieve)
configure_package_config_file(cmake/sieveConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/sieveConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sieve)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/sieveConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/sieveConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/sieveConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sieve)
