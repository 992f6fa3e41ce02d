// One firmware component, included by a generated source after `Case` and its data file
// (capstep_fw_inputs, capstep_fw_expected) are defined (see bench/arm/CMakeLists.txt).
#include "component.hpp"

namespace {

void capstep_fw_call(std::uint32_t case_index, float* out) noexcept {
  Case::template run<float>(capstep_fw_inputs[case_index], out);
}

static_assert(sizeof(capstep_fw_inputs) / sizeof(capstep_fw_inputs[0]) == Case::cases, "cases");

__attribute__((section(".capstep_components"), used)) const capstep_fw::Component
    capstep_fw_component = {Case::name,       Case::cases,       Case::outputs, capstep_fw_call,
                            &capstep_fw_expected[0][0], Case::tolerance};

}  // namespace
