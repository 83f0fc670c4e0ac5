// The picture of one alignment ([B] Fig. 4): the test segment over its template, seen from above (x y) and
// from the side (x z), both in the template's frame, the ground at the side view's bottom.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "png.h"

namespace sieve {

// testInTemplate: the test's points already moved into the template's frame; either may be empty (a test
// without an accepted template is drawn alone). Two square panels of `panel` pixels side by side.
RgbImage drawAlignment(const std::vector<Eigen::Vector3f>& testInTemplate,
                       const std::vector<Eigen::Vector3f>& tmpl, int panel = 160);

}  // namespace sieve
