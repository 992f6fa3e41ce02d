// A raster canvas to draw on (canvas.cpp) and an animated-GIF writer on giflib (Debian libgif-dev,
// gif_writer.cpp): enough to animate stick figures. giflib is a dependency of the simulation
// example only, never of include/.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

struct GifFileType;  // giflib's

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

/// Writes an endlessly looping animated GIF frame by frame.
class GifWriter {
 public:
  using Colour = std::array<std::uint8_t, 3>;
  GifWriter() = default;
  GifWriter(const GifWriter&) = delete;
  GifWriter& operator=(const GifWriter&) = delete;
  ~GifWriter() { close(); }
  /// `palette` holds 2, 4, 8, ... 256 colours; the file is GIF89a and loops endlessly.
  bool open(const std::string& path, int width, int height, const std::vector<Colour>& palette);
  /// A frame the size given to open(), shown for `delay_cs` hundredths of a second.
  bool add_frame(const Canvas& frame, int delay_cs);
  /// Writes the trailer; true when every step succeeded.
  bool close();

 private:
  GifFileType* file_ = nullptr;
  int width_ = 0, height_ = 0;
  bool ok_ = false;
};

}  // namespace capstep_sim
