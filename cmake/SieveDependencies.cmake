# Every third-party dependency is found here, so the build has one door (style.md: KISS-ICP).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPLUSPLUS REQUIRED IMPORTED_TARGET tomlplusplus)
pkg_check_modules(PCAP REQUIRED IMPORTED_TARGET libpcap)  # Velodyne logs (src/velodyne)
find_package(CLI11 CONFIG QUIET)
if(NOT CLI11_FOUND)
  # Debian's libcli11-dev ships the headers only.
  find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp REQUIRED)
  add_library(CLI11::CLI11 INTERFACE IMPORTED)
  target_include_directories(CLI11::CLI11 INTERFACE ${CLI11_INCLUDE_DIR})
endif()
find_package(Threads REQUIRED)
# zlib (Debian zlib1g-dev): the report's PNG pictures are deflated with it.
find_package(ZLIB REQUIRED)
# FLANN (Debian libflann-dev): the spin images' nearest-descriptor search, header-only C++ API with LZ4.
find_path(FLANN_INCLUDE_DIR flann/flann.hpp REQUIRED)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
# OctoMap (Debian liboctomap-dev): the occupancy trees of sieve export, only in src/export/octomap_tree.cpp.
find_package(octomap REQUIRED)
# GDAL (Debian libgdal-dev): the GeoTIFF rasters of sieve export, only in src/export/geotiff.cpp.
find_package(GDAL CONFIG REQUIRED)

# PCL, for the peers in benchmarks and tests and for the algorithms that call it. Debian 12's VTK 9.1 package
# config (which PCL's config loads) names MPI::MPI_C in a link interface even when no MPI is installed, and
# configuring then fails; Sieve uses no VTK, so an empty stand-in target is enough.
macro(sieve_find_pcl)
  if(NOT TARGET MPI::MPI_C)
    add_library(MPI::MPI_C INTERFACE IMPORTED)
  endif()
  find_package(PCL 1.10 QUIET COMPONENTS ${ARGN})
endmacro()
