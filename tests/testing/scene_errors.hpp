#pragma once
// The message a scene text is refused with, for tests of the parser's errors.
#include <string>

#include "core/error.hpp"
#include "core/scene.hpp"

namespace cairn::testing {

// parse_scene_text(text, "s.toml")'s SceneError message, or "(no error)" when it parses.
inline std::string scene_error_of(const std::string& text) {
  try {
    parse_scene_text(text, "s.toml");
  } catch (const SceneError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace cairn::testing
