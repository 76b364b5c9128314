// gdalwarp for the tests, through GDAL's own utility API: the files a user would make with it, made the same way,
// independently of the code under test.
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <gdal_priv.h>
#include <gdal_utils.h>

namespace lava_test {

/// gdalwarp `args` `src` `dst` (GeoTIFF). Fails the test when GDAL does.
inline void gdalwarp(const std::string& src, const std::string& dst, const std::vector<std::string>& args) {
  GDALAllRegister();
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  GDALWarpAppOptions* opts = GDALWarpAppOptionsNew(argv.data(), nullptr);
  ASSERT_NE(opts, nullptr);
  GDALDatasetH in = GDALOpen(src.c_str(), GA_ReadOnly);
  ASSERT_NE(in, nullptr) << src;
  int usage_error = 0;
  GDALDatasetH out = GDALWarp(dst.c_str(), nullptr, 1, &in, opts, &usage_error);
  GDALWarpAppOptionsFree(opts);
  GDALClose(in);
  ASSERT_NE(out, nullptr) << "gdalwarp to " << dst << " failed";
  GDALClose(out);
}

}  // namespace lava_test
