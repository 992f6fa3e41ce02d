// GifWriter on giflib: a global colour table, the NETSCAPE2.0 loop extension, and per frame a
// graphics control block (the delay) and one full-size image.
#include <fcntl.h>
#include <gif_lib.h>
#include <unistd.h>

#include <cstring>

#include "gif.hpp"

namespace capstep_sim {

bool GifWriter::open(const std::string& path, int width, int height, const std::vector<Colour>& palette) {
  close();
  int bits = 1;
  while ((1u << bits) < palette.size()) ++bits;
  if (palette.size() != (1u << bits) || bits > 8 || width <= 0 || height <= 0 || width > 65535 ||
      height > 65535)
    return false;
  // Opened here rather than by EGifOpenFileName, which makes the file readable by its owner only.
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0666);
  if (fd < 0) return false;
  int error = 0;
  file_ = EGifOpenFileHandle(fd, &error);
  if (file_ == nullptr) {
    ::close(fd);
    return false;
  }
  EGifSetGifVersion(file_, true);
  std::vector<GifColorType> colours;
  for (const Colour& c : palette) colours.push_back(GifColorType{c[0], c[1], c[2]});
  ColorMapObject* map = GifMakeMapObject(static_cast<int>(colours.size()), colours.data());
  width_ = width;
  height_ = height;
  ok_ = map != nullptr && EGifPutScreenDesc(file_, width, height, bits, 0, map) == GIF_OK;
  GifFreeMapObject(map);
  // Loop forever: the application extension NETSCAPE2.0, sub-block {1, loop count 0}.
  static const char kApplication[] = "NETSCAPE2.0";
  const unsigned char loop[3] = {1, 0, 0};
  ok_ = ok_ && EGifPutExtensionLeader(file_, APPLICATION_EXT_FUNC_CODE) == GIF_OK &&
        EGifPutExtensionBlock(file_, 11, kApplication) == GIF_OK &&
        EGifPutExtensionBlock(file_, 3, loop) == GIF_OK && EGifPutExtensionTrailer(file_) == GIF_OK;
  return ok_;
}

bool GifWriter::add_frame(const Canvas& frame, int delay_cs) {
  if (file_ == nullptr || frame.width != width_ || frame.height != height_) return false;
  GraphicsControlBlock control{};
  control.DisposalMode = DISPOSAL_UNSPECIFIED;
  control.UserInputFlag = false;
  control.DelayTime = delay_cs;
  control.TransparentColor = NO_TRANSPARENT_COLOR;
  GifByteType extension[4];
  const std::size_t length = EGifGCBToExtension(&control, extension);
  ok_ = ok_ &&
        EGifPutExtension(file_, GRAPHICS_EXT_FUNC_CODE, static_cast<int>(length), extension) == GIF_OK &&
        EGifPutImageDesc(file_, 0, 0, width_, height_, false, nullptr) == GIF_OK;
  std::vector<GifPixelType> row(static_cast<std::size_t>(width_));
  for (int y = 0; ok_ && y < height_; ++y) {
    std::memcpy(row.data(), frame.pixels.data() + static_cast<std::size_t>(y) * width_, row.size());
    ok_ = EGifPutLine(file_, row.data(), width_) == GIF_OK;
  }
  return ok_;
}

bool GifWriter::close() {
  if (file_ == nullptr) return ok_;
  int error = 0;
  const bool closed = EGifCloseFile(file_, &error) == GIF_OK;
  file_ = nullptr;
  ok_ = ok_ && closed;
  return ok_;
}

}  // namespace capstep_sim
