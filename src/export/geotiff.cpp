// GeoTIFF through GDAL (Debian libgdal-dev), kept to this file so GDAL's headers reach nothing else.
#include <gdal_priv.h>

#include <cmath>
#include <filesystem>

#include "../core/errors.h"
#include "rasters.h"

namespace sieve {

void writeGeoTiff(const std::string& path, const MapRasters& r, const std::vector<float>& band,
                  const std::array<double, 3>& origin, const std::string& wkt,
                  const std::string& description) {
  GDALAllRegister();
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
  if (!driver) throw InputError(path, "GDAL has no GTiff driver");
  const std::string temporary = path + ".partial";
  char** options = nullptr;
  options = CSLSetNameValue(options, "COMPRESS", "DEFLATE");
  options = CSLSetNameValue(options, "TILED", "YES");
  GDALDataset* dataset = driver->Create(temporary.c_str(), r.width, r.height, 1, GDT_Float32, options);
  CSLDestroy(options);
  if (!dataset) throw InputError(path, "cannot be written");
  // North up: the top-left corner and the pixel size, in absolute coordinates.
  double transform[6] = {
      origin[0] + r.lowerLeft[0], r.cell, 0, origin[1] + r.lowerLeft[1] + r.height * r.cell, 0, -r.cell};
  dataset->SetGeoTransform(transform);
  if (!wkt.empty()) dataset->SetProjection(wkt.c_str());
  GDALRasterBand* out = dataset->GetRasterBand(1);
  out->SetNoDataValue(std::nan(""));
  out->SetDescription(description.c_str());
  const CPLErr written = out->RasterIO(GF_Write, 0, 0, r.width, r.height, const_cast<float*>(band.data()),
                                       r.width, r.height, GDT_Float32, 0, 0);
  GDALClose(dataset);
  if (written != CE_None) {
    std::filesystem::remove(temporary);
    throw InputError(path, "cannot be written");
  }
  std::filesystem::rename(temporary, path);
}

}  // namespace sieve
