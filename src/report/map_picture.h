// Top-down pictures of a map (docs/export.md): each pixel shows the highest return in it, coloured by its
// class or by its height, with the trajectory, a scale bar and a legend, so the picture stands alone.
#pragma once

#include <array>
#include <vector>

#include "../core/point_cloud.h"
#include "png.h"

namespace sieve {

enum class MapColouring { ByClass, ByHeight };

// trajectory: the sensor's positions (x y relative to the map's origin). metresPerPixel <= 0: the finest of
// 0.1 m and the extent / 2000 pixels.
RgbImage drawMapPicture(const PointCloud& map, const std::vector<std::array<double, 2>>& trajectory,
                        MapColouring colouring, double metresPerPixel);

// A segment seen from above in a size x size square (its larger extent fills it), every point in its class's
// colour on white: the thumbnails of the mission report.
RgbImage drawSegmentThumbnail(const PointCloud& segment, std::uint8_t classCode, int size);

// The metres per pixel drawMapPicture uses for a map and a request.
double mapPictureScale(const PointCloud& map, double metresPerPixel);

}  // namespace sieve
