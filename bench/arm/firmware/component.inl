// One firmware component, included by a generated source after `Case` and its data file
// (capstep_fw_inputs, capstep_fw_expected) are defined (see bench/arm/CMakeLists.txt).
#include "component.hpp"

namespace {

template <class C, bool Stateful = capstep_fw::is_stateful<C>::value>
struct Calls {
  static void call(std::uint32_t case_index, float* out) noexcept {
    C::template run<float>(capstep_fw_inputs[case_index], out);
  }
  static constexpr void (*prepare)(std::uint32_t) noexcept = nullptr;
};

template <class C>
struct Calls<C, true> {
  static typename C::template State<float> states[C::cases];  // in .bss / .data
  static void call(std::uint32_t case_index, float* out) noexcept {
    C::run(states[case_index], capstep_fw_inputs[case_index], out);
  }
  static void prepare_one(std::uint32_t case_index) noexcept {
    C::prepare(capstep_fw_inputs[case_index], states[case_index]);
  }
  static constexpr void (*prepare)(std::uint32_t) noexcept = prepare_one;
};
template <class C>
typename C::template State<float> Calls<C, true>::states[C::cases];

using CaseCalls = Calls<Case>;

static_assert(sizeof(capstep_fw_inputs) / sizeof(capstep_fw_inputs[0]) == Case::cases, "cases");

__attribute__((section(".capstep_components"), used)) const capstep_fw::Component capstep_fw_component = {
    Case::name,      Case::cases,        Case::outputs,
    CaseCalls::call, CaseCalls::prepare, &capstep_fw_expected[0][0],
    Case::tolerance};

}  // namespace
