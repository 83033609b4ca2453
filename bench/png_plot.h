#pragma once
// The benchmarks' plots: the library's image (atlas/report/image.h) with a write that reports
// failure as false (a benchmark prints its table even when a figure cannot be written).
#include <string>

#include "atlas/report/image.h"

namespace bench {

class Plot : public atlas::report::Image {
 public:
  using Image::Image;
  explicit Plot(const atlas::report::Image& img) : Image(img) {}
  bool write(const std::string& path) const {
    try {
      write_png(path);
      return true;
    } catch (const std::exception&) {
      return false;
    }
  }
};

}  // namespace bench
