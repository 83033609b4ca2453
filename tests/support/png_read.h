#pragma once
// A PNG reader for tests (screenshots of the headless browser): 8-bit greyscale, RGB or RGBA,
// non-interlaced, all five row filters, through zlib. Returns false for anything else.
#include <zlib.h>

#include <cstdint>
#include <cstdlib>
#include <set>
#include <string>
#include <vector>

namespace atlas::test {

struct PngPixels {
  int width = 0, height = 0;
  std::vector<std::uint32_t> rgb;  ///< 0xRRGGBB, row by row
};

inline bool read_png(const std::string& bytes, PngPixels& out) {
  auto be = [&](std::size_t i) {
    return (std::uint32_t(static_cast<unsigned char>(bytes[i])) << 24) | (std::uint32_t(static_cast<unsigned char>(bytes[i + 1])) << 16) |
           (std::uint32_t(static_cast<unsigned char>(bytes[i + 2])) << 8) | std::uint32_t(static_cast<unsigned char>(bytes[i + 3]));
  };
  if (bytes.size() < 33 || bytes.compare(0, 8, "\x89PNG\r\n\x1a\n", 8) != 0) return false;
  int channels = 0;
  std::string z;
  for (std::size_t at = 8; at + 12 <= bytes.size();) {
    const std::uint32_t len = be(at);
    const std::string type = bytes.substr(at + 4, 4);
    if (at + 12 + len > bytes.size()) return false;
    if (type == "IHDR") {
      out.width = static_cast<int>(be(at + 8));
      out.height = static_cast<int>(be(at + 12));
      const int depth = static_cast<unsigned char>(bytes[at + 16]), colour = static_cast<unsigned char>(bytes[at + 17]);
      if (depth != 8 || bytes[at + 20] != 0) return false;
      channels = colour == 0 ? 1 : colour == 2 ? 3 : colour == 6 ? 4 : colour == 4 ? 2 : 0;
      if (!channels) return false;
    } else if (type == "IDAT") {
      z += bytes.substr(at + 8, len);
    } else if (type == "IEND") {
      break;
    }
    at += 12 + len;
  }
  if (!channels || out.width <= 0 || out.height <= 0) return false;
  const std::size_t stride = static_cast<std::size_t>(out.width) * channels;
  std::vector<unsigned char> raw((stride + 1) * out.height);
  uLongf n = static_cast<uLongf>(raw.size());
  if (uncompress(raw.data(), &n, reinterpret_cast<const Bytef*>(z.data()), static_cast<uLong>(z.size())) != Z_OK || n != raw.size())
    return false;
  std::vector<unsigned char> prev(stride, 0), row(stride);
  out.rgb.clear();
  out.rgb.reserve(static_cast<std::size_t>(out.width) * out.height);
  for (int y = 0; y < out.height; ++y) {
    const unsigned char* src = &raw[y * (stride + 1)];
    const int filter = src[0];
    for (std::size_t i = 0; i < stride; ++i) {
      const int a = i >= static_cast<std::size_t>(channels) ? row[i - channels] : 0, b = prev[i],
                c = i >= static_cast<std::size_t>(channels) ? prev[i - channels] : 0;
      int p = 0;
      switch (filter) {
        case 0: p = 0; break;
        case 1: p = a; break;
        case 2: p = b; break;
        case 3: p = (a + b) / 2; break;
        case 4: {
          const int pa = std::abs(b - c), pb = std::abs(a - c), pc = std::abs(a + b - 2 * c);
          p = (pa <= pb && pa <= pc) ? a : (pb <= pc ? b : c);
          break;
        }
        default: return false;
      }
      row[i] = static_cast<unsigned char>(src[1 + i] + p);
    }
    for (int x = 0; x < out.width; ++x) {
      const unsigned char* px = &row[static_cast<std::size_t>(x) * channels];
      const std::uint32_t r = px[0], g = channels >= 3 ? px[1] : px[0], bl = channels >= 3 ? px[2] : px[0];
      out.rgb.push_back((r << 16) | (g << 8) | bl);
    }
    prev = row;
  }
  return true;
}

// distinct colours (a blank page has 1)
inline int distinct_colours(const PngPixels& p) {
  return static_cast<int>(std::set<std::uint32_t>(p.rgb.begin(), p.rgb.end()).size());
}

}  // namespace atlas::test
