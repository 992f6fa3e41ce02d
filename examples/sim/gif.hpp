// A small animated-GIF writer (GIF89a, LZW written here) and a raster canvas to draw on: enough
// to animate stick figures without any tool beyond the compiler.
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace capstep_sim {

/// An indexed-colour image.
struct Canvas {
  Canvas(int w, int h, std::uint8_t background)
      : width(w), height(h), pixels(static_cast<std::size_t>(w) * h, background) {}
  void set(int x, int y, std::uint8_t colour) {
    if (x >= 0 && y >= 0 && x < width && y < height) pixels[static_cast<std::size_t>(y) * width + x] = colour;
  }
  /// A line of `thickness` pixels (a square brush) from (x0, y0) to (x1, y1).
  void line(double x0, double y0, double x1, double y1, std::uint8_t colour, int thickness = 1);
  void disc(double x, double y, double radius, std::uint8_t colour);
  int width, height;
  std::vector<std::uint8_t> pixels;
};

/// The LZW code stream of a GIF image (without the sub-block framing): `indices` with colours
/// below 2^min_code_size, min_code_size in [2, 8].
std::vector<std::uint8_t> gif_lzw_encode(const std::vector<std::uint8_t>& indices, int min_code_size);

/// Writes an endlessly looping animated GIF frame by frame.
class GifWriter {
 public:
  using Colour = std::array<std::uint8_t, 3>;
  GifWriter() = default;
  GifWriter(const GifWriter&) = delete;
  GifWriter& operator=(const GifWriter&) = delete;
  ~GifWriter() { close(); }
  /// `palette` holds 2, 4, 8, ... 256 colours.
  bool open(const std::string& path, int width, int height, const std::vector<Colour>& palette);
  /// A frame the size given to open(), shown for `delay_cs` hundredths of a second.
  bool add_frame(const Canvas& frame, int delay_cs);
  bool close();

 private:
  void put16(unsigned v);
  std::FILE* file_ = nullptr;
  int width_ = 0, height_ = 0, min_code_size_ = 2;
  bool ok_ = false;
};

}  // namespace capstep_sim
