// Terrestrial stations registered one at a time to all the stations before them (docs/mapping.md), each from
// its given pose (a PTX header's matrix, --initial-poses): coarse to fine, ICP at each voxel size of a
// schedule with correspondences up to twice that voxel, so a given pose a metre and a few degrees off is
// pulled in by the coarse stages and refined to millimetres by the fine ones.
#pragma once

#include <memory>
#include <vector>

#include "scan_registration.h"

namespace sieve {

class StationRegistration {
 public:
  // voxels: the stages, coarse to fine (m).
  StationRegistration(RegistrationParams params, std::vector<double> voxels);
  ~StationRegistration();
  StationRegistration(StationRegistration&&) noexcept;
  StationRegistration& operator=(StationRegistration&&) noexcept;

  // Registers a station from its given pose and adds it to the map; the first station is taken as given.
  // recorded: the result of an earlier run for this station (a resumed build), added without registering.
  FrameRegistration registerStation(const RegistrationInput& input, const RigidTransform& given,
                                    const FrameRegistration* recorded = nullptr);

 private:
  struct Stage;
  RegistrationParams params_;
  std::vector<std::unique_ptr<Stage>> stages_;
  std::size_t stations_ = 0;
  std::vector<std::uint32_t> selected_, thinned_;
  std::vector<Point3f> chosen_;
};

}  // namespace sieve
