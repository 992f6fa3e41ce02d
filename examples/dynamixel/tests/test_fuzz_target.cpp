// Runs the libFuzzer target's checks under ctest (gcc, ASan/UBSan preset) on seeded random
// inputs shaped like bus traffic: valid packets, corrupted packets and noise.
#include <catch2/catch.hpp>

#include <cstdint>
#include <vector>

#include "dxl/protocol2.hpp"
#include "random.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

TEST_CASE("fuzz target: its properties hold on random bus-like inputs", "[dxl][fuzz]") {
  auto rng = capstep_test::seeded_rng(20);
  std::size_t inputs = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::vector<std::uint8_t> input{static_cast<std::uint8_t>(rng())};
    const int pieces = 1 + static_cast<int>(rng() % 5);
    for (int k = 0; k < pieces; ++k) {
      if (rng() % 2 == 0) {
        std::uint8_t params[40], out[64];
        const std::size_t n = rng() % 40;
        for (std::size_t i = 0; i < n; ++i)
          params[i] = static_cast<std::uint8_t>(rng() % 3 == 0 ? 0xFF : rng());
        const auto e = capstep::dxl::p2::encode_status(static_cast<std::uint8_t>(rng() % 253), 0, params, n,
                                                       out, sizeof out);
        input.insert(input.end(), out, out + e.size);
        if (rng() % 3 == 0) input[input.size() - 1 - rng() % e.size] ^= 0x10;
      } else {
        for (std::size_t i = rng() % 20; i > 0; --i) input.push_back(static_cast<std::uint8_t>(rng()));
      }
    }
    LLVMFuzzerTestOneInput(input.data(), input.size());  // aborts with the input on a violation
    ++inputs;
  }
  CHECK(inputs == 3000);
}
