#pragma once
// The message an action is refused with, for tests of error paths.
#include <exception>
#include <functional>
#include <string>

namespace cairn::testing {

// The what() of the E that `f` throws, or `none` when it throws nothing (an exception of
// another type propagates, which GoogleTest reports as a failure of the test).
template <class E = std::exception>
std::string error_of(const std::function<void()>& f, const std::string& none = "(no error)") {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return none;
}

}  // namespace cairn::testing
