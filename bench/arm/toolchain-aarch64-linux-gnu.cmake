# CMake toolchain for aarch64 Linux (Raspberry Pi 4/5, Jetson) with Debian's cross GCC.
# Test dependencies come from Debian multiarch (librapidcheck-dev:arm64, libbenchmark-dev:arm64;
# Eigen and Catch2 are architecture-independent headers), found under /usr/lib/aarch64-linux-gnu.
# ctest runs every test executable through qemu-aarch64 (user-mode emulation).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
# -L: where qemu-aarch64 finds the arm64 dynamic loader and libraries (the cross toolchain's
# runtime, plus Debian's multiarch directories through the loader's own search path).
set(CMAKE_CROSSCOMPILING_EMULATOR "qemu-aarch64;-L;/usr/aarch64-linux-gnu" CACHE STRING
    "How ctest runs aarch64 executables on this machine")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
