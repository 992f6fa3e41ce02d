// SerialPort implementation. Only this file includes <asm/termbits.h> (termios2), which
// conflicts with glibc's <termios.h>.
#include "dxl/serial_port.hpp"

#include <asm/termbits.h>
#include <fcntl.h>
#include <linux/serial.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>

#include "dxl/clock.hpp"

namespace capstep {
namespace dxl {
namespace {

/// FTDI latency timer [ms] of a usb-serial device (ttyUSBn), -1 if there is none.
int ftdi_latency_timer_ms(const char* path) noexcept {
  char resolved[PATH_MAX];
  if (realpath(path, resolved) == nullptr) return -1;
  const char* base = std::strrchr(resolved, '/');
  base = base == nullptr ? resolved : base + 1;
  char sys[PATH_MAX + 64];
  std::snprintf(sys, sizeof sys, "/sys/bus/usb-serial/devices/%s/latency_timer", base);
  const int fd = ::open(sys, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return -1;
  char text[16] = {};
  const ssize_t n = ::read(fd, text, sizeof text - 1);
  ::close(fd);
  if (n <= 0) return -1;
  return std::atoi(text);
}

timespec remaining(std::int64_t deadline_ns) noexcept {
  std::int64_t left = deadline_ns - monotonic_ns();
  if (left < 0) left = 0;
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(left / 1000000000);
  ts.tv_nsec = static_cast<long>(left % 1000000000);
  return ts;
}

}  // namespace

SerialPort::~SerialPort() noexcept { close(); }

void SerialPort::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

Status SerialPort::open(const char* path, std::uint32_t baud) noexcept {
  close();
  if (path == nullptr || baud == 0) return Status::invalid_parameter;
  fd_ = ::open(path, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) return Status::io_error;
  info_ = PortInfo{};
  const Status s = set_baud(baud);
  if (s != Status::ok) {
    close();
    return s;
  }
  serial_struct serial{};
  if (ioctl(fd_, TIOCGSERIAL, &serial) == 0) {
    serial.flags |= ASYNC_LOW_LATENCY;
    info_.low_latency = ioctl(fd_, TIOCSSERIAL, &serial) == 0;
  }
  info_.ftdi_latency_timer_ms = ftdi_latency_timer_ms(path);
  info_.latency_warning = info_.ftdi_latency_timer_ms > 1;
  discard_input();
  return Status::ok;
}

Status SerialPort::set_baud(std::uint32_t baud) noexcept {
  if (fd_ < 0) return Status::io_error;
  if (baud == 0) return Status::invalid_parameter;
  termios2 tio{};
  if (ioctl(fd_, TCGETS2, &tio) != 0) return Status::io_error;
  // Raw 8N1, no flow control, no echo or line processing; reads return what is there.
  tio.c_iflag &= ~static_cast<tcflag_t>(IGNBRK | BRKINT | PARMRK | ISTRIP | INLCR | IGNCR | ICRNL | IXON |
                                        IXOFF | IXANY | INPCK);
  tio.c_oflag &= ~static_cast<tcflag_t>(OPOST);
  tio.c_lflag &= ~static_cast<tcflag_t>(ECHO | ECHONL | ICANON | ISIG | IEXTEN);
  tio.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | CSTOPB | CRTSCTS | CBAUD | (CBAUD << IBSHIFT));
  tio.c_cflag |= CS8 | CREAD | CLOCAL | BOTHER | (BOTHER << IBSHIFT);
  tio.c_ispeed = baud;
  tio.c_ospeed = baud;
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (ioctl(fd_, TCSETS2, &tio) != 0) return Status::io_error;
  info_.baud = baud;
  return Status::ok;
}

Status SerialPort::write_all(const std::uint8_t* bytes, std::size_t size, std::int64_t deadline_ns) noexcept {
  if (fd_ < 0) return Status::io_error;
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd_, bytes + done, size - done);
    ++stats_.write_calls;
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      stats_.bytes_written += static_cast<std::uint64_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EINTR) return Status::io_error;
    if (monotonic_ns() >= deadline_ns) return Status::timeout;
    pollfd p{fd_, POLLOUT, 0};
    const timespec ts = remaining(deadline_ns);
    ++stats_.poll_calls;
    if (ppoll(&p, 1, &ts, nullptr) < 0 && errno != EINTR) return Status::io_error;
  }
  return Status::ok;
}

ReadResult SerialPort::read_some(std::uint8_t* out, std::size_t capacity, std::int64_t deadline_ns) noexcept {
  if (fd_ < 0) return {0, Status::io_error};
  if (out == nullptr || capacity == 0) return {0, Status::invalid_parameter};
  for (;;) {
    pollfd p{fd_, POLLIN, 0};
    const timespec ts = remaining(deadline_ns);
    ++stats_.poll_calls;
    const int ready = ppoll(&p, 1, &ts, nullptr);
    if (ready < 0) {
      if (errno == EINTR) continue;
      return {0, Status::io_error};
    }
    if (ready == 0) {
      if (monotonic_ns() < deadline_ns) continue;  // woke early (timer slack): wait again
      ++stats_.read_timeouts;
      return {0, Status::timeout};
    }
    if ((p.revents & (POLLERR | POLLNVAL)) != 0) return {0, Status::io_error};
    const ssize_t n = ::read(fd_, out, capacity);
    ++stats_.read_calls;
    if (n > 0) {
      stats_.bytes_read += static_cast<std::uint64_t>(n);
      return {static_cast<std::size_t>(n), Status::ok};
    }
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
    if ((p.revents & POLLHUP) != 0 || n == 0) {
      // Hang-up (the other end of a pty went away): nothing will come; do not spin on it.
      const timespec rest = remaining(deadline_ns);
      nanosleep(&rest, nullptr);
      ++stats_.read_timeouts;
      return {0, Status::timeout};
    }
    return {0, Status::io_error};
  }
}

void SerialPort::discard_input() noexcept {
  if (fd_ >= 0) ioctl(fd_, TCFLSH, TCIFLUSH);
}

}  // namespace dxl
}  // namespace capstep
