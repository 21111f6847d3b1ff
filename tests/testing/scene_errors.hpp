#pragma once
// The message a scene text is refused with, for tests of the parser's errors.
#include <string>

#include "core/error.hpp"
#include "core/scene.hpp"
#include "testing/errors.hpp"

namespace cairn::testing {

// parse_scene_text(text, file)'s SceneError message, or "(no error)" when it parses.
inline std::string scene_error_of(const std::string& text, const std::string& file = "s.toml") {
  return error_of<SceneError>([&] { parse_scene_text(text, file); });
}

}  // namespace cairn::testing
